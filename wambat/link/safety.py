"""The arm side's own checks of every motion before it runs, independent of the planner.

A segment is refused whole (a `Verdict` with a detail, never an exception) unless:

1. every number is finite (`NOT_FINITE`);
2. its times make sense: t_a < t*, 0 < T_f, t* − t_a + T_f ≤ `max_duration`, and t_a lies
   between the next control tick and `max_lead` ahead (`BAD_TIMING`);
3. it continues the running reference at t_a: angle, velocity and acceleration of eq. (59)'s
   c0, c1, 2 c2 within `continuity` of the reference there (`DISCONTINUOUS`);
4. along the whole motion (swing and follow-through) angle, velocity, acceleration and jerk
   stay in the joint limits, the angle range being the configuration's range intersected
   with the WAM's own joint stops from the URDF (`ANGLE` ... `JERK`); the torque
   τ = M(φ) φ̈ + C(φ, φ̇) φ̇ + g(φ) + I_a φ̈ + b φ̇ (the planar arm, plus the drives' reflected
   inertia I_a and viscous friction b of the WAM: a torque the drives must really give)
   stays in the torque limits at every control tick the arm will command (`TORQUE`); and the
   motion ends at rest (`NOT_AT_REST`).

Three methods for step 4 (registry `METHODS`), none using the planner's closed-form roots
(`wambat.trajectory.roots`): "compiled" (the default; `wambat.link.safety_kernel`: roots by
monotone bracketing and bisection, the torques in the same compiled pass; tens of
microseconds); "numpy" finds the extremes of each quartic piece from the real parts of the
eigenvalues of its derivative's companion matrix (extra candidates only add true values of
the function, so complex pairs are evaluated too) and the torques with
`Arm.inverse_dynamics`; "dense" runs the shared referee
`wambat.trajectory.dense_check.dense_check` at 10 kHz with its refinement (tens of
milliseconds per segment). Tests check that all three agree.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.link.protocol import Verdict
from wambat.link.safety_kernel import (
    first_violation,
    planar_parameters,
    ranges_and_torques_at_ticks,
)
from wambat.link.segment import Motion, SwingSegment
from wambat.model.arm.drives import CONTROL_PERIOD, DRIVE_ARMATURE, DRIVE_VISCOUS_FRICTION
from wambat.trajectory.dense_check import dense_check

__all__ = ["DEFAULT_METHOD", "METHODS", "SafetyCheck", "SafetyLimits", "check_motion",
           "check_segment"]

DEGENERATE = 1e-12                  # |leading coefficient| / max |coefficient| below: lower degree
DENSE_RATE_HZ = 10_000.0            # the referee's sampling rate for method "dense"
_QUANTITIES = (("angle", Verdict.ANGLE, "rad"), ("velocity", Verdict.VELOCITY, "rad/s"),
               ("acceleration", Verdict.ACCELERATION, "rad/s²"), ("jerk", Verdict.JERK, "rad/s³"))


@dataclass(frozen=True)
class SafetyLimits:
    """What the arm accepts. Build with `SafetyLimits.from_arm(arm)`.

    joints: the two joints' limits, angle ranges already within the WAM's stops;
    armature, viscous: drive terms added to the torque (per joint); continuity: tolerances
    (angle [rad], velocity [rad/s], acceleration [rad/s²]) at t_a; max_lead: how far ahead
    t_a may lie [s]; max_duration: longest swing + follow-through [s]; rest: largest |θ̇|,
    |θ̈| at the end; period: control period [s]; tol: slack on every limit.
    """

    joints: tuple[JointLimits, JointLimits]
    armature: tuple[float, float] = DRIVE_ARMATURE
    viscous: tuple[float, float] = DRIVE_VISCOUS_FRICTION
    continuity: tuple[float, float, float] = (1e-6, 1e-5, 1e-3)
    max_lead: float = 1.0
    max_duration: float = 5.0
    rest: float = 1e-6
    period: float = CONTROL_PERIOD
    tol: float = 1e-9
    lo: np.ndarray = field(init=False, repr=False)
    hi: np.ndarray = field(init=False, repr=False)
    drive: np.ndarray = field(init=False, repr=False)    # (2, 2): armature, viscous

    def __post_init__(self) -> None:
        if len(self.joints) != 2:
            raise InputError(f"joints has {len(self.joints)} entries, expected 2")
        for name in ("max_lead", "max_duration", "period"):
            if not float(getattr(self, name)) > 0.0:
                raise InputError(f"{name} = {getattr(self, name)!r} must be > 0 [s]")
        names = [q for q, _, _ in _QUANTITIES] + ["torque"]
        object.__setattr__(self, "lo", np.array([[getattr(j, q)[0] for j in self.joints]
                                                 for q in names]))           # (5, 2)
        object.__setattr__(self, "hi", np.array([[getattr(j, q)[1] for j in self.joints]
                                                 for q in names]))
        object.__setattr__(self, "drive", np.array([self.armature, self.viscous], dtype=float))

    @classmethod
    def from_arm(cls, arm, **kwargs) -> SafetyLimits:
        """The arm's configured limits with each angle range cut to the URDF's joint stops."""
        joints = []
        for limit, stop in zip(arm.limits, arm.wam_ranges(), strict=True):
            lo, hi = max(limit.angle[0], stop[0]), min(limit.angle[1], stop[1])
            joints.append(JointLimits((lo, hi), limit.velocity, limit.acceleration,
                                      limit.jerk, limit.torque))
        return cls(tuple(joints), **kwargs)  # type: ignore[arg-type]


@dataclass(frozen=True)
class SafetyCheck:
    """Outcome of a check: `verdict` (ACCEPTED or why not) and a readable `detail`."""

    verdict: Verdict
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.verdict is Verdict.ACCEPTED


def _cubic_root_real_parts(p: np.ndarray) -> np.ndarray:
    """(n, 3) real parts of the roots of cubics p (n, 4), low to high, by the eigenvalues of
    their companion matrices; a degenerate cubic (|lead| ≤ DEGENERATE · max |p|) falls back
    to its quadratic. Complex pairs give their real part (evaluating there is harmless)."""
    out = np.full((len(p), 3), np.nan)
    full = np.abs(p[:, 3]) > DEGENERATE * np.max(np.abs(p), axis=1)
    if full.any():
        q = p[full, :3] / p[full, 3:]                                # monic
        C = np.zeros((len(q), 3, 3))
        C[:, 1, 0] = C[:, 2, 1] = 1.0                                # companion matrix
        C[:, :, 2] = -q
        out[full] = np.linalg.eigvals(C).real
    if not full.all():
        out[~full, :2] = _quadratic_root_real_parts(p[~full, :3])
    return out


def _quadratic_root_real_parts(p: np.ndarray) -> np.ndarray:
    """(n, 2) real parts of the roots of quadratics p (n, 3), low to high (NaN if none)."""
    c, b, a = p[:, 0], p[:, 1], p[:, 2]
    with np.errstate(all="ignore"):
        quadratic = np.abs(a) > DEGENERATE * np.max(np.abs(p), axis=1)
        root = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
        r1 = np.where(quadratic, (-b - root) / (2.0 * a), -c / b)
        r2 = np.where(quadratic, (-b + root) / (2.0 * a), np.nan)
    return np.stack([r1, r2], axis=-1)


DERIVATIVE = np.array([[1, 1, 1, 1, 1], [0, 1, 2, 3, 4], [0, 0, 2, 6, 12],
                       [0, 0, 0, 6, 24]], dtype=float)   # d^r/ds^r of s^i is D[r, i] s^(i−r)


def _exact_ranges(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(4, 2) min and max of angle, velocity, acceleration, jerk per joint over the motion.

    Candidates of quantity r (the r-th derivative) on each piece [0, L]: both ends and the
    roots in (0, L) of the (r + 1)-th derivative (cubic, quadratic, linear, none).
    """
    c = motion.coefficients                                          # (k, 2, 5)
    k = len(c)
    P = c.reshape(2 * k, 5)                                          # rows: piece, joint
    L = np.repeat(np.diff(motion.breaks), 2)                         # (n,)
    with np.errstate(all="ignore"):
        stationary = [_cubic_root_real_parts(P[:, 1:] * DERIVATIVE[1, 1:]),
                      _quadratic_root_real_parts(P[:, 2:] * DERIVATIVE[2, 2:]),
                      (-P[:, 3] / (4.0 * P[:, 4]))[:, None],
                      np.empty((2 * k, 0))]
    lo, hi = np.empty((4, 2)), np.empty((4, 2))
    for r in range(4):
        u = np.concatenate([np.zeros((2 * k, 1)), L[:, None], stationary[r]], axis=1)
        inside = (u >= 0.0) & (u <= L[:, None])
        u = np.where(inside, u, 0.0)                                 # (n, m) local times
        coef = P * DERIVATIVE[r]                                     # (n, 5): s^(i−r) terms
        powers = u[..., None] ** np.maximum(np.arange(5) - r, 0)     # (n, m, 5)
        values = np.einsum("nmi,ni->nm", powers, coef)
        values = np.where(inside, values, values[:, :1]).reshape(k, 2, -1)
        lo[r], hi[r] = values.min(axis=(0, 2)), values.max(axis=(0, 2))
    return lo, hi


def _tick_times(motion: Motion, period: float) -> np.ndarray:
    """The control ticks within the motion, plus its start and end [arm time, s]."""
    first = np.ceil(motion.t0 / period) * period
    ticks = first + period * np.arange(max(int(np.floor((motion.end - first) / period)) + 1, 0))
    return np.concatenate([[motion.t0], ticks, [motion.end]])


def _torques(arm, motion: Motion, limits: SafetyLimits, times: np.ndarray) -> np.ndarray:
    """(m, 2) drive torques [N m] at arm times (m,)."""
    angle, velocity, acceleration, _ = (v.T for v in motion.state(times))
    return (arm.inverse_dynamics(angle, velocity, acceleration)
            + np.asarray(limits.armature) * acceleration + np.asarray(limits.viscous) * velocity)


def _verdict_for(name_index: int, joint: int, value: float, limits: SafetyLimits) -> SafetyCheck:
    name, verdict, unit = (_QUANTITIES + (("torque", Verdict.TORQUE, "N m"),))[name_index]
    return SafetyCheck(verdict, f"J{joint + 1} {name} reaches {value:.6g} {unit}, outside "
                                f"[{limits.lo[name_index, joint]:g}, "
                                f"{limits.hi[name_index, joint]:g}]")


def _first_violation(lo: np.ndarray, hi: np.ndarray, limits: SafetyLimits) -> SafetyCheck:
    """The first quantity (angle .. torque) of `lo`, `hi` (q, 2) outside its limits."""
    code = first_violation(lo, hi, limits.lo, limits.hi, limits.tol)     # NaN fails too
    if code < 0:
        return SafetyCheck(Verdict.ACCEPTED)
    q, j, side = code // 4, (code % 4) // 2, code % 2
    return _verdict_for(q, j, (lo if side else hi)[q, j], limits)


def _check_numpy(arm, motion: Motion, limits: SafetyLimits) -> SafetyCheck:
    lo, hi = _exact_ranges(motion)
    tau = _torques(arm, motion, limits, _tick_times(motion, limits.period))
    return _first_violation(np.vstack([lo, tau.min(axis=0)]), np.vstack([hi, tau.max(axis=0)]),
                            limits)


@dataclass(frozen=True)
class _JointView:
    """One joint of a motion as a `Trajectory` for the dense referee (times from t0)."""

    motion: Motion
    joint: int
    ok: bool = True
    reason: int = 0

    @property
    def duration(self) -> float:
        return self.motion.duration

    def sample(self, s):
        return tuple(v[self.joint] for v in self.motion.state(self.motion.t0 + np.asarray(s))[:3])

    def jerk(self, s):
        return self.motion.state(self.motion.t0 + np.asarray(s))[3][self.joint]


def _check_dense(arm, motion: Motion, limits: SafetyLimits) -> SafetyCheck:
    lo, hi = np.empty((5, 2)), np.empty((5, 2))
    for j in range(2):
        def torque(s, *_, joint=j):
            return _torques(arm, motion, limits, motion.t0 + s)[:, joint]
        report = dense_check(_JointView(motion, j), limits.joints[j], rate_hz=DENSE_RATE_HZ,
                             torque=torque)
        for q, name in enumerate(("angle", "velocity", "acceleration", "jerk", "torque")):
            lo[q, j] = float(report.limits[name].min)
            hi[q, j] = float(report.limits[name].max)
    return _first_violation(lo, hi, limits)


@functools.lru_cache(maxsize=8)
def _kernel_parameters(planar) -> np.ndarray:
    """`planar_parameters` of a planar model (frozen, hashed by value), built once."""
    out = planar_parameters(planar)
    out.setflags(write=False)
    return out


def _check_compiled(arm, motion: Motion, limits: SafetyLimits) -> SafetyCheck:
    coefficients, breaks = np.ascontiguousarray(motion.coefficients), motion.breaks
    if len(coefficients) == 0:          # a hold: one constant piece of length 0 (the kernel
        coefficients = np.zeros((1, 2, 5))              # reads a piece at every tick)
        coefficients[0, :, 0] = motion.hold_angle
        breaks = np.zeros(2)
    lo, hi = ranges_and_torques_at_ticks(coefficients, breaks, motion.t0, limits.period,
                                         _kernel_parameters(arm.planar), limits.drive[0],
                                         limits.drive[1])
    return _first_violation(lo, hi, limits)


METHODS: dict[str, Callable[[object, Motion, SafetyLimits], SafetyCheck]] = {
    "compiled": _check_compiled, "numpy": _check_numpy, "dense": _check_dense}
DEFAULT_METHOD = "compiled"


def check_motion(arm, motion: Motion, limits: SafetyLimits, method: str = DEFAULT_METHOD
                 ) -> SafetyCheck:
    """Step 4 of the module docstring for a whole `Motion` (the arm: `wambat.model.arm.Arm`)."""
    if method not in METHODS:
        raise InputError(f"method = {method!r} is unknown; valid: {', '.join(METHODS)}")
    if len(motion.coefficients):
        L = float(motion.breaks[-1] - motion.breaks[-2])
        ends = []
        for _, c1, c2, c3, c4 in motion.coefficients[-1].tolist():   # last piece, at its end
            ends.append(abs(((4.0 * c4 * L + 3.0 * c3) * L + 2.0 * c2) * L + c1))
            ends.append(abs((12.0 * c4 * L + 6.0 * c3) * L + 2.0 * c2))
        if not all(e <= limits.rest for e in ends):                   # NaN fails too
            worst = max(ends, key=lambda e: math.inf if math.isnan(e) else e)
            return SafetyCheck(Verdict.NOT_AT_REST, f"|velocity|, |acceleration| at the end "
                                                    f"reach {worst:.3g} > {limits.rest:g}")
    return METHODS[method](arm, motion, limits)


def check_segment(arm, segment: SwingSegment, reference: tuple[np.ndarray, ...], now: float,
                  limits: SafetyLimits, method: str = DEFAULT_METHOD) -> SafetyCheck:
    """Steps 1-4 for a received segment; `reference`: (angle, velocity, acceleration) (2,)
    each, the running reference at segment.t_a; now: the arm time of the next tick [s]."""
    c = segment.coefficients.tolist()                                  # (2, 5) floats
    times = (segment.t_a, segment.t_star, segment.follow_through)
    if not all(map(math.isfinite, (*times, *c[0], *c[1]))):
        return SafetyCheck(Verdict.NOT_FINITE, f"segment times {times} or coefficients "
                                               "hold a NaN or infinity")
    total = segment.tau + segment.follow_through
    if not (segment.tau > 0.0 and segment.follow_through > 0.0 and total <= limits.max_duration):
        return SafetyCheck(Verdict.BAD_TIMING, f"t* − t_a = {segment.tau:.6g} s and T_f = "
                           f"{segment.follow_through:.6g} s must be > 0, sum <= "
                           f"{limits.max_duration:g} s")
    if not now <= segment.t_a <= now + limits.max_lead:
        return SafetyCheck(Verdict.BAD_TIMING, f"t_a = {segment.t_a:.6f} s must lie in "
                           f"[{now:.6f}, {now + limits.max_lead:.6f}] (the next tick, +max_lead)")
    given = ((c[0][0], c[1][0]), (c[0][1], c[1][1]), (2.0 * c[0][2], 2.0 * c[1][2]))
    for name, start, ref, tol in zip(("angle", "velocity", "acceleration"), given, reference,
                                     limits.continuity, strict=True):
        gap = max(abs(a - b) for a, b in zip(start, np.asarray(ref).tolist(), strict=True))
        if not gap <= tol:
            return SafetyCheck(Verdict.DISCONTINUOUS, f"{name} at t_a differs from the "
                               f"reference by {gap:.3g} > {tol:g}")
    return check_motion(arm, segment.motion(), limits, method)
