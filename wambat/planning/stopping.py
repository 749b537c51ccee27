"""The stop constraint: a batting state is feasible only if the arm can come to rest after it.

Fig. 10's sixteen constraints end at t*: the swing reaches ξ = (φ, ω) within the limits
(eqs. (58), (61)-(64)), but nothing asks that the arm can stop afterwards. A swing that ends
at J2's ω = −3.42 rad/s still accelerating at −51 rad/s² cannot: bringing the acceleration to
zero at J2's 800 rad/s³ alone adds 51²/(2·800) = 1.63 rad/s, past Ω2's 5 rad/s, whatever the
stop; the arm side refuses such a plan (`wambat.link.safety`). This module is the
seventeenth constraint: from the chosen state's (θ*, ω*, α*) at t* (α* the trajectory's own
acceleration there) each joint's follow-through — the arm's one law,
`wambat.trajectory.follow_through`, the time-optimal jerk-limited stop, which no stop
betters in time or in velocity overshoot — must keep within the joint's velocity range and
travel inside the WAM's own joint stops (the configured range cut to the URDF's, as the arm
side's `SafetyLimits.from_arm`); its acceleration and jerk are within the limits by
construction, and α* within Ψ by the swing's own check.

Joint 2's part depends on the cell (φ2, ω2) alone (its quartic (59) from the start state
at t_a: α* = α_a + (6Eτ − 12D)/τ², D = φ2 − θ_a − ω_a τ − α_a τ²/2, E = ω2 − ω_a − α_a τ,
from the two terminal conditions of (59)). Before the search, `stoppable_space` cuts step 1's
reachable ω2 of each pose to the band J2 can stop from within its velocity and acceleration
limits (`joint2_band`, closed form), so both searches see only those cells; an empty cut is
NO_STOP at once. After it, `stoppable_choice` keeps the search's own choice when J2 can stop
from it and J1 from its ω1, else the nearest found cells (in φ1 and ω2 scaled by the
region's extent) J2 can stop from (one array call; the band leaves the joint stops to it),
ω1 solved for them by the search's step 2(b) (`StateSpace.extend`), J1 checked again.
`check_stop` then re-checks both joints of the chosen state on its trajectories (tens of
microseconds). A cycle whose states all fail is a
`NoPlan` with `Reason.NO_STOP` and the cycle tries its next t*. `check_stop` also reads the
chosen swing's jerk against the jerk limits, which the arm side enforces along the swing and
the generator's check (60)-(64) does not (`Reason.NO_TRAJECTORY` when it fails).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.config import JointLimits
from wambat.planning.types import Reason
from wambat.trajectory import IntervalUnion
from wambat.trajectory.follow_through import (
    STOP_REASONS,
    TOL,
    magnitudes,
    scalar_reason,
    stop_reasons,
)

__all__ = ["StopCheck", "StopLimits", "check_stop", "joint2_band", "joint2_can_stop",
           "stop_ranges", "stoppable_choice", "stoppable_space", "swing_jerk"]

MAX_TRIES = 5      # cells tried for ω1 when the search's choice cannot stop
RUN_SAMPLES = 5    # paper mode: ω2 values across each tracked pose's [η_a, η_b]


def stop_ranges(arm) -> tuple[tuple[float, float], tuple[float, float]]:
    """Each joint's angle range the follow-through must stay in [rad]: the configured range
    (`config/arm.toml`) intersected with the WAM's joint stops from the URDF."""
    out = []
    for limit, stop in zip(arm.limits, arm.wam_ranges(), strict=True):
        out.append((max(float(limit.angle[0]), float(stop[0])),
                    min(float(limit.angle[1]), float(stop[1]))))
    return out[0], out[1]


@dataclass(frozen=True)
class StopLimits:
    """What the stop must keep within: per joint the arm's limits (`joints`) and the angle
    range of its stops (`ranges`, [rad])."""

    joints: tuple[JointLimits, JointLimits]
    ranges: tuple[tuple[float, float], tuple[float, float]]

    @classmethod
    def of(cls, arm) -> StopLimits:
        """From the arm (`wambat.model.arm.Arm`): its configured limits and joint stops."""
        return cls((arm.limits[0], arm.limits[1]), stop_ranges(arm))


@dataclass(frozen=True)
class StopCheck:
    """Outcome for one state: `ok`; per joint the reason code (`STOP_REASONS`, 0 = stops),
    the stop's duration [s], its stopping angle [rad]; `detail` says what fails; `reason`
    the cycle's `Reason` when it fails (NO_STOP, or NO_TRAJECTORY for the swing's jerk)."""

    ok: bool
    reasons: tuple[int, int]
    duration: tuple[float, float]
    stop_angle: tuple[float, float]
    detail: str = ""
    reason: Reason = Reason.NO_STOP


def check_stop(limits: StopLimits, joints: Sequence, tau: float) -> StopCheck:
    """The stop constraint for a chosen state: `joints`, the two joints' trajectories to it
    (anything with `sample(s) -> (angle, velocity, acceleration)`), tau = t* − t_a [s]."""
    reasons, durations, stops, words = [], [], [], []
    for k, (traj, lim, rng) in enumerate(zip(joints, limits.joints, limits.ranges,
                                             strict=True)):
        theta, omega, alpha = (float(np.asarray(x).reshape(-1)[0])
                               for x in traj.sample(float(tau)))
        code, duration, stop, (v_lo, v_hi), (a_lo, a_hi) = scalar_reason(theta, omega, alpha,
                                                                        lim, rng)
        reasons.append(code)
        durations.append(duration)
        stops.append(stop)
        if code:
            words.append(f"J{k + 1} from (θ, ω, α) = ({theta:.4g} rad, {omega:.4g} rad/s, "
                         f"{alpha:.4g} rad/s²): {STOP_REASONS[code]} (velocity "
                         f"[{v_lo:.4g}, {v_hi:.4g}] in {lim.velocity}, angle "
                         f"[{a_lo:.4g}, {a_hi:.4g}] in {rng})")
    jerk = "" if words else swing_jerk(limits, joints, tau)
    return StopCheck(not (words or jerk), (reasons[0], reasons[1]),
                     (durations[0], durations[1]), (stops[0], stops[1]),
                     "; ".join(words) or jerk, Reason.NO_TRAJECTORY if jerk else Reason.NO_STOP)


JERK_SAMPLES = 65   # times on [0, τ] where a swing's jerk is read (a quartic's is linear)


def swing_jerk(limits: StopLimits, joints: Sequence, tau: float) -> str:
    """What the arm side also refuses and the generator's check (60)-(64) does not hold: the
    swing's jerk beyond the joint's jerk range ("" when within; trajectories without `jerk`
    are not judged). The quartic's jerk 6c3 + 24c4 s is linear, so its ends are its extremes."""
    s = np.linspace(0.0, float(tau), JERK_SAMPLES)
    for k, (traj, lim) in enumerate(zip(joints, limits.joints, strict=True)):
        jerk_of = getattr(traj, "jerk", None)
        values = None if jerk_of is None else jerk_of(s)
        if values is None:
            continue
        lo, hi = float(np.min(values)), float(np.max(values))
        if not (lo >= lim.jerk[0] - TOL and hi <= lim.jerk[1] + TOL):
            return (f"J{k + 1} swing jerk reaches [{lo:.4g}, {hi:.4g}] rad/s³, outside "
                    f"{lim.jerk} (the arm's check refuses it)")
    return ""


def joint2_can_stop(space, pose: np.ndarray, omega2: np.ndarray, limits: StopLimits
                    ) -> np.ndarray:
    """(K,) bool: J2's quartic (59) to (φ2 of each pose, ω2) over τ ends in a state it can stop
    from (module docstring), for the cells of a `StateSpace`."""
    start, tau = space.start[1], float(space.tau)
    theta, omega, alpha = (float(start.angle), float(start.velocity), float(start.acceleration))
    phi2 = space.poses.phi[np.asarray(pose, dtype=int), 1]
    w2 = np.asarray(omega2, dtype=float)
    D = phi2 - theta - omega * tau - 0.5 * alpha * tau * tau
    E = w2 - omega - alpha * tau
    alpha_star = alpha + (6.0 * E * tau - 12.0 * D) / (tau * tau)
    codes, _ = stop_reasons(phi2, w2, alpha_star, limits.joints[1], limits.ranges[1])
    return codes == 0


def _alpha_star(start, tau: float, phi, omega):
    """α* of the quartic (59) from `start` (a `StartState`) to (φ, ω) over τ (module
    docstring): D = φ − θ_a − ω_a τ − α_a τ²/2, E = ω − ω_a − α_a τ."""
    theta, w_a, a_a = float(start.angle), float(start.velocity), float(start.acceleration)
    D = phi - theta - w_a * tau - 0.5 * a_a * tau * tau
    E = omega - w_a - a_a * tau
    return a_a + (6.0 * E * tau - 12.0 * D) / (tau * tau)


def _joint_stops(space, k: int, pose: int, omega: float, limits: StopLimits) -> bool:
    """Joint k (0 or 1) can stop from its quartic's end at (φ_k of the pose, ω) (Python
    floats, the formulas of `joint2_can_stop`)."""
    phi = float(space.poses.phi[pose, k])
    alpha = _alpha_star(space.start[k], float(space.tau), phi, float(omega))
    return scalar_reason(phi, float(omega), alpha, limits.joints[k], limits.ranges[k])[0] == 0


BAND_SLACK = 1e-9   # [rad/s] the band is widened by this: a filter never stricter than the check


def _velocity_root(w0: np.ndarray, b: float, J: float, target: float) -> np.ndarray:
    """ω where v₁(ω) = ω + α|α|/(2J) equals `target`, α = (ω − w0)/b along the quartics'
    ends (α* = c0 + c1 ω of (59), w0 = −c0/c1, b = 1/c1 = τ/6): with k = target − w0,
    α b + α|α|/(2J) = k, so |α| = 2|k| / (b + √(b² + 2|k|/J)), sgn α = sgn k, ω = w0 + α b
    (v₁ is strictly increasing in ω, one root)."""
    k = target - w0
    alpha = np.sign(k) * 2.0 * np.abs(k) / (b + np.sqrt(b * b + 2.0 * np.abs(k) / J))
    return w0 + alpha * b


def joint2_band(space, limits: StopLimits) -> tuple[np.ndarray, np.ndarray]:
    """Per pose (m,) the interval [lo, hi] of ω2 whose quartic (59) ends in a state the
    follow-through stops from within J2's velocity and acceleration limits [rad/s], in
    closed form: α* = c0 + c1 ω2 (c1 = 6/τ) must lie in Ψ2, and the stop's velocity extremes
    are ω2, 0 and v₁ = ω2 + α*|α*|/(2J) (`wambat.trajectory.follow_through`), so ω2 and v₁,
    both increasing in ω2, must lie in Ω2 (and 0, where the stop ends): v₁'s two roots
    (`_velocity_root`) bound the band (empty: lo > hi).
    The angle's part (the travel inside the joint stops) is not in the band: the chosen
    state's check (`stoppable_choice`, `check_stop`) holds it. Widened by `BAND_SLACK`."""
    lim, tau = limits.joints[1], float(space.tau)
    A, J = magnitudes(lim)
    del A                                  # Ψ itself bounds α* below; A shapes the stop only
    c1 = 6.0 / tau
    phi2 = np.asarray(space.poses.phi[:, 1], dtype=float)
    c0 = _alpha_star(space.start[1], tau, phi2, 0.0)
    w0, b = -c0 / c1, 1.0 / c1
    v_lo, v_hi = float(lim.velocity[0]) - TOL, float(lim.velocity[1]) + TOL
    a_lo, a_hi = float(lim.acceleration[0]) - TOL, float(lim.acceleration[1]) + TOL
    lo = np.maximum.reduce([np.full(phi2.shape, v_lo), _velocity_root(w0, b, J, v_lo),
                            w0 + a_lo * b])
    hi = np.minimum.reduce([np.full(phi2.shape, v_hi), _velocity_root(w0, b, J, v_hi),
                            w0 + a_hi * b])
    if not v_lo <= 0.0 <= v_hi:           # the stop ends at ω = 0: it must be in Ω2
        lo = np.full(phi2.shape, np.inf)
    return lo - BAND_SLACK, hi + BAND_SLACK


def stoppable_space(space, limits: StopLimits, compiled: bool = True):
    """The space with step 1's reachable ω2 of each pose cut to `joint2_band`: both
    searches then see only cells J2 can stop from (as far as its velocity and acceleration
    go). Returns (the cut space, whether any pose keeps an ω2). The band and the cut in one
    compiled pass (`space_numba.stop_cut`, bit for bit) when numba is installed;
    compiled=False: NumPy, the reference."""
    from dataclasses import replace

    r_lo, r_hi = space.reach2.lo, space.reach2.hi          # (m, r) sorted, disjoint
    if compiled and r_lo.ndim == 2:
        try:
            from wambat.planning.space_numba import stop_cut
        except ImportError:  # pragma: no cover - numba is a dependency
            pass
        else:
            lim, s = limits.joints[1], space.start[1]
            _, J = magnitudes(lim)
            lo, hi, kept, _ = stop_cut(
                space.poses.phi[:, 1], (s.angle, s.velocity, s.acceleration), space.tau, J,
                (float(lim.velocity[0]) - TOL, float(lim.velocity[1]) + TOL),
                (float(lim.acceleration[0]) - TOL, float(lim.acceleration[1]) + TOL),
                BAND_SLACK, r_lo, r_hi)
            return replace(space, reach2=IntervalUnion(lo, hi)), kept
    band_lo, band_hi = joint2_band(space, limits)
    with np.errstate(invalid="ignore"):
        lo = np.maximum(r_lo, band_lo[:, None])            # NaN stays NaN (no interval)
        hi = np.minimum(r_hi, band_hi[:, None])
        empty = ~(lo <= hi)
    # the kept intervals of a row are consecutive: moved to its front, NaN-padded behind
    order = np.argsort(empty, axis=1, kind="stable")
    lo = np.take_along_axis(np.where(empty, np.nan, lo), order, axis=1)
    hi = np.take_along_axis(np.where(empty, np.nan, hi), order, axis=1)
    return replace(space, reach2=IntervalUnion(lo, hi)), not bool(np.all(empty))


def stoppable_choice(space, region, limits: StopLimits):
    """The region's choice (a `search.Choice`) when J2 can stop from it; else the nearest
    found cells (paper mode: also five ω2 across each tracked run's [η_a, η_b]) that can,
    with ω1 by `space.extend`; None when none can."""
    from wambat.planning.search import Choice

    ch = region.choice
    if ch is None or (_joint_stops(space, 1, ch.pose, ch.omega2, limits)
                      and _joint_stops(space, 0, ch.pose, ch.omega1, limits)):
        return ch
    pose = [region.cells_pose[region.cells_found]]
    omega2 = [region.cells_omega2[region.cells_found]]
    for run in region.runs:
        pose.append(np.repeat(run.poses, RUN_SAMPLES))
        omega2.append(np.linspace(run.eta_a, run.eta_b, RUN_SAMPLES, axis=-1).ravel())
    p, w2 = np.concatenate(pose).astype(int), np.concatenate(omega2)
    ok = joint2_can_stop(space, p, w2, limits)
    p, w2 = p[ok], w2[ok]
    if not p.size:
        return None
    phi1 = space.poses.phi[p, 0]
    scale1 = max(float(np.ptp(phi1)), 1e-9)
    scale2 = max(float(np.ptp(w2)), 1e-9)
    far = np.hypot((phi1 - space.poses.phi[ch.pose, 0]) / scale1, (w2 - ch.omega2) / scale2)
    for i in np.argsort(far, kind="stable")[:MAX_TRIES]:
        ext = space.extend(np.array([p[i]]), np.array([w2[i]]))
        w1 = float(ext.omega1[0])
        if (bool(ext.found[0]) and np.isfinite(w1)
                and _joint_stops(space, 0, int(p[i]), w1, limits)):   # J1 from its ω1 too
            return Choice(int(p[i]), w1, float(w2[i]))
    return None
