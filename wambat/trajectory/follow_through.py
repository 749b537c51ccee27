"""The follow-through: the arm's one law from the batting state at t* to rest.

The paper plans each joint to its batting state (φ*, ω*) at t* (Section 5.3, eqs. (59)-(64))
and says nothing of what follows. Here every joint stops along the *time-optimal jerk-limited
stop*: from (θ, ω, α) at t* (α the swing's acceleration there, so angle, velocity and
acceleration are continuous) to ω = α = 0, with |jerk| ≤ J and |α| ≤ A of the joint
(`config/arm.toml`; the smaller magnitude of each range, less 1e-6 of it). It has at most
three phases of constant jerk (this project's derivation; the paper has none):

- let v₁ = ω + α|α|/(2J), the velocity reached by bringing α to zero at once; σ = sgn(v₁)
  (+1 for v₁ = 0) is the side the velocity must leave, and in the mirrored variables
  w = σω, a = σα the stop reduces a positive velocity;
- phase 1: jerk −σJ from a to the peak a_p = −√(J w + a²/2) (clipped to −A), t₁ = (a − a_p)/J;
- phase 2: acceleration a_p = −A held for t₂ = (w + a²/(2J) − A²/J)/A when the peak is clipped
  (else t₂ = 0); a state braking harder than Ψ at t* (a < −A, only from a swing that broke
  its limits) first goes back to −A at jerk +σJ, t₁ = (−A − a)/J, t₂ = (w − a²/(2J))/A;
- phase 3: jerk +σJ back to α = 0, t₃ = −a_p/J; the velocity reaches 0 with it
  (w + (a² − a_p²)/(2J) + a_p t₂ − a_p²/(2J) = 0 is how a_p and t₂ are chosen).

No stop reaches rest sooner, and none overshoots the velocity less: the largest |ω| along it
is max(|ω|, |v₁|) when α pushes ω away from zero (the velocity is monotone once α has
changed sign). So a batting state from which this stop leaves the velocity range or the
joint stops cannot be stopped within the limits by any law (the planner's stop constraint,
`wambat.planning.stopping`). The travel and the stopping angle are in closed form; the angle's
extremes are its ends and, when the velocity changes sign in phase 1, the angle there.

Shapes: `stop_phases` broadcasts over arrays of states; `JointStop` is one joint;
`FollowThrough` both joints, as pieces with common break times (the link's `Motion`).
Units: rad, rad/s, rad/s², rad/s³, s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError

__all__ = ["STOP_OK", "STOP_REASONS", "FollowThrough", "JointStop", "follow_through",
           "magnitudes", "pieces", "scalar_phases", "scalar_reason", "stop_phases",
           "stop_pieces", "stop_reasons"]

TOL = 1e-9          # slack on every limit, as the arm side's check (`wambat.link.safety`)
MARGIN = 1e-6       # the stop rides A and J less this fraction: no referee's interpolation
                    # at a corner of α (up to 2e-8 of A measured) sees a limit crossed
STOP_OK = 0
STOP_REASONS = {1: "acceleration at t* outside the range", 2: "velocity leaves the range",
                3: "angle leaves the joint stops", 4: "not finite"}


@functools.lru_cache(maxsize=64)
def magnitudes(limits: JointLimits) -> tuple[float, float]:
    """(A, J): the smaller magnitude of the acceleration and of the jerk range, less the
    relative `MARGIN` [rad/s², rad/s³]."""
    a = min(-float(limits.acceleration[0]), float(limits.acceleration[1])) * (1.0 - MARGIN)
    j = min(-float(limits.jerk[0]), float(limits.jerk[1])) * (1.0 - MARGIN)
    if not (a > 0.0 and j > 0.0):
        raise InputError(f"acceleration {limits.acceleration!r} and jerk {limits.jerk!r} ranges "
                         "must each hold 0 strictly inside")
    return a, j


@dataclass(frozen=True)
class Phases:
    """The stop of arrays of states (shape S): durations (S + (3,)), jerks (S + (3,)), and
    the closed-form figures: duration, stop angle, the velocity's and angle's extremes."""

    durations: np.ndarray
    jerks: np.ndarray
    duration: np.ndarray
    stop_angle: np.ndarray
    velocity_min: np.ndarray
    velocity_max: np.ndarray
    angle_min: np.ndarray
    angle_max: np.ndarray


def _advance(theta, omega, alpha, jerk, t):
    """State after time t of constant jerk (each array)."""
    return (theta + t * (omega + t * (0.5 * alpha + t * jerk / 6.0)),
            omega + t * (alpha + 0.5 * t * jerk), alpha + t * jerk)


def stop_phases(angle, velocity, acceleration, a_max: float, j_max: float) -> Phases:
    """The time-optimal stop (module docstring) of states (θ, ω, α) (arrays, broadcast) with
    |α| ≤ a_max, |jerk| ≤ j_max. A state with |α| > a_max gets the same formulas (α is
    brought to zero from where it is) and is flagged by `stop_reasons`."""
    theta, omega, alpha = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                for x in (angle, velocity, acceleration)))
    A, J = float(a_max), float(j_max)
    with np.errstate(invalid="ignore"):
        v1 = omega + alpha * np.abs(alpha) / (2.0 * J)
        sigma = np.where(v1 < 0.0, -1.0, 1.0)
        w, a = sigma * omega, sigma * alpha
        peak = -np.sqrt(np.maximum(J * w + 0.5 * a * a, 0.0))
        clipped = peak < -A
        a_p = np.where(clipped, -A, peak)
        t2 = np.where(clipped, np.maximum((w + a * a / (2.0 * J) - A * A / J) / A, 0.0), 0.0)
        t1 = np.maximum((a - a_p) / J, 0.0)
        over = a < -A                # braking beyond Ψ at t*: first back to −A at +J
        t1 = np.where(over, (-A - a) / J, t1)
        t2 = np.where(over, np.maximum((w - a * a / (2.0 * J)) / A, 0.0), t2)
        t3 = -a_p / J
    durations = np.stack([t1, t2, t3], axis=-1)
    jerks = np.stack([np.where(over, sigma, -sigma) * J, np.zeros_like(sigma), sigma * J],
                     axis=-1)
    state = (theta, omega, alpha)
    for k in range(3):
        state = _advance(*state, jerks[..., k], durations[..., k])
    stop = state[0]
    # velocity extremes: ω, 0 and, when a > 0, the peak w + a²/(2J) where phase 1 has α = 0
    bump = np.where(a > 0.0, sigma * (w + a * a / (2.0 * J)), omega)
    v_lo = np.minimum(np.minimum(omega, 0.0), bump)
    v_hi = np.maximum(np.maximum(omega, 0.0), bump)
    # angle extremes: both ends and, when w < 0 < a, the velocity's zero in phase 1
    with np.errstate(invalid="ignore"):
        t0 = (a - np.sqrt(np.maximum(a * a + 2.0 * J * w, 0.0))) / J
    turn = _advance(theta, omega, alpha, jerks[..., 0], t0)[0]
    turn = np.where((a > 0.0) & (w < 0.0), turn, theta)
    return Phases(durations, jerks, durations.sum(axis=-1), stop,
                  v_lo, v_hi, np.minimum(np.minimum(theta, stop), turn),
                  np.maximum(np.maximum(theta, stop), turn))


def scalar_phases(velocity: float, acceleration: float, a_max: float, j_max: float
                  ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """`stop_phases`' durations and jerks of one state in Python floats (the same formulas,
    for the arm side's per-segment path; tested equal to the array version)."""
    J, A = j_max, a_max
    v1 = velocity + acceleration * abs(acceleration) / (2.0 * J)
    sigma = -1.0 if v1 < 0.0 else 1.0
    w, a = sigma * velocity, sigma * acceleration
    peak = -math.sqrt(max(J * w + 0.5 * a * a, 0.0))
    a_p, t2 = peak, 0.0
    if peak < -A:
        a_p, t2 = -A, max((w + a * a / (2.0 * J) - A * A / J) / A, 0.0)
    if a < -A:                   # braking beyond Ψ at t*: first back to −A at +J
        return (((-A - a) / J, max((w - a * a / (2.0 * J)) / A, 0.0), -a_p / J),
                (sigma * J, 0.0, sigma * J))
    t1 = max((a - a_p) / J, 0.0)
    return (t1, t2, -a_p / J), (-sigma * J, 0.0, sigma * J)


def scalar_reason(angle: float, velocity: float, acceleration: float, limits: JointLimits,
                  angle_range: tuple[float, float] | None = None
                  ) -> tuple[int, float, float, tuple[float, float], tuple[float, float]]:
    """`stop_reasons` of one state in Python floats (tens of microseconds less than the
    array form; tested equal): (reason code, duration, stop angle, velocity (min, max),
    angle (min, max))."""
    A, J = magnitudes(limits)
    theta, omega, alpha = float(angle), float(velocity), float(acceleration)
    if not all(map(math.isfinite, (theta, omega, alpha))):
        return 4, math.nan, math.nan, (math.nan, math.nan), (math.nan, math.nan)
    durations, jerks = scalar_phases(omega, alpha, A, J)
    state = (theta, omega, alpha)
    for jerk, t in zip(jerks, durations, strict=True):
        state = _advance(*state, jerk, t)
    stop = state[0]
    sigma = jerks[2] / J                      # +1 or −1: the side the velocity leaves
    w, a = sigma * omega, sigma * alpha
    bump = sigma * (w + a * a / (2.0 * J)) if a > 0.0 else omega
    v_lo, v_hi = min(omega, 0.0, bump), max(omega, 0.0, bump)
    turn = theta
    if a > 0.0 and w < 0.0:
        t0 = (a - math.sqrt(max(a * a + 2.0 * J * w, 0.0))) / J
        turn = _advance(theta, omega, alpha, jerks[0], t0)[0]
    a_lo, a_hi = min(theta, stop, turn), max(theta, stop, turn)
    lo, hi = limits.angle if angle_range is None else angle_range
    code = 0
    if not (a_lo >= lo - TOL and a_hi <= hi + TOL):
        code = 3
    if not (v_lo >= limits.velocity[0] - TOL and v_hi <= limits.velocity[1] + TOL):
        code = 2
    if not (limits.acceleration[0] - TOL <= alpha <= limits.acceleration[1] + TOL):
        code = 1
    if not (math.isfinite(stop) and math.isfinite(sum(durations))):
        code = 4
    return code, sum(durations), stop, (v_lo, v_hi), (a_lo, a_hi)


def stop_reasons(angle, velocity, acceleration, limits: JointLimits,
                 angle_range: tuple[float, float] | None = None) -> tuple[np.ndarray, Phases]:
    """Whether each state (arrays, broadcast) can stop within `limits`: reason codes
    (`STOP_REASONS`, 0 = it can) and the stop. angle_range: the joint stops the stop must keep
    within (default `limits.angle`)."""
    A, J = magnitudes(limits)
    lo, hi = limits.angle if angle_range is None else angle_range
    ph = stop_phases(angle, velocity, acceleration, A, J)
    alpha = np.broadcast_to(np.asarray(acceleration, float), ph.duration.shape)
    reason = np.zeros(ph.duration.shape, dtype=np.int64)
    angle_bad = ~((ph.angle_min >= lo - TOL) & (ph.angle_max <= hi + TOL))
    velocity_bad = ~((ph.velocity_min >= limits.velocity[0] - TOL)
                     & (ph.velocity_max <= limits.velocity[1] + TOL))
    accel_bad = ~((alpha >= limits.acceleration[0] - TOL) & (alpha <= limits.acceleration[1] + TOL))
    finite = np.isfinite(ph.stop_angle) & np.isfinite(ph.duration)
    for code, bad in ((3, angle_bad), (2, velocity_bad), (1, accel_bad), (4, ~finite)):
        reason = np.where(bad, code, reason)          # the later, the more basic, wins
    return reason, ph


@dataclass(frozen=True)
class JointStop:
    """One joint's stop from (angle, velocity, acceleration) at s = 0 (t*): three phases of
    constant jerk (`durations`, `jerks`, each (3,)), then rest at `stop_angle` from
    s = `duration`. `travel` = stop_angle − angle [rad]."""

    angle: float
    velocity: float
    acceleration: float
    durations: tuple[float, float, float]
    jerks: tuple[float, float, float]

    @classmethod
    def of(cls, angle: float, velocity: float, acceleration: float,
           limits: JointLimits) -> JointStop:
        """The time-optimal stop of one state within `limits` (it may break them: see
        `stop_reasons`)."""
        durations, jerks = scalar_phases(float(velocity), float(acceleration),
                                         *magnitudes(limits))
        return cls(float(angle), float(velocity), float(acceleration), durations, jerks)

    def __post_init__(self) -> None:
        t1, t2, t3 = self.durations                      # kept as Python floats: the arm
        object.__setattr__(self, "_breaks", (0.0, t1, t1 + t2, t1 + t2 + t3))   # side's path
        out = [(self.angle, self.velocity, self.acceleration)]
        for jerk, t in zip(self.jerks, self.durations, strict=True):
            theta, omega, alpha = _advance(*out[-1], jerk, t)
            out.append((float(theta), float(omega), float(alpha)))
        object.__setattr__(self, "_starts", tuple(out))

    @property
    def breaks(self) -> np.ndarray:
        """(4,) phase boundaries [s from t*]."""
        return np.array(self.__dict__["_breaks"])

    @property
    def duration(self) -> float:
        return self.__dict__["_breaks"][3]

    def phase_starts(self) -> list[tuple[float, float, float]]:
        """(θ, ω, α) at the start of each phase and at the end (4 states)."""
        return list(self.__dict__["_starts"])

    @property
    def stop_angle(self) -> float:
        return self.__dict__["_starts"][3][0]

    @property
    def travel(self) -> float:
        return self.stop_angle - self.angle

    def state_at(self, s: float) -> tuple[float, float, float, float]:
        """(θ, ω, α, jerk) at one s ≥ 0 [s], from the start of its phase (at rest after)."""
        starts, b = self.__dict__["_starts"], self.__dict__["_breaks"]
        for k in range(3):
            if s < b[k + 1]:
                th, om, al = starts[k]
                theta, omega, alpha = _advance(th, om, al, self.jerks[k], max(s, 0.0) - b[k])
                return float(theta), float(omega), float(alpha), self.jerks[k]
        return starts[3][0], 0.0, 0.0, 0.0

    def sample(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(θ, ω, α) at times s (any shape) [s from t*] (the `Trajectory` protocol)."""
        values = self._sample(s)
        return values[0], values[1], values[2]

    def jerk(self, s) -> np.ndarray:
        return self._sample(s)[3]

    def _sample(self, s) -> tuple[np.ndarray, ...]:
        s = np.asarray(s, dtype=float)
        starts, b = self.phase_starts(), self.breaks
        out = [np.full(s.shape, starts[-1][0]), np.zeros(s.shape), np.zeros(s.shape),
               np.zeros(s.shape)]
        for k in range(2, -1, -1):               # earlier phases overwrite: s < b[k + 1]
            on = s < b[k + 1]
            u = np.maximum(s, 0.0) - b[k]
            theta, omega, alpha = _advance(*starts[k], self.jerks[k], u)
            for o, v in zip(out, (theta, omega, alpha, np.full(s.shape, self.jerks[k])),
                            strict=True):
                o[on] = np.broadcast_to(v, s.shape)[on]
        return tuple(out)


@dataclass(frozen=True)
class FollowThrough:
    """Both joints' stops (`joints`) as pieces with common breaks: `breaks` (k + 1,) [s from
    t*], `coefficients` (k, 2, 5) c0..c4 of each piece in its own time (c4 = 0: cubics), the
    form of the link's `Motion`. `duration` = the later joint's stop; `reasons` (2,) the
    `stop_reasons` code of each joint (0: within every limit and the joint stops)."""

    joints: tuple[JointStop, JointStop]
    breaks: np.ndarray
    coefficients: np.ndarray
    reasons: tuple[int, int]

    @property
    def duration(self) -> float:
        return float(self.breaks[-1])

    @property
    def stop_angle(self) -> np.ndarray:
        return np.array([j.stop_angle for j in self.joints])

    @property
    def ok(self) -> bool:
        return self.reasons == (STOP_OK, STOP_OK)

    def why(self) -> str:
        """What breaks a limit, or ""."""
        return "; ".join(f"J{k + 1}: {STOP_REASONS[r]}" for k, r in enumerate(self.reasons) if r)


def follow_through(angle, velocity, acceleration, limits: Sequence[JointLimits],
                   angle_ranges: Sequence[tuple[float, float]] | None = None) -> FollowThrough:
    """The follow-through of both joints from their batting state (each (2,)) within
    `limits` (per joint); angle_ranges: the joint stops to judge the travel against (default
    each `limits[k].angle`)."""
    state = [np.asarray(x, dtype=float).reshape(2).tolist()
             for x in (angle, velocity, acceleration)]
    joints, reasons = [], []
    for k in range(2):
        rng = None if angle_ranges is None else angle_ranges[k]
        code, _ = stop_reasons(state[0][k], state[1][k], state[2][k], limits[k], rng)
        reasons.append(int(code))
        joints.append(JointStop.of(state[0][k], state[1][k], state[2][k], limits[k]))
    breaks, coefficients = pieces(joints[0], joints[1])
    return FollowThrough((joints[0], joints[1]), np.array(breaks),
                         np.array(coefficients, dtype=float).reshape(-1, 2, 5),
                         (reasons[0], reasons[1]))


def _table(theta: float, omega: float, alpha: float, A: float, J: float):
    """One joint's stop as (breaks (4,), phase-start states (4,), jerks (3,)), Python floats."""
    (t1, t2, t3), jerks = scalar_phases(omega, alpha, A, J)
    starts = [(theta, omega, alpha)]
    for jerk, t in ((jerks[0], t1), (0.0, t2), (jerks[2], t3)):
        th, om, al = starts[-1]
        starts.append((th + t * (om + t * (0.5 * al + t * jerk / 6.0)),
                       om + t * (al + 0.5 * t * jerk), al + t * jerk))
    return (0.0, t1, t1 + t2, t1 + t2 + t3), starts, jerks


def stop_pieces(angle: Sequence[float], velocity: Sequence[float],
                acceleration: Sequence[float], limits: Sequence[JointLimits]
                ) -> tuple[list[float], list]:
    """`pieces` of both joints' stops straight from their states (2 each) and `limits`, in
    Python floats without the dataclasses: the arm side's per-segment path (equal to
    `pieces(JointStop.of(...), JointStop.of(...))`, tested)."""
    tables = [_table(float(angle[k]), float(velocity[k]), float(acceleration[k]),
                     *magnitudes(limits[k])) for k in range(2)]
    last = max(tables[0][0][3], tables[1][0][3])
    breaks = sorted({b for t in tables for b in t[0] if b <= last})
    if len(breaks) < 2:
        return [0.0], []
    coefficients = []
    for u in breaks[:-1]:
        row = []
        for b, starts, jerks in tables:
            if u >= b[3]:
                row.append((starts[3][0], 0.0, 0.0, 0.0, 0.0))
                continue
            k = 0 if u < b[1] else (1 if u < b[2] else 2)
            jerk = (jerks[0], 0.0, jerks[2])[k]
            th, om, al = starts[k]
            t = u - b[k]
            row.append((th + t * (om + t * (0.5 * al + t * jerk / 6.0)),
                        om + t * (al + 0.5 * t * jerk), 0.5 * (al + t * jerk), jerk / 6.0, 0.0))
        coefficients.append(row)
    return breaks, coefficients


def pieces(first: JointStop, second: JointStop) -> tuple[list[float], list]:
    """Both stops on common breaks (Python floats): breaks (k + 1) [s from t*] and, per piece,
    per joint, c0..c4 in the piece's own time (c4 = 0); no piece when both are at rest."""
    joints = (first, second)
    ends = [j.__dict__["_breaks"] for j in joints]
    last = max(e[-1] for e in ends)
    breaks = sorted({b for e in ends for b in e if b <= last})
    if len(breaks) < 2:
        return [0.0], []
    coefficients = []
    for u in breaks[:-1]:
        row = []
        for joint in joints:
            theta, omega, alpha, jerk = joint.state_at(u)
            row.append((theta, omega, 0.5 * alpha, jerk / 6.0, 0.0))
        coefficients.append(row)
    return breaks, coefficients
