"""The MPC's swing as a jerk spline: the exact rebuild from a solved QP and the exact check.

Behind `wambat.trajectory.mpc` (re-exported there): `JerkSpline` (θ̈ linear between knots,
sampled in closed form), the exact integration of the knots from the start (`integrate`),
the least-norm move onto the terminal state (`correct_terminal`), the swing rebuilt from
OSQP's jerks (`swing_knots`) and the exact per-segment limit check (`spline_violations`:
θ̈ linear, θ̇'s extremum where θ̈ = 0, θ's at the roots of the quadratic θ̇), the check of
the trajectories against the ranges (60) of Jia, Gardner, Mu (IJRR 2019). The compiled
versions of the warm cycle are in `wambat.trajectory.mpc.kernels` (tested equal).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.trajectory.base import Violation
from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.qp import QPResult, knot_grid

__all__ = ["JerkSpline", "correct_terminal", "integrate", "limit_bounds", "spline_violations",
           "swing_knots", "swing_lengths"]


def swing_lengths(tau: float, spacing: float) -> np.ndarray:
    """(n',) segment lengths of the swing from t_a: the lead-in h0 (if > 0), then n × Δ."""
    n, h0 = knot_grid(tau, spacing)
    full = np.full(n, spacing)
    return np.concatenate([[h0], full]) if h0 > 0 else full


# ---------------------------------------------------------------------- the trajectory


@dataclass(frozen=True)
class JerkSpline:
    """A joint trajectory with piecewise-constant jerk: θ̈ linear between knots.

    times: (n + 1,) knot times from t_a [s], 0 .. duration; knots: batch + (n + 1, 3)
    (θ, θ̇, θ̈) at them [rad, rad/s, rad/s²] (NaN where planning failed); ok, reason: batch
    (`Violation` flags of the limits it was planned under, checked exactly on every segment).
    """

    times: np.ndarray
    knots: np.ndarray
    ok: np.ndarray
    reason: np.ndarray
    status: np.ndarray | None = None   # batch of `QPStatus` values (str), where known

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def jerks(self) -> np.ndarray:
        """batch + (n,) jerk of each segment [rad/s³]."""
        return self._segments[..., 3]

    @functools.cached_property
    def _segments(self) -> np.ndarray:
        """batch + (n, 4): (θ, θ̇, θ̈) at each segment's start and its jerk (computed once)."""
        jerks = np.diff(self.knots[..., 2], axis=-1) / np.diff(self.times)
        return np.concatenate([self.knots[..., :-1, :], jerks[..., None]], axis=-1)

    @classmethod
    def _with_segments(cls, times: np.ndarray, knots: np.ndarray, ok: np.ndarray,
                       reason: np.ndarray, segments: np.ndarray) -> JerkSpline:
        """A spline whose `_segments` were computed with its knots (the same values, e.g.
        by `_mpc_jit.rebuild_checked`)."""
        spline = cls(times, knots, ok, reason)
        spline.__dict__["_segments"] = segments       # the cached property's slot
        return spline

    def _gather(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """batch + s.shape + (4,) segment values at times s and the time into the segment.

        s: shared times (m,) or scalar -> batch + s.shape; or per-element times of shape
        batch + (m,) (as the dense validator's refinement passes) -> batch + (m,).
        """
        s = np.minimum(np.maximum(np.asarray(s, dtype=float), 0.0), self.duration)
        seg = np.minimum(np.maximum(np.searchsorted(self.times, s, side="right") - 1, 0),
                         len(self.times) - 2)
        values = self._segments
        batch = values.shape[:-2]
        d = s - self.times[seg]
        if batch and s.ndim == len(batch) + 1 and s.shape[:-1] == batch:
            return np.take_along_axis(values, seg[..., None], axis=-2), d
        return values[..., seg, :], d

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) at times s [s] from t_a (see `_gather` for shapes)."""
        values = self._segments
        if values.ndim == 3 and np.ndim(s) == 1 and _mpc_jit.available():
            # joints × shared times (the MPC's knots, the torque check): one compiled pass
            return tuple(_mpc_jit.sample(self.times, values, np.asarray(s, dtype=float)))
        gathered, d = self._gather(s)              # one search, one gather of all four
        th, om, al, j = (gathered[..., c] for c in range(4))
        return (th + om * d + al * d**2 / 2 + j * d**3 / 6, om + al * d + j * d**2 / 2,
                al + j * d)

    def jerk(self, s: np.ndarray | float) -> np.ndarray:
        """The jerk at times s [rad/s³] (right-continuous; shapes as `sample`)."""
        return self._gather(s)[0][..., 3]


def integrate(start: np.ndarray, alpha: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(..., n + 1, 3) knots from start (..., 3) and θ̈ at the knots (..., n + 1), exactly."""
    a0, a1 = alpha[..., :-1], alpha[..., 1:]
    d_omega = lengths * (a0 + a1) / 2
    omega = start[..., 1:2] + np.concatenate([np.zeros(a0.shape[:-1] + (1,)),
                                              np.cumsum(d_omega, axis=-1)], axis=-1)
    d_theta = lengths * omega[..., :-1] + lengths**2 * (a0 / 3 + a1 / 6)
    theta = start[..., :1] + np.concatenate([np.zeros(a0.shape[:-1] + (1,)),
                                             np.cumsum(d_theta, axis=-1)], axis=-1)
    return np.stack([theta, omega, alpha], axis=-1)


def correct_terminal(start: np.ndarray, alpha: np.ndarray, lengths: np.ndarray,
                     angle: np.ndarray | float, velocity: np.ndarray | float,
                     fixed: int = 1) -> np.ndarray:
    """θ̈ (..., n + 1) changed so that the swing lands exactly on (φ, ω) at the end.

    OSQP meets the terminal equalities only to about eps; the terminal (θ, θ̇) are linear in
    θ̈ (the weights of `condensed_maps` for the last knot), so two equations fix them. The
    change is the least-norm change of the segments' jerks that also keeps the terminal θ̈
    (so the jerk and acceleration limits keep their margins), and it keeps the first `fixed`
    values of θ̈ (at t_a, and after a lead-in).
    """
    t = np.concatenate([[0.0], np.cumsum(lengths)])
    tau = t[-1]
    g = np.zeros((3, len(t)))
    g[1, :-1] += lengths / 2
    g[1, 1:] += lengths / 2
    g[0, :-1] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 6
    g[0, 1:] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 3
    g[2, -1] = 1.0
    # θ̈_i += Σ_{fixed−1 ≤ k < i} δ_k for i ≥ fixed (δ_k the change of θ̈ across segment k):
    # the effect of δ_k on the end is the suffix sum of g from knot k + 1 on
    suffix = np.cumsum(g[:, ::-1], axis=1)[:, ::-1]
    g = suffix[:, fixed:] * lengths[fixed - 1:]           # per unit jerk change
    end = integrate(start, alpha, lengths)[..., -1, :2]
    target = np.stack(np.broadcast_arrays(angle, velocity), axis=-1)
    residual = np.concatenate([target - end, np.zeros(end.shape[:-1] + (1,))], axis=-1)
    step = np.linalg.solve(g @ g.T, residual[..., None])[..., 0] @ g          # jerk changes
    out = np.array(alpha, dtype=float)
    out[..., fixed:] += np.cumsum(step * lengths[fixed - 1:], axis=-1)
    return out


def swing_knots(start: np.ndarray, res: QPResult, spacing: float,
                terminal: tuple[np.ndarray, np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """The swing from t_a as (knots (K, n' + 1, 3), lengths (n',)) from a solved QP.

    start: (K, 3); the lead-in (if h0 > 0) becomes the first segment; θ, θ̇ are integrated
    exactly from the start and θ̈, then corrected onto terminal = (φ (K,), ω (K,)) if given.
    """
    n = res.knots.shape[1] - 1
    alpha = res.knots[:, :, 2]
    if res.jerks is not None:   # θ̈ from OSQP's jerks (bounded to eps), from the exact start
        alpha = res.knots[:, :1, 2] + np.concatenate(
            [np.zeros((len(alpha), 1)), np.cumsum(res.jerks * spacing, axis=1)], axis=1)
    lengths = np.full(n, spacing)
    fixed = 1
    if res.lead_in > 0:
        alpha = np.concatenate([start[:, 2:3], alpha], axis=1)
        lengths = np.concatenate([[res.lead_in], lengths])
        fixed = 2
    if terminal is not None:
        alpha = correct_terminal(start, alpha, lengths, terminal[0], terminal[1], fixed)
    return integrate(start, alpha, lengths), lengths


def limit_bounds(limits: object, ndim: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) each (4,) + bshape of θ, θ̇, θ̈, jerk for `spline_violations` of knots with
    `ndim` dimensions: one `JointLimits` (bshape ()), or one per joint along the first
    batch axis (bshape (K,) + (1,) * (ndim − 2))."""
    names = ("angle", "velocity", "acceleration", "jerk")
    if not isinstance(limits, Sequence):
        pairs = np.array([getattr(limits, f) for f in names], dtype=float)       # (4, 2)
        return pairs[:, 0], pairs[:, 1]
    pairs = np.array([[getattr(lim, f) for f in names] for lim in limits], dtype=float)
    shape = (4, len(limits)) + (1,) * (ndim - 2)
    return pairs[..., 0].T.reshape(shape), pairs[..., 1].T.reshape(shape)


def spline_violations(spline_knots: np.ndarray, lengths: np.ndarray, limits: object,
                      tol: float = 1e-9,
                      bounds: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """batch: exact `Violation` flags of a jerk spline against one joint's limits.

    limits: one `JointLimits`, or a sequence of them along the first batch axis (one per
    joint); bounds: `limit_bounds(limits, spline_knots.ndim)` if already at hand (then
    limits is not read). Acceleration is linear on a segment (extremes at knots), velocity
    peaks where θ̈ = 0, the angle where θ̇ = 0 (roots of a quadratic); all inside each
    segment, closed form, one vectorized pass over every segment.
    """
    x = spline_knots
    lo, hi = limit_bounds(limits, x.ndim) if bounds is None else bounds
    th, om, al = x[..., :-1, 0], x[..., :-1, 1], x[..., :-1, 2]
    j = np.diff(x[..., 2], axis=-1) / lengths
    h = lengths
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tv = -al / j                         # θ̈ = 0 (±inf or NaN where j = 0: not inside)
        v_in = np.where((tv > 0) & (tv < h), om + al * tv + j * tv**2 / 2, om)
        # θ̇(d) = om + al d + j d²/2 = 0
        disc = al**2 - 2 * j * om
        sq = np.sqrt(np.maximum(disc, 0.0))
        linear = np.where(al != 0, -om / al, -1.0)
        a_max = a_min = th
        for sign in (1.0, -1.0):
            r = np.where(j != 0, (-al + sign * sq) / j, linear)
            ins = (disc >= 0) & (r > 0) & (r < h)
            v = np.where(ins, th + om * r + al * r**2 / 2 + j * r**3 / 6, th)
            a_max, a_min = np.maximum(a_max, v), np.minimum(a_min, v)

    def out(c: int, *values: np.ndarray) -> np.ndarray:
        bad = np.zeros(x.shape[:-2], dtype=bool)
        for v in values:
            bad |= ~np.all((v >= lo[c] - tol) & (v <= hi[c] + tol), axis=-1)  # NaN: outside
        return bad

    reason = np.zeros(x.shape[:-2], dtype=np.int64)
    for c, flag, values in ((0, Violation.ANGLE, (x[..., 0], a_max, a_min)),
                            (1, Violation.VELOCITY, (x[..., 1], v_in)),
                            (2, Violation.ACCELERATION, (x[..., 2],)),
                            (3, Violation.JERK, (j,))):
        reason |= np.where(out(c, *values), int(flag), 0)
    return reason
