"""Region mode's robust choice (`planning/robust.py`, `robust_numba.py`): the crossing's
sensitivities against central differences of the NumPy impact and the predictor's task test;
a case where the robust choice's crossing provably spreads less than the innermost one's
(sampled through the real impact and predictor, not the first-order model); the chosen state
still passes every constraint re-checked; the settings refuse bad values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, at_rest, planner, scenario_spaces, true_state
from tests.planning.test_planner import recheck
from wambat.errors import InputError
from wambat.model.impact import object_after, solve
from wambat.planning import ObjectState, Plan, PlannerSettings
from wambat.planning.robust import estimate_uncertainty, spreads, uncertainty_matrix
from wambat.planning.robust_numba import PARAMETERS
from wambat.planning.search import boundary_margins, region_search
from wambat.planning.stopping import check_stop
from wambat.prediction import task_test

T0 = 0.2
BEST = {"mode": "region", "inertia": "arm", "contact_samples": 32, "omega2_samples": 32}


def _crossing(space, pose: int, omega, moves) -> np.ndarray:
    """q_y (N,) of the state under N moves of θ (N, 7) (`PARAMETERS` order) by the NumPy
    impact `solve` (eqs. (2), (52), Section 2), (6), (7) and the predictor's `task_test`."""
    o, s, P, pred = space.obj, space.settings, space.poses, space.predicted
    r = P.r_o[pose]
    u_b = space.J[pose] @ np.asarray(omega, float)                     # eq. (52)
    v_plus, w_plus = [], []
    for de, dmu, _, _, dvx, dvy, dw in moves:
        v_o = pred.velocity + np.array([dvx, dvy])
        w_o = pred.omega + dw
        u_o = v_o + w_o * np.array([-r[1], r[0]])                       # eq. (2)
        hit = solve(space.W[pose], P.n[pose], u_o - u_b, o.friction + dmu, o.restitution + de)
        v, w = object_after(v_o, w_o, o.mass, o.moment_of_inertia, r, hit.impulse)
        v_plus.append(v)
        w_plus.append(w)
    cross = task_test(pred.position, np.array(v_plus), np.array(w_plus),
                      o.e_d + moves[:, 2], o.e_m + moves[:, 3], space.target, s.task_horizon,
                      predictor="rk4", n_grid=s.task_grid)
    assert bool(np.all(cross.found))
    return cross.p[:, 1]


def _solved_cells(space, count: int):
    """Up to `count` found cells of the space's region with ω1 solved by the predictor."""
    region = region_search(space)
    f = np.flatnonzero(region.cells_found)
    pick = f[np.unique(np.linspace(0, f.size - 1, min(count, f.size)).astype(int))]
    ext = space.extend(region.cells_pose[pick], region.cells_omega2[pick])
    ok = ext.found
    return ext.pose[ok], ext.omega1[ok], ext.omega2[ok]


@pytest.mark.parametrize("scenario", [SCENARIOS[0], SCENARIOS[2]], ids=["ball", "square"])
def test_sensitivities_equal_central_differences_of_the_numpy_impact_and_predictor(
        arm, scenario):
    """∂q_y/∂θ of the kernel (forward differences of the compiled impact and RK4) against
    central differences through `impact.solve` and `task_test`, every parameter of
    `PARAMETERS`, for several found states (the spinning square: ω_o's entry too)."""
    space = scenario_spaces(arm, scenario, **BEST)[0]
    o = space.obj
    pose, w1, w2 = _solved_cells(space, 4)
    assert pose.size >= 2
    s = spreads(space, pose, w1, w2)
    steps = np.array([1e-4 * o.restitution, 1e-4 * o.friction, 1e-4 * o.e_d, 1e-4 * o.e_m,
                      1e-4, 1e-4, 1e-3])
    for k in range(pose.size):
        moves = np.vstack([np.diag(steps), -np.diag(steps), np.zeros((1, 7))])
        q = _crossing(space, int(pose[k]), (w1[k], w2[k]), moves)
        central = (q[:7] - q[7:14]) / (2 * steps)
        assert q[14] == pytest.approx(s.q_y[k], abs=1e-9)       # the same nominal flight
        assert s.q_y[k] == pytest.approx(space.target[1], abs=2e-4)   # ω1 solves (53)
        for j, name in enumerate(PARAMETERS):
            assert s.gradient[k, j] == pytest.approx(central[j], rel=2e-3, abs=2e-4), name


def test_the_robust_choice_provably_spreads_less_than_the_innermost(arm):
    """The ball's region at its first t*: the robust choice differs from the innermost, and
    under 400 draws of the belief Σ (the same draws for both states) its crossing, computed
    by the real impact and predictor, has a smaller standard deviation and lands inside the
    board (±0.12 m) more often; the first-order σ predicts each sampled one within 15 %."""
    chosen = {}
    for rule in ("innermost", "robust"):
        space = scenario_spaces(arm, SCENARIOS[0], region_choice=rule, **BEST)[0]
        c = region_search(space).choice
        chosen[rule] = (space, c)
    (space, inner), (_, robust) = chosen["innermost"], chosen["robust"]
    assert (inner.pose, inner.omega2) != (robust.pose, robust.omega2)
    cov = uncertainty_matrix(space)
    draws = np.random.default_rng(3).multivariate_normal(np.zeros(7), cov, size=400)
    q = {rule: _crossing(space, c.pose, (c.omega1, c.omega2), draws)
         for rule, (_, c) in chosen.items()}
    sd = {rule: float(np.std(v)) for rule, v in q.items()}
    assert sd["robust"] < 0.9 * sd["innermost"], sd
    inside = {rule: int(np.sum(np.abs(v - space.target[1]) <= 0.12)) for rule, v in q.items()}
    assert inside["robust"] > inside["innermost"], inside
    for rule, (_, c) in chosen.items():
        first = spreads(space, np.array([c.pose]), np.array([c.omega1]), np.array([c.omega2]))
        assert float(first.sigma[0]) == pytest.approx(sd[rule], rel=0.15), rule


def test_the_robust_choice_is_an_inner_cell_ranked_by_its_spread(arm):
    """Every state `choose_robust` ranks first is a found cell at least `robust_margin` × the
    largest boundary distance from Ξ's edge, and no evaluated inner cell spreads less."""
    space = scenario_spaces(arm, SCENARIOS[0], region_choice="robust", **BEST)[0]
    region = region_search(space)
    c = region.choice
    m, q = space.poses.count, space.settings.omega2_samples
    found = region.cells_found.reshape(m, q)
    grid = region.cells_omega2[:q]
    seg = next(sg for sg in space.poses.segments if c.pose in sg)
    dist = boundary_margins(space.poses.phi[seg, 0], grid, found[seg])
    row, col = int(np.flatnonzero(seg == c.pose)[0]), int(np.argmin(np.abs(grid - c.omega2)))
    assert found[seg][row, col]
    assert dist[row, col] >= space.settings.robust_margin * dist.max()
    rows, cols = np.nonzero(dist >= space.settings.robust_margin * dist.max())
    w1 = region.cells_omega1.reshape(m, q)[seg]
    every = spreads(space, seg[rows], w1[rows, cols], grid[cols])
    mine = spreads(space, np.array([seg[row]]), w1[row:row + 1, col], grid[col:col + 1])
    assert float(mine.sigma[0]) <= float(np.min(every.sigma)) + 1e-3


@pytest.mark.parametrize("scenario", [SCENARIOS[0], SCENARIOS[2]], ids=["ball", "square"])
def test_a_robust_plan_passes_every_constraint_re_checked(arm, scenario):
    """One cycle with region_choice = "robust": a plan, every constraint of Fig. 10 and the
    stop re-checked independently (`test_planner.recheck`, `check_stop`; W of (57), which
    the re-check solves with)."""
    name, target, x, point, omega = scenario
    window = "horizontal" if target == "net" else "vertical"
    pl = planner(arm, name, target, x, mode="region", region_choice="robust",
                 robust_window=window)
    plan = pl.plan(true_state(name, T0, omega=omega, batting_point=point), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    recheck(plan, pl, at_rest(T0))
    assert check_stop(pl.stop_limits, plan.trajectory.joints,
                      plan.t_star - plan.trajectory.t_start).ok


def test_the_estimate_s_covariance_enters_sigma(arm):
    """A velocity covariance in the estimate raises every state's σ (Σ's (v, ω) block from
    `estimate_uncertainty`), and none leaves the block 0."""
    state = true_state("pingpong", T0)
    assert estimate_uncertainty(state, 0.3) is None
    cov = np.diag([1e-6, 1e-6, 4e-4, 4e-4])
    noisy = ObjectState(t=state.t, position=state.position, velocity=state.velocity,
                        covariance=cov, omega_sigma=2.0)
    u = estimate_uncertainty(noisy, 0.3, rate=0.5)
    assert np.allclose(u[:2, :2], cov[2:, 2:]) and u[2, 2] == pytest.approx(
        (2.0 * math.exp(-0.15)) ** 2)
    pl = planner(arm, region_choice="robust", **BEST)
    t_a = T0 + pl.config.tau_p
    t_star = pl.initial_t_star(state, at_rest(T0), t_a)
    start = pl._start(at_rest(T0), t_a)
    plain = pl.space_at(pl.predict(state, t_star), start, t_a)
    wide = pl.space_at(pl.predict(noisy, t_star), start, t_a)
    assert np.all(uncertainty_matrix(plain)[4:, 4:] == 0.0)
    pose, w1, w2 = _solved_cells(plain, 3)
    assert np.all(spreads(wide, pose, w1, w2).sigma > spreads(plain, pose, w1, w2).sigma)


def test_the_horizontal_window_reads_the_descent(arm):
    """robust_window = "horizontal" scales the vertical σ by v_x / (−v_y) at the crossing."""
    space = scenario_spaces(arm, SCENARIOS[2], robust_window="horizontal", **BEST)[0]
    vertical = scenario_spaces(arm, SCENARIOS[2], **BEST)[0]
    pose, w1, w2 = _solved_cells(vertical, 3)
    h, v = spreads(space, pose, w1, w2), spreads(vertical, pose, w1, w2)
    ratio = np.where(v.v_end[:, 1] < 0, v.v_end[:, 0] / -v.v_end[:, 1], np.inf)
    assert np.allclose(h.sigma, v.sigma * ratio)


@pytest.mark.parametrize("field, value", [("region_choice", "best"),
                                          ("robust_window", "diagonal"),
                                          ("belief_e", -0.1), ("belief_e_m", float("nan")),
                                          ("robust_margin", 1.5), ("robust_candidates", 0)])
def test_bad_robust_settings_are_refused(field, value):
    with pytest.raises(InputError, match=field):
        PlannerSettings(**{field: value})


def test_without_the_rk4_predictor_the_robust_rule_is_the_innermost(arm):
    """Under the closed-form post-impact predictor (no compiled strike) the spreads are not
    computed and region mode chooses the innermost cell, as with region_choice = innermost."""
    chosen = []
    for rule in ("innermost", "robust"):
        space = scenario_spaces(arm, SCENARIOS[1], region_choice=rule, predictor="closed_form",
                                **BEST)[0]
        assert spreads(space, np.array([0]), np.array([0.0]), np.array([-3.0])) is None
        c = region_search(space).choice
        chosen.append((c.pose, c.omega2))
    assert chosen[0] == chosen[1]


@pytest.mark.parametrize("covariance", ["bad", [[1.0, 2.0], [3.0]], {"a": 1.0}, None,
                                        np.eye(4) * (1 + 1j), np.full((4, 4), np.nan),
                                        np.eye(3)])
@pytest.mark.parametrize("omega_sigma", ["x", None, math.nan])
def test_estimate_uncertainty_never_raises_on_what_an_estimate_holds(covariance, omega_sigma):
    """Inside the real-time cycle: an unusable covariance gives None, an unusable σ_ω a zero
    spin term; a usable covariance keeps its velocity block."""
    class Held:
        pass
    state = Held()
    state.covariance, state.omega_sigma = covariance, omega_sigma
    assert estimate_uncertainty(state, 0.2) is None
    state.covariance = np.diag([1e-6, 1e-6, 4e-4, 9e-4])
    out = estimate_uncertainty(state, 0.2)
    assert np.array_equal(out, np.diag([4e-4, 9e-4, 0.0]))
