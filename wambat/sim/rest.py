"""The arm's rest pose before a throw (Section 8: the operator chose the start pose per throw).

ORACLES (`--rest probe|nearest`): these rules read the throw's true path, and `probe` the true
state; the default start reads neither (`sim.ready_start`, `--rest neutral`). `ready_pose` and
`batting_poses` also serve the honest `ready` rule, on a path predicted from the estimate.

The paper's operator set the start pose by the throw ("folded back when batting higher throws,
and out straight for lower throws"). Here the choice is made on the throw's true path, as an
operator who has watched the catapult would, in two steps:

1. the candidate poses whose bat keeps `READY_CLEARANCE` from the incoming flight (so that the
   object is not batted by the arm at rest);
2. of those, in order of travel time to the batting poses — the feasible poses (Section 4.3,
   `wambat.planning.poses.feasible_poses`) for contact where the path crosses the planner's
   batting line x = `batting_x` — at the joints' velocity limits, max_k |Δφ_k| / ω_k,max
   (J1 is the slow joint, 1.6 rad/s and 8 rad/s²: a rest pose 0.4 rad of J1 away from every
   batting pose leaves no reachable ω1 in the ~0.5 s between convergence and t*; traced on
   seed 14's ball throws 4 and 8 from (0.4, 1.6));
3. the first of them from which the planner, probed once with the true state at
   `PROBE_TIME` after the launch (the paper began predicting 0.14–0.17 s after a throw),
   finds a plan — at most `MAX_PROBES` tried; then, likewise, of the candidates whose resting
   bat lies in the path (the swing takes it away: a large square passes through every pose
   near its batting poses; seed 14's square throw 0 plans only from those); none: the first
   clear one in that order. Poses near in
   J1 can still leave no plan: the ball wants ω2 < 0 at the strike, which a quartic from a
   forearm below the batting φ2 cannot reach (seed 14's throws 4, 13, 24, 25: plans only from
   φ2 ≥ 2.0, wound up).

The rest pose is the operator's choice and never what the planner is told about the flight:
each cycle still plans from the camera's estimate. Without a clear candidate the farthest
from the path is used; without a batting pose (the path crosses the batting line out of
reach) the clear candidates keep their order.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from wambat.config import ObjectConfig
from wambat.errors import InputError
from wambat.model.arm import Arm
from wambat.sim.contact import bat_shape
from wambat.sim.shapes import Shape, distance, place

__all__ = ["MAX_PROBES", "PROBE_TIME", "READY_CLEARANCE", "REST_CANDIDATES", "batting_poses",
           "planner_probe", "ready_pose", "travel_time"]

READY_CLEARANCE = 0.05      # [m] gap the resting bat keeps from the incoming flight
PATH_STEP = 0.01            # [s] the path sampled this finely for the clearance
PROBE_TIME = 0.15           # [s] after the launch: the true state the planner is probed with
MAX_PROBES = 12             # planning cycles tried at most per throw
# [rad] candidate rest poses (φ1, φ2): the upper arm from 0.3 rad below horizontal (Φ1 ∩ the
# WAM's stop starts at −0.348) to 0.4 above, the forearm and bat from out straight (0.4) to
# folded up (2.8; Φ2 ends at 2.908); listed from the old single ready pose (0, 1.6)
# outwards, which is also the order when no batting pose is known
REST_CANDIDATES: tuple[tuple[float, float], ...] = tuple(sorted(
    ((p1, p2) for p1 in (-0.3, -0.15, 0.0, 0.2, 0.4)
     for p2 in (0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8)),
    key=lambda p: (abs(p[0]) / 1.6 + abs(p[1] - 1.6) / 5.0, p)))


def batting_poses(arm: Arm, obj: ObjectConfig, flight, batting_x: float,
                  samples: int = 50) -> np.ndarray:
    """The feasible poses (m, 2) [rad] for contact with the object where its flight first
    crosses x = batting_x [m] (at its true angle); (0, 2) when it never does or none is
    feasible. `samples` contact normals around the boundary (Section 4.3)."""
    from wambat.planning.boundary import boundary_of, contact_samples
    from wambat.planning.poses import feasible_poses, joint_ranges

    t = np.arange(flight.start.t, flight.t_end, 1e-3)
    states = flight.states(t)
    ahead = np.flatnonzero(states[:, 0] <= batting_x)
    if not ahead.size:
        return np.zeros((0, 2))
    s = states[int(ahead[0])]
    contacts = contact_samples(boundary_of(obj.shape, obj.geometry), obj.geometry, samples,
                               s[:2], float(s[4]))
    return feasible_poses(arm, contacts, joint_ranges(arm)).phi


def travel_time(pose: np.ndarray, targets: np.ndarray, max_velocity: np.ndarray) -> float:
    """min over the targets (m, 2) of max_k |φ_k − target_k| / max_velocity_k [s]; inf for
    no target. pose (2,) [rad], max_velocity (2,) [rad/s]."""
    if not len(targets):
        return math.inf
    return float(np.min(np.max(np.abs(targets - pose) / max_velocity, axis=-1)))


def ready_pose(arm: Arm, poses, flight, shape: Shape, t_end: float,
               batting: np.ndarray | None = None,
               probe: Callable[[np.ndarray], bool] | None = None) -> np.ndarray:
    """The rest pose (2,) [rad] for this throw (see the module docstring).

    poses: candidate (φ1, φ2) pairs [rad] inside the joint ranges Φ1, Φ2 (`joint_ranges`,
    else InputError naming them); flight: the incoming flight (the true one, or one
    predicted from an estimate: `sim.ready_start.PredictedPath`), checked on
    [flight.start.t, t_end] [s]; batting: the batting poses (m, 2) (None or empty: keep
    the poses' order); probe: pose (2,) -> whether the planner finds a plan from rest there
    (None: no probing).
    """
    from wambat.planning.poses import joint_ranges

    ranges = joint_ranges(arm)
    poses = [np.asarray(p, dtype=float) for p in poses]
    if not poses:
        raise InputError("ready_poses must hold at least one pose")
    outside = [p.tolist() for p in poses
               if not all(r[0] <= x <= r[1] for x, r in zip(p, ranges, strict=True))]
    if outside:   # the planner would refuse every cycle from there (BAD_ARM_STATE)
        raise InputError(f"ready_poses {outside} lie outside the joint ranges "
                         f"{[list(map(float, r)) for r in ranges]} [rad]")
    states = flight.states(np.arange(flight.start.t, t_end, PATH_STEP))
    placed = [place(shape, s[:2], s[4]) for s in states]
    gaps = [min(distance(bat_shape(arm, p), o).gap for o in placed) for p in poses]
    clear = [k for k, g in enumerate(gaps) if g >= READY_CLEARANCE]
    in_path = [k for k, g in enumerate(gaps) if g < READY_CLEARANCE]
    if batting is not None and len(batting):
        vmax = np.array([arm.limits[k].velocity[1] for k in range(2)], dtype=float)
        cost = [travel_time(p, batting, vmax) for p in poses]
        clear = sorted(clear, key=lambda k: cost[k])      # stable: equal costs keep order
        in_path = sorted(in_path, key=lambda k: cost[k])
    fallback = clear[0] if clear else int(np.argmax(gaps))
    if probe is not None:    # in the path too: the swing takes the bat off it
        for k in clear[:MAX_PROBES] + in_path[:MAX_PROBES]:
            if probe(poses[k]):
                return poses[k]
    return poses[fallback]


def planner_probe(planner, flight, t0: float = PROBE_TIME) -> Callable[[np.ndarray], bool]:
    """pose (2,) [rad] -> whether `planner.plan` finds a plan at t0 [s] for the true state of
    `flight` with the arm at rest in that pose (the planner's `ObjectState`, `ArmState`)."""
    from wambat.planning.types import ArmState, ObjectState

    s = flight.state(min(max(t0, flight.start.t), flight.t_end))
    state = ObjectState(t=s.t, position=s.position, velocity=s.velocity, theta=s.angle,
                        omega=s.spin)

    def probe(pose: np.ndarray) -> bool:
        arm_state = ArmState(t=s.t, angle=np.asarray(pose, dtype=float).copy(),
                             velocity=np.zeros(2), acceleration=np.zeros(2), running=None)
        return bool(getattr(planner.plan(state, arm_state, s.t), "found", False))

    return probe
