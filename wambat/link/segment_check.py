"""A segment message checked by one compiled call: the arm server's fast path.

`check_segment` and `check_motion` of `wambat.link.safety` (method "compiled") are the
reference; the same steps, in the same order, with the same IEEE operations:

- `check_segment_start` on the message's bytes (after its HMAC was verified): the body (13
  little-endian f64 at byte 10: t_a, t*, T_f, c0..c4 of J1 then J2, eq. (59)); every number
  finite (`NOT_FINITE`); 0 < t* − t_a, 0 < T_f, their sum ≤ max_duration and now ≤ t_a ≤
  now + max_lead (`BAD_TIMING`); continuity with the running motion at t_a (`Motion.at`'s
  Horner forms; `DISCONTINUOUS`);
- then the arm builds the segment's `Motion` (`SwingSegment.motion`: the swing and the
  follow-through law, whatever that law is), and `check_motion_arrays` checks it: rest at
  the end (`NOT_AT_REST`), then `safety_kernel.ranges_and_torques_at_ticks` and
  `first_violation` (`ANGLE` ... `TORQUE`).

`check_segment_message` is the three in one compiled call: the motion's arrays come from
`segment_motion_arrays`, `SwingSegment.motion` compiled (the swing's state at t*, the law's
stop pieces by `wambat.trajectory.follow_through_numba`, cut at T_f; the same IEEE
operations, tested equal bit for bit), into buffers the caller owns (`MOTION_BREAKS`,
`MOTION_PIECES`): no Python `SwingSegment` or `Motion` before the verdict. A change of the
law in `follow_through.stop_pieces` must be made in its twin too:
`tests/link/test_segment_check.py` compares the arrays with `SwingSegment.motion()` on 3000
mutated swings and fails otherwise.

A motion goes to the kernels as its own arrays (t0 [s], breaks (k + 1,), coefficients
(k, 2, 5) C-contiguous, hold angle (2,)): no copy. `out` (`OUT`) receives the body and a
violation's code (`first_violation`'s) and value. The calls keep the GIL (measured: when
they released it, the control thread's Python tick took it and the network thread waited
for its end, 40-70 µs more per segment while busy-polling); the server's lock is held over
them anyway. A
refusal's readable detail comes from the reference check
(`wambat.link.executor.Executor.submit_message`).
"""

from __future__ import annotations

import sys

import numba
import numpy as np

from wambat.link.protocol import HEADER, Verdict
from wambat.link.safety import SafetyLimits
from wambat.link.safety_kernel import first_violation, ranges_and_torques_at_ticks
from wambat.link.segment import arm_stop_limits
from wambat.trajectory.follow_through import magnitudes
from wambat.trajectory.follow_through_numba import MAX_BREAKS, MAX_PIECES, stop_pieces_into

__all__ = ["LITTLE_ENDIAN", "MOTION_BREAKS", "MOTION_PIECES", "OUT", "OUT_BODY", "OUT_CODE",
           "OUT_VALUE", "check_motion_arrays", "check_segment_message", "check_segment_start",
           "limits_config", "segment_motion_arrays", "stop_magnitudes", "warm_up"]

LITTLE_ENDIAN = sys.byteorder == "little"   # the kernel reads the body's f64 in host order
BODY_VALUES = 13                            # t_a, t*, T_f and 10 coefficients
OUT_CODE, OUT_VALUE, OUT_BODY = 0, 1, 2     # offsets in `out`
OUT = OUT_BODY + BODY_VALUES                # 15 floats
_CONFIG_SCALARS = 8     # continuity (3), max_lead, max_duration, rest, period, tol
CONFIG = _CONFIG_SCALARS + 10 + 10 + 10 + 4          # + limits lo, hi (5, 2), planar (10), drive
MOTION_PIECES = 1 + MAX_PIECES              # the swing and the stop's pieces
MOTION_BREAKS = MOTION_PIECES + 1


def stop_magnitudes() -> np.ndarray:
    """(2, 2) (A, J) per joint of the follow-through law within the configured arm's limits
    (`arm_stop_limits`, as `SwingSegment.motion` uses) [rad/s², rad/s³]."""
    return np.array([magnitudes(limits) for limits in arm_stop_limits()], dtype=float)


def limits_config(limits: SafetyLimits, planar_parameters: np.ndarray) -> np.ndarray:
    """(CONFIG,) the kernels' constants: `limits` and the arm's `planar_parameters` (10,)."""
    scalars = [*limits.continuity, limits.max_lead, limits.max_duration, limits.rest,
               limits.period, limits.tol]
    out = np.concatenate([scalars, limits.lo.reshape(-1), limits.hi.reshape(-1),
                          planar_parameters, limits.drive.reshape(-1)]).astype(float)
    assert out.shape == (CONFIG,), out.shape
    return out


@numba.njit(cache=True, nogil=True)
def _reference_at(t0, breaks, coefficients, hold, t, out):
    """`Motion.at(t)` of a motion's arrays: angle, velocity, acceleration into out (3, 2)."""
    s = t - t0
    k = coefficients.shape[0]
    if k == 0 or s >= breaks[k]:
        for j in range(2):
            out[0, j] = hold[j]
            out[1, j] = 0.0
            out[2, j] = 0.0
        return
    i = 0
    while i < k - 1 and s >= breaks[i + 1]:
        i += 1
    u = max(s, 0.0) - breaks[i]
    for j in range(2):
        c = coefficients[i, j]
        out[0, j] = (((c[4] * u + c[3]) * u + c[2]) * u + c[1]) * u + c[0]
        out[1, j] = ((4.0 * c[4] * u + 3.0 * c[3]) * u + 2.0 * c[2]) * u + c[1]
        out[2, j] = (12.0 * c[4] * u + 6.0 * c[3]) * u + 2.0 * c[2]


@numba.njit(cache=True)
def check_segment_start(message, offset, now, t0, breaks, coefficients, hold, config, out):
    """Steps 1-3 (`check_segment`'s finiteness, timing, continuity) of the segment message at
    `message[offset:]` (uint8, authenticated) against the running motion at its t_a (its
    arrays: t0, breaks, coefficients, hold);
    now: arm time of the next tick [s]; config: `limits_config`. The `Verdict` (int; 0: go
    on to the motion); out[OUT_BODY:] receives the body."""
    body = out[OUT_BODY:OUT_BODY + BODY_VALUES]
    raw = body.view(np.uint8)
    start = offset + 10                             # HEADER.size, checked at import
    for i in range(8 * BODY_VALUES):
        raw[i] = message[start + i]
    out[OUT_CODE] = -1.0
    out[OUT_VALUE] = np.nan
    for v in body:
        if not np.isfinite(v):
            return 6                                # NOT_FINITE
    t_a, t_star, T = body[0], body[1], body[2]
    tau = t_star - t_a
    if not (tau > 0.0 and T > 0.0 and tau + T <= config[4]):
        return 7                                    # BAD_TIMING
    if not (now <= t_a <= now + config[3]):
        return 7
    ref = np.empty((3, 2))
    _reference_at(t0, breaks, coefficients, hold, t_a, ref)
    for q in range(3):
        scale = 2.0 if q == 2 else 1.0              # θ̈(t_a) = 2 c2
        for j in range(2):
            if not abs(scale * body[3 + 5 * j + q] - ref[q, j]) <= config[q]:
                return 8                            # DISCONTINUOUS
    return 0


@numba.njit(cache=True)
def check_motion_arrays(t0, breaks, coefficients, hold, config, out):
    """`check_motion` (method "compiled") of a motion's arrays: the `Verdict` (int); on a
    limit violation out[OUT_CODE], out[OUT_VALUE] receive `first_violation`'s code and the
    value."""
    out[OUT_CODE] = -1.0
    out[OUT_VALUE] = np.nan
    k = coefficients.shape[0]
    if k > 0:                                       # at rest at the end of the last piece
        L = breaks[k] - breaks[k - 1]
        for j in range(2):
            f = coefficients[k - 1, j]
            v_end = abs(((4.0 * f[4] * L + 3.0 * f[3]) * L + 2.0 * f[2]) * L + f[1])
            a_end = abs((12.0 * f[4] * L + 6.0 * f[3]) * L + 2.0 * f[2])
            if not (v_end <= config[5] and a_end <= config[5]):
                return 14                           # NOT_AT_REST
        lo, hi = ranges_and_torques_at_ticks(coefficients, breaks, t0, config[6],
                                             config[28:38], config[38:40], config[40:42])
    else:                                           # a hold: one constant piece of length 0
        still = np.zeros((1, 2, 5))
        still[0, 0, 0], still[0, 1, 0] = hold[0], hold[1]
        lo, hi = ranges_and_torques_at_ticks(still, np.zeros(2), t0, config[6],
                                             config[28:38], config[38:40], config[40:42])
    code = first_violation(lo, hi, config[8:18].copy().reshape(5, 2),
                           config[18:28].copy().reshape(5, 2), config[7])
    if code < 0:
        return 0                                    # ACCEPTED
    q, j, side = code // 4, (code % 4) // 2, code % 2
    out[OUT_CODE] = code
    out[OUT_VALUE] = lo[q, j] if side else hi[q, j]
    return 9 + q                                    # ANGLE, VELOCITY, ..., TORQUE


@numba.njit(cache=True)
def segment_motion_arrays(body, stops, breaks, coefficients, hold):
    """`SwingSegment(*body[:3], body[3:].reshape(2, 5)).motion()` as arrays: body (13,) (t_a,
    t*, T_f, c0..c4 of J1 then J2, eq. (59)); stops: `stop_magnitudes()`; into breaks
    (MOTION_BREAKS,) [s from t_a], coefficients (MOTION_PIECES, 2, 5), hold (2,) [rad].
    Returns the number of pieces k (the motion: breaks[:k + 1], coefficients[:k], hold)."""
    t_a, t_star, T = body[0], body[1], body[2]
    tau = t_star - t_a
    state = np.empty((3, 2))                        # (θ, θ̇, θ̈) at t* of the quartic (59)
    for j in range(2):
        c0, c1, c2, c3, c4 = body[3 + 5 * j], body[4 + 5 * j], body[5 + 5 * j], \
            body[6 + 5 * j], body[7 + 5 * j]
        state[0, j] = (((c4 * tau + c3) * tau + c2) * tau + c1) * tau + c0
        state[1, j] = ((4.0 * c4 * tau + 3.0 * c3) * tau + 2.0 * c2) * tau + c1
        state[2, j] = (12.0 * c4 * tau + 6.0 * c3) * tau + 2.0 * c2
        for i in range(5):
            coefficients[0, j, i] = body[3 + 5 * j + i]
    stop_breaks = np.empty(MAX_BREAKS)
    n = stop_pieces_into(state[0], state[1], state[2], stops, stop_breaks, coefficients[1:])
    keep = 0                                        # the stop's pieces begun before T_f
    for i in range(n):
        if stop_breaks[i] < T:
            keep += 1
    breaks[0] = 0.0
    breaks[1] = tau
    for i in range(1, keep):
        breaks[1 + i] = tau + stop_breaks[i]
    if keep:
        b = stop_breaks[keep]
        breaks[1 + keep] = tau + (T if T < b else b)     # Python's min(b, T)
    k = 1 + keep
    u = breaks[k] - (breaks[k - 1] if k > 1 else 0.0)
    for j in range(2):
        c = coefficients[k - 1, j]
        hold[j] = (((c[4] * u + c[3]) * u + c[2]) * u + c[1]) * u + c[0]
    return k


@numba.njit(cache=True)
def check_segment_message(message, offset, now, t0, breaks, coefficients, hold, config, stops,
                          out, motion_breaks, motion_coefficients, motion_hold):
    """`check_segment_start`, then (if it passes) `segment_motion_arrays` into the motion
    buffers and `check_motion_arrays` of that motion, in one call: (the `Verdict` (int), the
    motion's number of pieces k, 0 before the motion is built)."""
    verdict = check_segment_start(message, offset, now, t0, breaks, coefficients, hold, config,
                                  out)
    if verdict != 0:
        return verdict, 0
    k = segment_motion_arrays(out[OUT_BODY:OUT_BODY + BODY_VALUES], stops, motion_breaks,
                              motion_coefficients, motion_hold)
    verdict = check_motion_arrays(out[OUT_BODY], motion_breaks[:k + 1], motion_coefficients[:k],
                                  motion_hold, config, out)
    return verdict, k


def warm_up(config: np.ndarray) -> None:
    """Compile (or load from numba's cache) the kernels for the server's argument types,
    before it listens: else the first segment would wait for them, holding the lock."""
    breaks, coefficients, hold = np.zeros(1), np.zeros((0, 2, 5)), np.zeros(2)
    out = np.zeros(OUT)
    message = np.zeros(HEADER.size + 8 * BODY_VALUES, dtype=np.uint8)
    check_segment_start(message, 0, 0.0, 0.0, breaks, coefficients, hold, config, out)
    check_motion_arrays(0.0, breaks, coefficients, hold, config, out)
    body = np.frombuffer(np.array([0.0, 0.1, 0.1] + [0.0] * 10).tobytes(), dtype=np.uint8)
    message[HEADER.size:] = body
    check_segment_message(message, 0, 0.0, 0.0, breaks, coefficients, hold, config,
                          stop_magnitudes(), out, np.zeros(MOTION_BREAKS),
                          np.zeros((MOTION_PIECES, 2, 5)), np.zeros(2))


assert HEADER.size == 10
assert [int(v) for v in (Verdict.NOT_FINITE, Verdict.BAD_TIMING, Verdict.DISCONTINUOUS,
                         Verdict.NOT_AT_REST, Verdict.ANGLE, Verdict.TORQUE)] == \
    [6, 7, 8, 14, 9, 13]
