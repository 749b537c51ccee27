"""The second-contact screen (`wambat.planning.second_contact`): its gaps against the
simulator's shape distance and a dense point-sampled distance; its check against dense
sampling of both paths; the planner's hook (the chosen state screened, the next states of the
region tried, `Reason.SECOND_CONTACT` when none clears); bad settings refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, at_rest, planner, true_state
from wambat.config import load_object
from wambat.errors import InputError
from wambat.planning import NoPlan, Plan, PlannerSettings, Reason
from wambat.planning import second_contact as sc
from wambat.sim.contact import bat_shape
from wambat.sim.shapes import distance, object_shape, place
from wambat.trajectory.follow_through import JointStop

OBJECTS = ("pingpong", "dumbbell", "square")
T0 = 0.2


def _near_board(arm, rng, n):
    """n random bat poses and object poses near the board (centre within ~4 cm of it)."""
    phi = np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(0.5, 2.5, n)])
    board = sc.board_corners(arm, phi)
    u = rng.uniform(0.0, 1.0, n)[:, None]
    pos = board[:, 0] + u * (board[:, 1] - board[:, 0]) + rng.normal(0.0, 0.04, (n, 2))
    return phi, board, pos, rng.uniform(-4.0, 4.0, n)


@pytest.mark.parametrize("name", OBJECTS)
def test_gaps_equal_the_simulators_distance_when_apart(arm, name):
    """Where the screen says apart its gap is the simulator's closest-piece distance
    (`sim.shapes.distance`, written separately) to 1e-12 m; where the simulator sees overlap
    the screen does too."""
    obj, rng = load_object(name), np.random.default_rng(1)
    pieces, shape = sc.object_pieces(obj.shape, obj.geometry), object_shape(obj)
    phi, board, pos, ang = _near_board(arm, rng, 600)
    g = sc.gaps(board, pieces, pos, ang)
    ref = np.array([distance(bat_shape(arm, phi[i]), place(shape, pos[i], ang[i])).gap
                    for i in range(phi.shape[0])])
    apart = g > 0.0
    assert apart.sum() > 100 and (~apart).sum() > 100
    assert np.max(np.abs(g[apart] - ref[apart])) < 1e-12
    assert np.all(g[ref < 0.0] < 0.0)


def _sampled_gap(board, pieces, position, angle, n=400):
    """An independent gap of one configuration: points sampled densely on the board's and
    the pieces' outlines, their smallest distance (apart), or 'overlap' when a sampled
    point of one lies inside the other."""
    def outline(poly, radius):
        if poly.shape[0] == 1:
            a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
            return poly[0] + radius * np.stack([np.cos(a), np.sin(a)], -1)
        u = np.linspace(0.0, 1.0, n // poly.shape[0], endpoint=False)[:, None]
        return np.concatenate([a + u * (b - a) for a, b in
                               zip(poly, np.roll(poly, -1, 0), strict=True)])

    def inside(points, poly):        # convex, counterclockwise or clockwise
        e = np.roll(poly, -1, 0) - poly
        cross = (e[None, :, 0] * (points[:, None, 1] - poly[None, :, 1])
                 - e[None, :, 1] * (points[:, None, 0] - poly[None, :, 0]))
        return np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)

    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    B = outline(board, 0.0)
    best, overlap = math.inf, False
    for piece in pieces:
        core = piece.core @ R.T + position
        P = outline(core, piece.radius)
        if piece.core.shape[0] == 1:
            overlap |= bool(np.any(np.hypot(*(B - core[0]).T) < piece.radius))
        else:
            overlap |= bool(np.any(inside(B, core)))
        overlap |= bool(np.any(inside(P, board)))
        best = min(best, float(np.min(np.hypot(*(B[:, None] - P[None]).transpose(2, 0, 1)))))
    return "overlap" if overlap else best


@pytest.mark.parametrize("name", OBJECTS)
def test_gaps_against_a_dense_point_sampled_distance(arm, name):
    """Against outlines sampled every ≤ 1 mm: apart, the screen's gap is at most the sampled
    one and within the sampling's 1 mm of it; overlap (including a board across the square
    with no vertex inside the other, which the vertex-based simulator distance misses) is
    seen by both."""
    obj, rng = load_object(name), np.random.default_rng(2)
    pieces = sc.object_pieces(obj.shape, obj.geometry)
    phi, board, pos, ang = _near_board(arm, rng, 60)
    g = sc.gaps(board, pieces, pos, ang)
    for i in range(phi.shape[0]):
        ref = _sampled_gap(board[i], pieces, pos[i], ang[i])
        if ref == "overlap":
            assert g[i] < 1e-3, (i, g[i])
        else:
            assert g[i] <= ref + 1e-12 and ref - g[i] < 1e-3, (i, g[i], ref)


def test_board_across_the_square_overlaps(arm):
    """The crossing case: the board through the square's middle, no corner inside the other."""
    obj = load_object("square")
    pieces = sc.object_pieces(obj.shape, obj.geometry)
    board = sc.board_corners(arm, np.array([[0.1, 1.6]]))
    mid = 0.5 * (board[0, 0] + board[0, 2])
    g = sc.gaps(board, pieces, mid[None], np.array([0.3]))
    assert g[0] < -arm.face_offset


def _chase(arm, bat_speed, object_speed, gap0=0.004):
    """Motions where joint 1 swings at `bat_speed` [rad/s] (stopping along the
    follow-through) and a ball starts `gap0` in front of the board's middle moving along the
    board's front normal (away from it) at `object_speed` × the board point's speed."""
    obj = load_object("pingpong")
    phi = np.array([0.2, 1.6])
    joints = (JointStop.of(phi[0], bat_speed, 0.0, arm.limits[0]),
              JointStop.of(phi[1], 0.0, 0.0, arm.limits[1]))
    board = sc.board_corners(arm, phi[None])[0]
    mid = 0.5 * (board[0] + board[1])                  # on the front face
    n = (board[0] - board[3]) / np.hypot(*(board[0] - board[3]))
    r = obj.geometry["diameter"] / 2
    p0 = mid + (r + gap0) * n
    speed = abs(bat_speed) * float(np.hypot(*mid)) * object_speed
    v = speed * n

    def flight(s):
        s = np.asarray(s, float)[:, None]
        return p0 + v * s, np.broadcast_to(v, (s.shape[0], 2)).copy()

    return sc.Motions(joints, flight, 0.0, 0.0), sc.object_pieces(obj.shape, obj.geometry), obj


def _dense(arm, motions, obj, window, separation, clearance, step=2e-5):
    """The independent reference: the simulator's distance every 20 µs along both paths."""
    shape = object_shape(obj)
    s = np.arange(0.0, window + step / 2, step)
    p, _ = motions.flight(s)
    g = np.array([distance(bat_shape(arm, np.array([j.sample(np.array(t))[0]
                                                     for j in motions.joints]).ravel()),
                           place(shape, p[i], motions.theta + motions.spin * t)).gap
                  for i, t in enumerate(s)])
    apart = np.flatnonzero(g > separation)
    if not apart.size:
        return math.nan
    k = np.flatnonzero(g[apart[0]:] <= clearance)
    return math.nan if not k.size else float(s[apart[0] + k[0]])


@pytest.mark.parametrize("bat, obj_speed, touches", [(-3.0, 0.3, True), (-3.0, 0.5, True),
                                                     (-3.0, 0.7, False), (3.0, 0.5, False)])
def test_check_against_dense_sampling_of_both_paths(arm, bat, obj_speed, touches):
    """A bat swinging into (−3 rad/s) or away from (3) a ball drifting away from its face:
    the screen's verdict and first touch equal a 20 µs sampling of the simulator's distance
    (touch within the screen's refined step, 1 ms / 16)."""
    motions, pieces, obj = _chase(arm, bat, obj_speed)
    res = sc.check(arm, pieces, motions, 0.1, 1e-3, 2e-3, 0.0)
    ref = _dense(arm, motions, obj, 0.1, 2e-3, 0.0)
    assert res.clear == math.isnan(ref) == (not touches), (res, ref)
    if not res.clear:
        assert abs(res.touch - ref) <= 1e-3 / sc.REFINE + 2e-5
    else:
        assert res.min_gap > 0.0


def test_bodies_that_never_separate_are_not_clear(arm):
    """A ball resting 1 mm in front of a bat at rest never separates by 2 mm within the
    window: not a clean strike, so not clear (no touch time, no gap after separation)."""
    motions, pieces, _ = _chase(arm, 0.0, 0.0, gap0=0.001)
    res = sc.check(arm, pieces, motions, 0.1, 1e-3, 2e-3, 0.0)
    assert not res.clear
    assert math.isnan(res.separated) and math.isnan(res.touch) and res.min_gap == math.inf
    assert abs(res.strike_gap - 0.001) < 1e-6


def test_check_refines_between_samples(arm):
    """A touch that falls between two 5 ms samples is found by the refinement; with a 1 ms
    step the same touch is found at the same time to the refined step."""
    motions, pieces, obj = _chase(arm, -3.0, 0.5)
    fine = sc.check(arm, pieces, motions, 0.1, 1e-3, 2e-3, 0.0)
    coarse = sc.check(arm, pieces, motions, 0.1, 5e-3, 2e-3, 0.0)
    assert not fine.clear and not coarse.clear
    assert abs(coarse.touch - fine.touch) <= 5e-3 / sc.REFINE + 1e-3 / sc.REFINE


@pytest.mark.parametrize("scenario", [0, 1, 2])
def test_a_plans_strike_gap_is_the_planned_contact(arm, scenario):
    """At t* the screen's model has the object touching the board (the planned contact)."""
    name, target, x, point, omega = SCENARIOS[scenario]
    pl = planner(arm, name, target, x, mode="region", second_contact_check=True)
    plan = pl.plan(true_state(name, T0, omega=omega, batting_point=point), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    res = pl.second_contact.check_plan(plan)
    assert abs(res.strike_gap) < 1e-6, res
    assert res.samples >= 301


def test_planner_with_the_screen_returns_a_clear_plan_or_says_why(arm):
    """Check on: a returned plan clears the screen; with the clearance at 1 m every state
    touches again and the cycle says SECOND_CONTACT; off, the planner has no screen."""
    state = true_state("pingpong", T0)
    pl = planner(arm, mode="region", second_contact_check=True)
    plan = pl.plan(state, at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    assert pl.second_contact.check_plan(plan).clear
    stuck = planner(arm, mode="region", second_contact_check=True,
                    second_contact_clearance=1.0)
    result = stuck.plan(state, at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.SECOND_CONTACT
    assert "touch the object again" in result.detail
    assert planner(arm, mode="region").second_contact is None


def test_screen_tries_other_states_of_the_region(arm):
    """When the chosen state fails, up to `second_contact_alternates` other found states are
    tried, spread over the region (none of them the chosen state)."""
    pl = planner(arm, mode="region", second_contact_check=True,
                 second_contact_alternates=3)
    state = true_state("pingpong", T0)
    t_a = T0 + pl.config.tau_p
    pred = pl.predict(state, pl.initial_t_star(state, at_rest(T0), t_a))
    start = pl._start(at_rest(T0), t_a)
    space = pl.space_at(pred, start, t_a)
    from wambat.planning.search import region_search
    region = region_search(space)
    plan = pl._plan_from(space, region, T0, t_a)
    assert isinstance(plan, Plan)
    alternates = pl.second_contact.candidates(space, region, plan)
    assert 1 <= len(alternates) <= 3
    assert all((c.pose, c.omega2) != (region.choice.pose, region.choice.omega2)
               for c in alternates)
    failing = sc.Screen(**{**pl.second_contact.__dict__, "clearance": 1.0})
    chosen, checks = failing.first_clear(plan, space, region,
                                         lambda r: pl._plan_from(space, r, T0, t_a))
    assert chosen is None and 2 <= len(checks) <= 4


@pytest.mark.parametrize("field, value", [("second_contact_window", 0.0),
                                          ("second_contact_window", 11.0),
                                          ("second_contact_step", -1e-3),
                                          ("second_contact_separation", float("nan")),
                                          ("second_contact_clearance", -0.001),
                                          ("second_contact_alternates", -1)])
def test_bad_settings_are_refused_naming_the_value(field, value):
    with pytest.raises(InputError, match=field):
        PlannerSettings(**{field: value})


@pytest.mark.parametrize("name", OBJECTS)
def test_compiled_gaps_equal_the_numpy_reference(arm, name):
    """`second_contact_numba.gaps` (board corners and gaps in one compiled loop) equals
    `board_corners` + `gaps` on 2000 random poses near the board, apart and overlapping."""
    from wambat.planning import second_contact_numba as compiled

    obj, rng = load_object(name), np.random.default_rng(3)
    pieces = sc.object_pieces(obj.shape, obj.geometry)
    phi, board, pos, ang = _near_board(arm, rng, 2000)
    params = np.array([arm.l1, arm.l2, arm.phi_b, arm.l_b, arm.face_offset])
    fast = compiled.gaps(phi, params, *compiled.pack(pieces), pos, ang)
    ref = sc.gaps(board, pieces, pos, ang)
    assert np.any(ref < 0.0) and np.any(ref > 0.0)
    assert np.max(np.abs(fast - ref)) < 1e-12


def test_stop_samples_equal_the_follow_through_law(arm):
    """The screen's sampling of a joint's stop equals `JointStop.sample` (angle, velocity) on
    random batting states of both joints, through every phase and the rest after it."""
    rng = np.random.default_rng(4)
    s = np.concatenate([np.linspace(0.0, 0.4, 801), [0.0, 1e-9, 0.3]])
    for _ in range(40):
        for k in range(2):
            stop = JointStop.of(rng.uniform(-1, 2), rng.uniform(-4, 4), rng.uniform(-40, 40),
                                arm.limits[k])
            theta, omega = sc._stop_samples(stop, s)
            ref = stop.sample(s)
            assert np.max(np.abs(theta - ref[0])) < 1e-12
            assert np.max(np.abs(omega - ref[1])) < 1e-12
