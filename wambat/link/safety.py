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

Two methods for step 4 (registry `METHODS`): "exact" finds the extremes of each quartic piece
from the real parts of the eigenvalues of its derivatives' companion matrices (a different
formula from the planner's closed-form roots in `wambat.trajectory.roots`; extra candidates
only add true values of the function, so complex pairs are evaluated too); "dense" runs the
shared referee `wambat.trajectory.dense_check.dense_check` at 10 kHz with its refinement
(milliseconds per segment, so not the server's default; tests check that both agree).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.link.protocol import Verdict
from wambat.link.segment import Motion, SwingSegment
from wambat.trajectory.dense_check import dense_check

__all__ = ["METHODS", "SafetyCheck", "SafetyLimits", "check_motion", "check_segment"]

WAM_ARMATURE = (0.128, 0.0346)      # [kg m²] drives' reflected inertia, J1, J2 (wam-facts.md)
WAM_VISCOUS = (0.78, 0.23)          # [N m s/rad] drives' reflected viscous friction, J1, J2
CONTROL_PERIOD = 0.002              # [s] libbarrett's 500 Hz loop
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
    armature: tuple[float, float] = WAM_ARMATURE
    viscous: tuple[float, float] = WAM_VISCOUS
    continuity: tuple[float, float, float] = (1e-6, 1e-5, 1e-3)
    max_lead: float = 1.0
    max_duration: float = 5.0
    rest: float = 1e-6
    period: float = CONTROL_PERIOD
    tol: float = 1e-9
    lo: np.ndarray = field(init=False, repr=False)
    hi: np.ndarray = field(init=False, repr=False)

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


def _real_parts_of_roots(p: np.ndarray) -> np.ndarray:
    """(n, d) real parts of the roots of polynomials p (n, d + 1), low to high; NaN-padded."""
    n, m = p.shape
    d = m - 1
    out = np.full((n, max(d, 0)), np.nan)
    if d <= 0:
        return out
    scale = np.max(np.abs(p), axis=1)
    full = np.abs(p[:, -1]) > DEGENERATE * scale
    if full.any():
        q = p[full] / p[full, -1:]                                   # monic
        C = np.zeros((len(q), d, d))
        C[:, np.arange(1, d), np.arange(d - 1)] = 1.0                # companion matrix
        C[:, :, -1] = -q[:, :-1]
        out[full] = np.linalg.eigvals(C).real
    if (~full).any() and d > 1:
        out[~full, :d - 1] = _real_parts_of_roots(p[~full, :-1])
    return out


def _exact_ranges(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(4, 2) min and max of angle, velocity, acceleration, jerk per joint over the motion."""
    c = motion.coefficients                                         # (k, 2, 5)
    k = len(c)
    length = np.diff(motion.breaks)                                 # (k,)
    n = np.arange(5.0)
    # derivative coefficients of orders 1..3, low to high: (k, 2, 4), (k, 2, 3), (k, 2, 2)
    derivs = [c]
    for _ in range(3):
        prev = derivs[-1]
        derivs.append(prev[..., 1:] * n[1:prev.shape[-1]])
    L = np.broadcast_to(length[:, None], (k, 2))
    lo, hi = np.empty((4, 2)), np.empty((4, 2))
    for order in range(4):
        f = derivs[order]                                           # the quantity's polynomial
        ends = [f[..., 0], sum(f[..., i] * L**i for i in range(f.shape[-1]))]
        values = np.stack(ends, axis=-1)                            # (k, 2, 2)
        if order < 3:
            roots = _real_parts_of_roots(derivs[order + 1].reshape(2 * k, -1)).reshape(k, 2, -1)
            inside = (roots > 0.0) & (roots < L[..., None])
            u = np.where(inside, roots, 0.0)
            at = sum(f[..., i, None] * u**i for i in range(f.shape[-1]))
            values = np.concatenate([values, np.where(inside, at, values[..., :1])], axis=-1)
        lo[order] = values.min(axis=(0, 2))
        hi[order] = values.max(axis=(0, 2))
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
    for q in range(len(lo)):
        for j in range(2):
            if hi[q, j] > limits.hi[q, j] + limits.tol:
                return _verdict_for(q, j, hi[q, j], limits)
            if lo[q, j] < limits.lo[q, j] - limits.tol:
                return _verdict_for(q, j, lo[q, j], limits)
    return SafetyCheck(Verdict.ACCEPTED)


def _check_exact(arm, motion: Motion, limits: SafetyLimits) -> SafetyCheck:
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


METHODS: dict[str, Callable[[object, Motion, SafetyLimits], SafetyCheck]] = {
    "exact": _check_exact, "dense": _check_dense}


def check_motion(arm, motion: Motion, limits: SafetyLimits, method: str = "exact"
                 ) -> SafetyCheck:
    """Step 4 of the module docstring for a whole `Motion` (the arm: `wambat.model.arm.Arm`)."""
    if method not in METHODS:
        raise InputError(f"method = {method!r} is unknown; valid: {', '.join(METHODS)}")
    if len(motion.coefficients):
        _, velocity, acceleration, _ = motion.state(np.array([motion.end]))
        worst = float(max(np.max(np.abs(velocity)), np.max(np.abs(acceleration))))
        if worst > limits.rest:
            return SafetyCheck(Verdict.NOT_AT_REST, f"|velocity|, |acceleration| at the end "
                                                    f"reach {worst:.3g} > {limits.rest:g}")
    return METHODS[method](arm, motion, limits)


def check_segment(arm, segment: SwingSegment, reference: tuple[np.ndarray, ...], now: float,
                  limits: SafetyLimits, method: str = "exact") -> SafetyCheck:
    """Steps 1-4 for a received segment; `reference`: (angle, velocity, acceleration) (2,)
    each, the running reference at segment.t_a; now: the arm time of the next tick [s]."""
    c = segment.coefficients
    times = (segment.t_a, segment.t_star, segment.follow_through)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(times))):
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
    start = (c[:, 0], c[:, 1], 2.0 * c[:, 2])
    for name, given, ref, tol in zip(("angle", "velocity", "acceleration"), start, reference,
                                     limits.continuity, strict=True):
        gap = float(np.max(np.abs(given - ref)))
        if not gap <= tol:
            return SafetyCheck(Verdict.DISCONTINUOUS, f"{name} at t_a differs from the "
                               f"reference by {gap:.3g} > {tol:g}")
    return check_motion(arm, segment.motion(), limits, method)
