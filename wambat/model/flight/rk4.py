"""The accurate cheap predictor: fixed-step classical Runge-Kutta (RK4) of eq. (35), vectorized
over start states, with quintic Hermite dense output between the steps.

Each start state's interval [0, t_end] is split into the same number n of equal steps
(n = ceil(max t_end / max_step)), so the whole batch advances together in n NumPy passes of four
evaluations of (35) each. Positions between nodes come from the quintic Hermite interpolant of
(p, v, a) at the two ends of the step (a = v̇ from (35)), velocities from its derivative; both are
exact at the nodes and at t = 0. Global error O(h⁴); with the default step 0.05 s (16 steps over
0.8 s) it stays within about 4 µm of the reference over 0.8 s for the objects of Table 2 at
2-8 m/s and |ω| ≤ 60 rad/s (see docs/flight.md and tests/model/flight/test_flight.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.errors import InputError
from wambat.model.flight._inputs import FlightInputs, broadcast_inputs, flight_inputs
from wambat.model.flight.dynamics import GRAVITY, acceleration
from wambat.validate import batch_size, finite_array, positive, time_axis

__all__ = ["DEFAULT_MAX_STEP", "DenseTrajectory", "integrate", "rk4", "rk4_step", "rk4_trajectory"]

DEFAULT_MAX_STEP = 0.05  # longest RK4 step [s]: ≈ 4 µm worst error over 0.8 s, Table 2 objects


@dataclass(frozen=True)
class DenseTrajectory:
    """RK4 nodes of a batch of flights and their quintic Hermite interpolant.

    h: batch step length [s]; p, v, a: batch + (n + 1, 2) position, velocity and acceleration
    at the nodes t_j = j h. Call with times t broadcastable to batch + (K,), 0 ≤ t ≤ n h.
    """

    h: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray

    @property
    def n_steps(self) -> int:
        return self.p.shape[-2] - 1

    def __call__(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at t; returns p, v of shape batch + (K, 2)."""
        t = np.asarray(t, dtype=float)
        h = self.h
        if t.ndim == 1 and h.size and np.all(h == h.flat[0]):  # shared times and steps
            k, s = self._local_time(t, np.asarray(h.flat[0]))  # (K,)
            ends = [arr[..., k, :] for arr in (self.p, self.v, self.a)]
            ends += [arr[..., k + 1, :] for arr in (self.p, self.v, self.a)]
            # mypy reads a *-argument followed by positional ones as too many (a mypy limitation)
            return _hermite(*ends, s[:, None], h.flat[0])  # type: ignore[call-arg]
        t = np.broadcast_to(t, np.broadcast_shapes(h.shape + (1,), t.shape))
        k, s = self._local_time(t, h[..., None])  # batch + (K,)
        ends = [np.take_along_axis(arr, (k + off)[..., None], axis=-2)
                for off in (0, 1) for arr in (self.p, self.v, self.a)]
        return _hermite(*ends, s[..., None], h[..., None, None])  # type: ignore[call-arg]

    def _local_time(self, t: np.ndarray, h: np.ndarray):
        """Step index k and local time s = t/h - k in [0, 1] (s = 0 where h = 0)."""
        safe_h = np.where(h > 0.0, h, 1.0)
        k = np.clip(np.floor(t / safe_h), 0, self.n_steps - 1).astype(np.intp)
        return k, np.where(h > 0.0, t / safe_h - k, 0.0)


def _hermite(p0, v0, a0, p1, v1, a1, s, h):
    """Quintic Hermite interpolant of (p, v, a) on one step of length h at local time s ∈ [0, 1].

    Returns p(s) and v(s) = dp/dt; exact at s = 0 (and at s = 1 up to rounding).
    """
    s2 = s * s
    s3 = s2 * s
    s4 = s2 * s2
    s5 = s3 * s2
    # basis for (p0, h v0, h² a0, p1, h v1, h² a1); the one of p0 is 1 - (that of p1)
    b_v0 = s - 6 * s3 + 8 * s4 - 3 * s5
    b_a0 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    b_p1 = 10 * s3 - 15 * s4 + 6 * s5
    b_v1 = -4 * s3 + 7 * s4 - 3 * s5
    b_a1 = 0.5 * s3 - s4 + 0.5 * s5
    dp = p1 - p0
    p = p0 + dp * b_p1 + h * (v0 * b_v0 + v1 * b_v1) + (h * h) * (a0 * b_a0 + a1 * b_a1)
    # d/ds of the basis; v = dp/dt = (d/ds)/h
    d_v0 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d_a0 = s - 4.5 * s2 + 6 * s3 - 2.5 * s4
    d_p1 = 30 * s2 - 60 * s3 + 30 * s4
    d_v1 = -12 * s2 + 28 * s3 - 15 * s4
    d_a1 = 1.5 * s2 - 4 * s3 + 2.5 * s4
    h = np.asarray(h, dtype=float)
    inv_h = np.divide(1.0, h, out=np.zeros_like(h), where=h > 0.0)
    v = v0 * d_v0 + v1 * d_v1 + dp * (d_p1 * inv_h) + h * (a0 * d_a0 + a1 * d_a1)
    return p, v


def rk4_step(p: np.ndarray, v: np.ndarray, a: np.ndarray, h: np.ndarray | float, omega: ArrayLike,
             e_d: ArrayLike, e_m: ArrayLike, g: float = GRAVITY
             ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """One classical RK4 step of ṗ = v, v̇ = (35) over h; shared by the predictor and the EKF.

    p, v, a: (..., 2) position, velocity and its acceleration (35) at the step's start; h:
    step [s] broadcastable to (..., 1); omega, e_d, e_m broadcastable to (...), constant over
    the step. Returns p, v after the step and the velocities at the four stages (v, v₂, v₃, v₄)
    (the EKF integrates its covariance along them). No validation (inner loops).
    """
    v2 = v + 0.5 * h * a
    k2v = acceleration(v2, omega, e_d, e_m, g)
    v3 = v + 0.5 * h * k2v
    k3v = acceleration(v3, omega, e_d, e_m, g)
    v4 = v + h * k3v
    k4v = acceleration(v4, omega, e_d, e_m, g)
    p = p + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)  # ṗ = v at the four stages
    v_new = v + h / 6.0 * (a + 2.0 * k2v + 2.0 * k3v + k4v)
    return p, v_new, (v, v2, v3, v4)


def _node_count(batch: tuple[int, ...], t_end: np.ndarray, max_step: float) -> int:
    """RK4 nodes `integrate` stores (batch × steps); over `MAX_BATCH` raises InputError."""
    n = max(1, math.ceil(float(np.max(t_end, initial=0.0)) / max_step))
    return batch_size(f"the RK4 flight (batch {batch} x {n + 1} nodes to t_end = "
                      f"{float(np.max(t_end, initial=0.0))!r} s)", math.prod(batch) * (n + 1))


def integrate(fi: FlightInputs, t_end: np.ndarray, max_step: float, g: float) -> DenseTrajectory:
    """RK4 nodes of every start state of `fi` over [0, t_end] (batch, ≥ 0); no validation."""
    n = max(1, math.ceil(float(np.max(t_end, initial=0.0)) / max_step))
    h = t_end / n  # batch
    hv = h[..., None]
    e_d, e_m, omega = fi.e_d, fi.e_m, fi.omega
    shape = fi.batch + (n + 1, 2)
    P, V, A = np.empty(shape), np.empty(shape), np.empty(shape)
    p, v = np.array(fi.p0, dtype=float), np.array(fi.v0, dtype=float)
    a = acceleration(v, omega, e_d, e_m, g)
    P[..., 0, :], V[..., 0, :], A[..., 0, :] = p, v, a
    for j in range(1, n + 1):
        p, v, _ = rk4_step(p, v, a, hv, omega, e_d, e_m, g)
        a = acceleration(v, omega, e_d, e_m, g)
        P[..., j, :], V[..., j, :], A[..., j, :] = p, v, a
    return DenseTrajectory(h=h, p=P, v=V, a=A)


def rk4_trajectory(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                   e_m: ArrayLike, t_end: ArrayLike, g: float = GRAVITY,
                   max_step: float = DEFAULT_MAX_STEP) -> DenseTrajectory:
    """Integrate (35) by RK4 over [0, t_end] for a batch of start states; a callable result.

    p0, v0: (..., 2); omega, e_d, e_m: broadcastable to (...); t_end: scalar or (...) ≥ 0 [s];
    max_step: longest step [s]. Returns a `DenseTrajectory` to evaluate at any 0 ≤ t ≤ t_end.
    """
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    t_end = finite_array("t_end", t_end)
    if np.any(t_end < 0.0):
        raise InputError(f"t_end = {t_end} must be >= 0")
    t_end = np.broadcast_to(t_end, fi.batch).astype(float)
    max_step = positive("max_step", max_step)
    _node_count(fi.batch, t_end, max_step)
    return integrate(fi, t_end, max_step, g)


def rk4(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike, e_m: ArrayLike,
        t: ArrayLike, g: float = GRAVITY, max_step: float = DEFAULT_MAX_STEP
        ) -> tuple[np.ndarray, np.ndarray]:
    """Predict the flight by RK4 of (35): same interface as `closed_form`.

    t: (T,) or broadcastable to (..., T), t ≥ 0 [s]. Returns p, v of shape (..., T, 2).
    """
    fi, t, t_end, max_step = prediction_inputs(p0, v0, omega, e_d, e_m, t, max_step)
    dense = integrate(fi, t_end, max_step, g)
    return dense(t)


def prediction_inputs(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                      e_m: ArrayLike, t: ArrayLike, max_step: float
                      ) -> tuple[FlightInputs, np.ndarray, np.ndarray, float]:
    """The checked inputs of a prediction at times t, shared by `rk4` and its compiled twin:
    (inputs broadcast to the batch of both the state and t, t (..., T) [s], t_end (batch,)
    = the last time of each flight [s], max_step [s]); the node count is checked too."""
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    t = time_axis("t", t, fi.batch)
    batch = np.broadcast_shapes(fi.batch, t.shape[:-1])  # t may carry batch axes of its own
    if batch != fi.batch:
        fi = broadcast_inputs(*(np.broadcast_to(x, batch + x.shape[len(fi.batch):])
                                for x in (fi.p0, fi.v0, fi.omega, fi.e_d, fi.e_m)))
    t_end = np.broadcast_to(np.max(t, axis=-1), batch) if t.shape[-1] else np.zeros(batch)
    max_step = positive("max_step", max_step)
    _node_count(batch, t_end, max_step)
    return fi, t, np.array(t_end, dtype=float), max_step



