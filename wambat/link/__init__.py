"""The arm link (issue 16): streaming each planned swing to the arm, safely.

`protocol` (the versioned, HMAC-authenticated 146-byte segment message), `segment` (the
quartic (59) of both joints with its follow-through, as the arm runs it), `safety` (the arm
side's checks; `safety_kernel` compiles them), `executor` (replacement from t_a, the
watchdog's stop), `backend` (the interface a real or simulated WAM implements), `server`
(the arm side), `client` (the planner's side). See docs/arm-link.md.
"""

from wambat.link.backend import ArmBackend, MeasuredState
from wambat.link.client import ArmClient, parse_address, segment_from_plan
from wambat.link.executor import Executor
from wambat.link.protocol import Heartbeat, Status, Verdict, decode, encode
from wambat.link.safety import SafetyCheck, SafetyLimits, check_motion, check_segment
from wambat.link.segment import Motion, SwingSegment, rest_coefficients
from wambat.link.server import ArmServer, LinkStats

__all__ = [
    "ArmBackend", "ArmClient", "ArmServer", "Executor", "Heartbeat", "LinkStats",
    "MeasuredState", "Motion", "SafetyCheck", "SafetyLimits", "Status", "SwingSegment",
    "Verdict", "check_motion", "check_segment", "decode", "encode", "parse_address",
    "rest_coefficients", "segment_from_plan",
]
