"""Time-optimal ready motions between throws, with toppra.

Before a throw the arm moves from its rest pose to the start pose of the coming swing
(Jia, Gardner, Mu, IJRR 2019, Section 8: the arm waits still in its starting configuration
until the first estimate arrives). This module parametrizes a joint path — a straight line in
joint space, or a cubic spline through given waypoints — time-optimally under the joint
velocity, acceleration and torque limits (toppra's `JointTorqueConstraint` with the arm's
inverse dynamics), starting and ending at rest.

toppra enforces its limits only at its grid points; between them acceleration and torque
can exceed them by a few percent (measured here with toppra 0.6). So the limits handed to
toppra are shrunk by `margin`, the constant-acceleration parametrizer is used (piecewise
constant s̈, exact between grid points for the path parameter), and the result is checked
on a dense grid by the shared validator (`wambat.trajectory.dense_check.validate`, per joint,
with the torques as its torque callback): `ReadyMotion.worst` holds the worst use of each
limit there. toppra does not limit jerk (s̈ jumps at grid points), so jerk is not reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

from wambat.errors import InputError
from wambat.trajectory.base import Violation
from wambat.trajectory.dense_check import dense_check
from wambat.validate import finite_array, in_closed, integer, positive

if TYPE_CHECKING:
    from wambat.config import JointLimits
    from wambat.model.arm.protocol import ArmDynamics

__all__ = ["ReadyMotion", "ReadySettings", "ReadyTrajectory", "ready_motion"]


@dataclass(frozen=True)
class ReadySettings:
    """Parameters of the ready motion."""

    margin: float = 0.05        # limits given to toppra are (1 − margin) × the joint limits
    gridpoints: int = 101       # toppra's grid along the path
    check_step: float = 1e-4    # [s] dense check (10 kHz)

    def __post_init__(self) -> None:
        in_closed("margin", self.margin, 0.0, 0.5)
        integer("gridpoints", self.gridpoints, minimum=3)
        positive("check_step", self.check_step)


@dataclass(frozen=True)
class ReadyTrajectory:
    """The two joints' ready motion on s ∈ [0, duration] (the trajectory protocol of base).

    The path p(u) (toppra spline, u ∈ [0, 1]) timed with a constant path acceleration ü
    between toppra's grid points (the formulas of toppra's `ParametrizeConstAccel`, here
    vectorized): u(t), u̇(t) from the grid's path velocities, q = p(u), q̇ = p' u̇,
    q̈ = p'' u̇² + p' ü. `sample(s)` returns (angle, velocity, acceleration), each of shape
    (2,) + s.shape, or, for per-element times s of shape (2, m) (joint j at times s[j]),
    each of shape (2, m).
    """

    path: Any              # toppra SplineInterpolator (untyped): path(u, order) -> (..., 2)
    grid: np.ndarray       # (g,) path positions u_i of toppra's grid
    speed: np.ndarray      # (g,) path velocities u̇ at them
    ok: bool
    reason: int

    @property
    def times(self) -> np.ndarray:
        """(g,) time of each grid point [s]."""
        du = np.diff(self.grid)
        return np.concatenate([[0.0], np.cumsum(2 * du / (self.speed[:-1] + self.speed[1:]))])

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def _timing(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ts = self.times
        i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
        v0 = self.speed[i]
        acc = (self.speed[i + 1] ** 2 - v0**2) / (2 * (self.grid[i + 1] - self.grid[i]))
        dt = t - ts[i]
        return self.grid[i] + v0 * dt + 0.5 * acc * dt**2, v0 + acc * dt, acc

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.duration)
        u, ud, udd = (v[..., None] for v in self._timing(s.reshape(-1)))
        p0, p1, p2 = (np.asarray(self.path(u[:, 0], order)) for order in (0, 1, 2))
        out = [np.moveaxis(v.reshape(s.shape + (2,)), -1, 0)
               for v in (p0, p1 * ud, p2 * ud**2 + p1 * udd)]   # each (2,) + s.shape
        if s.ndim == 2 and s.shape[0] == 2:                    # per-joint times
            out = [v[[0, 1], [0, 1]] for v in out]
        angle, velocity, acceleration = out
        return angle, velocity, acceleration

    def jerk(self, s: np.ndarray | float) -> None:
        """No closed-form jerk (ü is piecewise constant): validators differentiate."""
        return None


@dataclass(frozen=True)
class ReadyMotion:
    """A ready motion and its dense check.

    worst: per limit name ("velocity", "acceleration", "torque") the largest |value| / limit
    on the dense grid (2,) — ≤ 1 means within the limit; excess: the same as the largest
    amount over the limit (2,) [units of the limit], ≤ 0 inside; end_error: |θ(T) − target|.
    """

    trajectory: ReadyTrajectory
    duration: float
    worst: dict
    excess: dict
    end_error: float


def _path(start: np.ndarray, target: np.ndarray, waypoints: np.ndarray | None
          ) -> ta.SplineInterpolator:
    """A joint path through start, the waypoints and target, with s ∈ [0, 1]."""
    points = np.asarray([start] + ([] if waypoints is None else list(waypoints)) + [target])
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if np.any(seg <= 1e-9):
        raise InputError("ready motion path has coincident points (start, waypoints, target)")
    ss = np.concatenate([[0.0], np.cumsum(seg)]) / np.sum(seg)
    if len(points) == 2:   # straight line: a linear spline has no overshoot
        return ta.SplineInterpolator(ss, points, bc_type="natural")
    return ta.SplineInterpolator(ss, points, bc_type="clamped")


def ready_motion(arm: ArmDynamics, start: np.ndarray, target: np.ndarray,
                 waypoints: np.ndarray | None = None,
                 limits: Sequence[JointLimits] | None = None,
                 settings: ReadySettings | None = None) -> ReadyMotion:
    """Time-optimal motion from rest at `start` (2,) to rest at `target` (2,) [rad].

    arm: an `ArmDynamics` (inverse dynamics, `.limits`); waypoints: (k, 2) joint poses the
    path passes through (default: the straight joint-space line); limits: two `JointLimits`
    (default `arm.limits`; angle, velocity, acceleration, torque ranges are used).
    Raises InputError for poses outside the angle ranges or non-finite input; a problem
    toppra cannot solve (e.g. torque limits below gravity) raises InputError as well.
    """
    settings = settings or ReadySettings()
    limits = arm.limits if limits is None else limits
    start = finite_array("start", start, shape=(2,))
    target = finite_array("target", target, shape=(2,))
    if waypoints is not None:
        waypoints = finite_array("waypoints", waypoints, shape=(None, 2))
    for name, pose in (("start", start), ("target", target)):
        for j, lim in enumerate(limits):
            lo, hi = lim.angle
            if not lo <= pose[j] <= hi:
                raise InputError(f"{name}[{j}] = {float(pose[j])!r} lies outside the joint range "
                                 f"[{lo}, {hi}]")
    scale = 1.0 - settings.margin
    vlim = np.array([lim.velocity for lim in limits], dtype=float) * scale
    alim = np.array([lim.acceleration for lim in limits], dtype=float) * scale
    tlim = np.array([lim.torque for lim in limits], dtype=float) * scale
    path = _path(start, target, waypoints)

    def inverse_dynamics(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return arm.inverse_dynamics(q, qd, qdd)

    constraints = [
        constraint.JointVelocityConstraint(vlim),
        constraint.JointAccelerationConstraint(alim),
        constraint.JointTorqueConstraint(inverse_dynamics, tlim, np.zeros(2),
                                         discretization_scheme=constraint.DiscretizationType.Interpolation),
    ]
    grid = np.linspace(0.0, 1.0, int(settings.gridpoints))
    solver = algo.TOPPRA(constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    traj = solver.compute_trajectory(0.0, 0.0)
    if traj is None or solver.problem_data.sd_vec is None:
        raise InputError(f"ready motion from {start.tolist()} to {target.tolist()} is not "
                         f"feasible under the limits (toppra found no parametrization)")
    grid = np.asarray(solver.problem_data.gridpoints, dtype=float)
    speed = np.asarray(solver.problem_data.sd_vec, dtype=float)
    ready = ReadyTrajectory(path, grid, speed, True, 0)
    duration = ready.duration

    def torques(times: np.ndarray, joint: int) -> np.ndarray:
        q, qd, qdd = (np.moveaxis(v, 0, -1) for v in ready.sample(times))
        return arm.inverse_dynamics(q, qd, qdd)[..., joint]

    worst = {"velocity": np.zeros(2), "acceleration": np.zeros(2), "torque": np.zeros(2)}
    excess = {name: np.zeros(2) for name in worst}
    reason = Violation.NONE
    flags = {"angle": Violation.ANGLE, "velocity": Violation.VELOCITY,
             "acceleration": Violation.ACCELERATION, "torque": Violation.TORQUE}
    for j, lim in enumerate(limits):
        report = dense_check(_Joint(ready, j), lim, rate_hz=1.0 / settings.check_step,
                          torque=lambda times, *_, j=j: torques(times, j))
        for name, flag in flags.items():
            rep = report.limits[name]
            over = max(float(rep.max) - rep.hi, rep.lo - float(rep.min))
            if over > 0:
                reason |= flag
            if name in worst:
                worst[name][j] = max(float(rep.max) / rep.hi, float(rep.min) / rep.lo)
                excess[name][j] = over
    ready = ReadyTrajectory(path, grid, speed, reason == Violation.NONE, int(reason))
    end_error = float(np.max(np.abs(ready.sample(duration)[0] - target)))
    return ReadyMotion(ready, duration, worst, excess, end_error)


class _Joint:
    """One joint of a ReadyTrajectory, for the one-joint validator."""

    def __init__(self, trajectory: ReadyTrajectory, joint: int):
        self.trajectory = trajectory
        self.joint = joint
        self.duration = trajectory.duration
        self.ok = trajectory.ok
        self.reason = trajectory.reason

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        angle, velocity, acceleration = (v[self.joint] for v in self.trajectory.sample(s))
        return angle, velocity, acceleration

    def jerk(self, s: np.ndarray | float) -> None:
        return None
