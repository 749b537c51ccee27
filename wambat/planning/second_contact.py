"""Second contacts: does the planner's own model have the bat touch the object again after
the strike?

A batting state ξ = (φ, ω) at t* is a strike of the bat (the board between mount and tip,
thickness 2h) with the object; after it the bat goes on along the arm's follow-through
(`wambat.trajectory.follow_through`: each joint's time-optimal jerk-limited stop from
(φ*, ω*, α*), α* the swing's acceleration at t*) and the object flies off with the planned
v_o⁺, ω_o⁺ (eqs. (6), (7)). If the two touch again once separated, the strike the planner
predicted is not what happens (the simulator counts a second contact a failure). This
module samples both motions in the planner's model only — the object's post-impact flight by
the planner's post-impact predictor (eq. (35), `settings.predictor`) from its predicted
centre at t*, its rotation at the constant spin ω_o⁺ (Algorithm 1 line 10's assumption), its
shape from the configured geometry; the bat from the plan's state — and reports the smallest
gap after they first separate.

Shapes (`object_pieces`): each object is a union of convex pieces, each a convex *core*
polygon (1 vertex: a point, 2: a segment, 4: a rectangle) grown by a radius: the ball a
point with its radius; the dumbbell its two balls (points, radius r) and the rod (a
rectangle of the rod's diameter between the ball centres); the square its face. The gap of
the board (a convex polygon) to a piece is the polygons' distance (the closest vertex–edge
pair, when apart) or minus their penetration (the separating axis test's smallest overlap,
when they overlap) less the piece's radius.

The gaps are computed by the compiled twin `second_contact_numba` (tested equal).

Sampling (`check`): every `step` over [0, window] after t*; an interval whose sampled gaps
could dip below the clearance between its ends — by at most half the step times a bound on
the two bodies' closing speed (bat: Σ|ω_k| × the reach from joint k, object: ‖v‖ + |ω_o| ρ)
— is resampled at step / `REFINE`. Separation: the first sample whose gap exceeds
`separation` (the simulator's 2 mm); a second contact: any later gap ≤ `clearance`, or no
separation within the window (the object stays on the bat: no clean strike either).
Units: m, s, rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.model.objects import dumbbell_ball_offset
from wambat.trajectory.follow_through import JointStop

__all__ = ["Piece", "SecondContact", "board_corners", "check", "gaps", "object_pieces",
           "spread_choices"]

REFINE = 16           # sub-samples of a coarse interval whose gap could dip below clearance
SPEED_MARGIN = 1.2    # safety factor on the closing-speed bound


@dataclass(frozen=True)
class Piece:
    """A convex piece of an object in its body frame: `core` (V, 2) [m] counterclockwise
    (V = 1 point, 2 segment, ≥ 3 polygon) grown by `radius` [m]."""

    core: np.ndarray
    radius: float


def object_pieces(shape: str, geometry) -> tuple[Piece, ...]:
    """The object's pieces (module docstring) from its shape name and geometry [m]."""
    if shape == "ball":
        return (Piece(np.zeros((1, 2)), float(geometry["diameter"]) / 2),)
    if shape == "dumbbell":
        d, r = dumbbell_ball_offset(geometry), float(geometry["ball_diameter"]) / 2
        h = float(geometry["rod_diameter"]) / 2
        return (Piece(np.array([[d, 0.0]]), r), Piece(np.array([[-d, 0.0]]), r),
                Piece(np.array([[-d, -h], [d, -h], [d, h], [-d, h]]), 0.0))
    if shape == "square":
        a = float(geometry["edge"]) / 2
        return (Piece(np.array([[-a, -a], [a, -a], [a, a], [-a, a]]), 0.0),)
    raise InputError(f"shape = {shape!r} must be one of 'ball', 'dumbbell', 'square'")


def board_corners(arm, phi: np.ndarray) -> np.ndarray:
    """(N, 4, 2) [m] the bat board's corners at joint angles phi (N, 2), counterclockwise:
    mount ± h n̂ and tip ± h n̂ (n̂ the front normal of eq. (41), ψ = φ1 + φ2 + φ_b)."""
    phi = np.atleast_2d(np.asarray(phi, dtype=float))
    p1 = phi[:, 0]
    elbow = arm.l1 * np.stack([np.cos(p1), np.sin(p1)], axis=-1)
    p12 = p1 + phi[:, 1]
    mount = elbow + arm.l2 * np.stack([np.cos(p12), np.sin(p12)], axis=-1)
    psi = p12 + arm.phi_b
    b = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    n = np.stack([np.sin(psi), -np.cos(psi)], axis=-1)
    h, lb = arm.face_offset, arm.l_b
    return np.stack([mount + h * n, mount + lb * b + h * n, mount + lb * b - h * n,
                     mount - h * n], axis=1)


def _point_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (N, P, S) of points p (N, P, 2) to segments a→b (N, S, 2)."""
    d = (b - a)[:, None, :, :]                               # (N, 1, S, 2)
    w = p[:, :, None, :] - a[:, None, :, :]                  # (N, P, S, 2)
    dd = np.maximum(np.sum(d * d, axis=-1), 1e-300)
    u = np.clip(np.sum(w * d, axis=-1) / dd, 0.0, 1.0)
    q = w - u[..., None] * d
    return np.sqrt(np.sum(q * q, axis=-1))


def _edges(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The edges a→b (N, E, 2) of polygons (N, V, 2) (a segment: one edge; a point: none)."""
    V = poly.shape[1]
    if V == 1:
        return poly[:, :0], poly[:, :0]
    if V == 2:
        return poly[:, :1], poly[:, 1:]
    return poly, np.roll(poly, -1, axis=1)


def _overlap(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(N,) the separating-axis overlap of convex polygons A, B (N, ·, 2): the smallest
    overlap of their projections over both polygons' edge normals (> 0: they intersect)."""
    axes = []
    for poly in (A, B):
        a, b = _edges(poly)
        e = b - a
        axes.append(np.stack([-e[..., 1], e[..., 0]], axis=-1))
    ax = np.concatenate(axes, axis=1)                                  # (N, K, 2)
    ax = ax / np.maximum(np.linalg.norm(ax, axis=-1, keepdims=True), 1e-300)
    pa = np.einsum("nvi,nki->nkv", A, ax)
    pb = np.einsum("nvi,nki->nkv", B, ax)
    over = np.minimum(pa.max(-1), pb.max(-1)) - np.maximum(pa.min(-1), pb.min(-1))
    return over.min(axis=1)


def gaps(board: np.ndarray, pieces: tuple[Piece, ...], position: np.ndarray,
         angle: np.ndarray) -> np.ndarray:
    """(N,) [m] the smallest gap between the board (N, 4, 2) and the object's pieces placed
    at centres `position` (N, 2) and rotations `angle` (N,) (negative: penetration)."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], axis=-2)   # (N, 2, 2)
    ba, bb = _edges(board)
    out = np.full(board.shape[0], np.inf)
    for piece in pieces:
        core = np.einsum("nij,vj->nvi", R, piece.core) + position[:, None, :]
        apart = _point_segments(core, ba, bb).min(axis=(1, 2))
        ca, cb = _edges(core)
        if ca.shape[1]:
            apart = np.minimum(apart, _point_segments(board, ca, cb).min(axis=(1, 2)))
        over = _overlap(board, core)
        out = np.minimum(out, np.where(over > 0.0, -over, apart) - piece.radius)
    return out


def _gaps(arm, pieces: tuple[Piece, ...], phi: np.ndarray, position: np.ndarray,
          angle: np.ndarray) -> np.ndarray:
    """`gaps` of the board at phi (N, 2): by the compiled twin (`second_contact_numba`, the
    same numbers) when numba imports, else `board_corners` and `gaps`."""
    try:
        from wambat.planning import second_contact_numba as compiled
    except ImportError:       # pragma: no cover - numba missing: the NumPy reference
        return gaps(board_corners(arm, phi), pieces, position, angle)
    params = np.array([arm.l1, arm.l2, arm.phi_b, arm.l_b, arm.face_offset], dtype=float)
    return compiled.gaps(np.ascontiguousarray(phi, dtype=float), params,
                         *compiled.pack(pieces), np.ascontiguousarray(position, dtype=float),
                         np.ascontiguousarray(angle, dtype=float))


@dataclass(frozen=True)
class SecondContact:
    """The check of one strike: `clear` (the bodies separate and do not touch again; bodies
    that never separate within the window are not clear); `separated` [s after
    t*] when the gap first exceeds the separation (NaN: never within the window); `touch`
    [s after t*] of the first later gap ≤ clearance (NaN: none); `min_gap` [m] the smallest
    gap after separation (inf: never separated); `strike_gap` [m] the gap at t* (≈ 0: the
    planned contact); `samples` the gaps evaluated."""

    clear: bool
    separated: float
    touch: float
    min_gap: float
    strike_gap: float
    samples: int


def _stop_samples(stop: JointStop, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(θ, ω) of a joint's stop at times s (N,) ≥ 0 [s after t*]: `JointStop.sample` by
    each sample's phase (its start state and constant jerk), at rest after the last."""
    starts = np.array(stop.phase_starts())                         # (4, 3)
    jerks = np.append(np.asarray(stop.jerks, dtype=float), 0.0)     # (4,)
    breaks = stop.breaks
    k = np.clip(np.searchsorted(breaks, s, side="right") - 1, 0, 3)
    u = np.maximum(s, 0.0) - breaks[k]
    th, om, al, j = starts[k, 0], starts[k, 1], starts[k, 2], jerks[k]
    rest = k == 3
    om_k = np.where(rest, 0.0, om)
    al_k = np.where(rest, 0.0, al)
    theta = th + u * (om_k + u * (0.5 * al_k + u * j / 6.0))
    omega = om_k + u * (al_k + 0.5 * j * u)
    return theta, omega


@dataclass(frozen=True)
class Motions:
    """Both bodies after t* in the planner's model: the joints' stops (2 `JointStop`), the
    object's flight `flight(s) -> (p (N, 2), v (N, 2))` at times s (N,) [s after t*], its
    angle θ* and spin ω_o⁺ [rad, rad/s]."""

    joints: tuple[JointStop, JointStop]
    flight: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    theta: float
    spin: float

    def gaps(self, arm, pieces: tuple[Piece, ...], s: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
        """(gap (N,) [m], closing-speed bound (N,) [m/s]) at times s (N,) after t*."""
        states = [_stop_samples(j, s) for j in self.joints]
        q = np.stack([x[0] for x in states], axis=-1)
        w = np.stack([x[1] for x in states], axis=-1)
        p, v = self.flight(s)
        g = _gaps(arm, pieces, q, p, self.theta + self.spin * s)
        rho = max(float(np.max(np.hypot(*pc.core.T))) + pc.radius for pc in pieces)
        reach2 = arm.l2 + arm.l_b + arm.face_offset
        bat = np.abs(w[:, 0]) * (arm.l1 + reach2) + np.abs(w[:, 1]) * reach2
        return g, SPEED_MARGIN * (bat + np.hypot(v[:, 0], v[:, 1]) + abs(self.spin) * rho)


def check(arm, pieces: tuple[Piece, ...], motions: Motions, window: float, step: float,
          separation: float, clearance: float) -> SecondContact:
    """Sample the gap after t* (module docstring): window, step [s]; separation, clearance
    [m]."""
    if not (window > 0.0 and step > 0.0 and math.isfinite(window / step)):
        raise InputError(f"window = {window!r} s and step = {step!r} s must be > 0")
    s = np.linspace(0.0, window, int(math.ceil(window / step)) + 1)
    g, speed = motions.gaps(arm, pieces, s)
    count = s.size
    apart = np.flatnonzero(g > separation)
    if not apart.size:        # never apart: the object rides on the bat, no clean strike
        return SecondContact(False, math.nan, math.nan, math.inf, float(g[0]), count)
    j0 = int(apart[0])
    dt = s[1] - s[0]
    lo = np.minimum(g[j0:-1], g[j0 + 1:]) - 0.5 * dt * np.maximum(speed[j0:-1],
                                                                  speed[j0 + 1:])
    hits = np.flatnonzero(g[j0:] <= clearance)
    end = hits[0] if hits.size else g.size - 1 - j0           # intervals before a touch
    low = float(np.min(g[j0:j0 + end + 1]))
    touch = float(s[j0 + hits[0]]) if hits.size else math.nan
    look = np.flatnonzero(lo[:end] <= clearance)               # intervals to look into
    if look.size:                                              # all in one evaluation
        u = np.linspace(0.0, dt, REFINE + 1)[1:-1]
        sub = (s[j0 + look][:, None] + u[None, :]).ravel()
        gs, _ = motions.gaps(arm, pieces, sub)
        count += sub.size
        low = min(low, float(np.min(gs)))
        k = np.flatnonzero(gs <= clearance)
        if k.size:
            touch = float(sub[k[0]])
    return SecondContact(math.isnan(touch), float(s[j0]), touch, low, float(g[0]), count)


def motions_of(plan, arm, obj, predictor, window: float) -> Motions:
    """The planner's model after t* of a `Plan`: each joint's follow-through from the swing's
    (φ*, ω*, α*) within the arm's limits, the object from its predicted centre at t* with
    v_o⁺, ω_o⁺ by `predictor` (a `wambat.prediction.FlightPredictor`) over `window` [s]."""
    t_star = float(plan.t_star)
    q, w, a = plan.trajectory.sample(np.array(t_star))
    joints = tuple(JointStop.of(float(q[k]), float(w[k]), float(a[k]), arm.limits[k])
                   for k in range(2))
    ob = plan.object_at_t_star
    traj = predictor.trajectory(np.asarray(ob.position, float),
                                np.asarray(plan.velocity_after, float),
                                float(plan.spin_after), obj.e_d, obj.e_m, float(window))

    def flight(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, v = traj(np.asarray(s, dtype=float))
        return np.reshape(p, (-1, 2)), np.reshape(v, (-1, 2))

    return Motions((joints[0], joints[1]), flight, float(ob.theta), float(plan.spin_after))


@dataclass(frozen=True)
class Screen:
    """The planner's second-contact screen (its settings `second_contact_*`): the check of a
    plan (`check_plan`) and of the next states of its region when it fails (`first_clear`)."""

    arm: object
    obj: object
    pieces: tuple[Piece, ...]
    predictor: object
    window: float          # [s] after t*
    step: float            # [s]
    separation: float      # [m]
    clearance: float       # [m]
    alternates: int        # further states tried when the chosen one fails

    @classmethod
    def of(cls, config) -> Screen | None:
        """From a `PlannerConfig` (None when `second_contact_check` is off)."""
        from wambat.prediction import get_predictor

        s = config.settings
        if not s.second_contact_check:
            return None
        return cls(config.arm, config.obj, object_pieces(config.obj.shape, config.obj.geometry),
                   get_predictor(s.predictor), float(s.second_contact_window),
                   float(s.second_contact_step), float(s.second_contact_separation),
                   float(s.second_contact_clearance), int(s.second_contact_alternates))

    def check_plan(self, plan) -> SecondContact:
        """The check of one `Plan` in the planner's model (`motions_of`, `check`)."""
        motions = motions_of(plan, self.arm, self.obj, self.predictor, self.window)
        return check(self.arm, self.pieces, motions, self.window, self.step, self.separation,
                     self.clearance)

    def candidates(self, space, region, plan) -> list:
        """Up to `alternates` other found states of the region (`search.Choice`), spread over
        it from the plan's (φ1, ω2) (`spread_choices`)."""
        return spread_choices(space, region, float(plan.phi[0]), float(plan.omega[1]),
                              self.alternates)

    def first_clear(self, plan, space, region, plan_from):
        """`plan` when its check clears; else the first of `candidates` whose plan
        (`plan_from(region with that choice)` -> Plan | NoPlan, the planner's own checks)
        clears; else None (the cycle's `Reason.SECOND_CONTACT`). Returns (the plan or None,
        the checks made)."""
        from dataclasses import replace

        checks = [self.check_plan(plan)]
        if checks[-1].clear:
            return plan, checks
        seen = {(tuple(np.round(plan.phi, 12)), tuple(np.round(plan.omega, 12)))}
        for choice in self.candidates(space, region, plan):
            other = plan_from(replace(region, choice=choice))
            if not getattr(other, "found", False):
                continue
            key = (tuple(np.round(other.phi, 12)), tuple(np.round(other.omega, 12)))
            if key in seen:
                continue
            seen.add(key)
            checks.append(self.check_plan(other))
            if checks[-1].clear:
                return other, checks
        return None, checks


def spread_choices(space, region, phi1: float, omega2: float, count: int) -> list:
    """Up to `count` found states of the region other than the one at (φ1 [rad], ω2
    [rad/s]) (`search.Choice`), spread over it: the found cells ordered by their distance
    from (φ1, ω2) (scaled by the region's extent, as `stopping.stoppable_choice`), taken at
    evenly spaced ranks (the nearest and the farthest among them), ω1 solved for each by the
    search's step 2(b) (`StateSpace.extend`: the cells' own ω1 may be a task table's)."""
    from wambat.planning.search import Choice

    found = np.asarray(region.cells_found, dtype=bool)
    pose = np.asarray(region.cells_pose)[found].astype(int)
    w2 = np.asarray(region.cells_omega2, dtype=float)[found]
    if count <= 0 or not pose.size:
        return []
    phi = space.poses.phi[pose, 0]
    scale1 = max(float(np.ptp(phi)), 1e-9)
    scale2 = max(float(np.ptp(w2)), 1e-9)
    far = np.hypot((phi - phi1) / scale1, (w2 - omega2) / scale2)
    order = np.argsort(far, kind="stable")
    order = order[far[order] > 0.0]
    if not order.size:
        return []
    ranks = np.unique(np.round(np.linspace(0, order.size - 1,
                                           min(count, order.size))).astype(int))
    pick = order[ranks]
    ext = space.extend(pose[pick], w2[pick])       # ω1 solved as the search's choice is
    return [Choice(int(pose[i]), float(ext.omega1[k]), float(w2[i]))
            for k, i in enumerate(pick)
            if bool(ext.found[k]) and math.isfinite(float(ext.omega1[k]))]
