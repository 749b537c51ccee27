"""The compiled cells' speed bound (`cells_numba._too_slow`): a cell it answers without its
points (reason 3) is one whose points all fall short of the table's slowest v*, and the
answers with and without it are the same."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, scenario_spaces
from wambat.planning import cells, cells_numba


@pytest.fixture(scope="module", params=SCENARIOS, ids=[s[0] for s in SCENARIOS])
def case(request, arm):
    """A t*'s state space, its 50 × 50 cells and the task table region mode builds."""
    (space,) = scenario_spaces(arm, request.param, mode="region", contact_samples=50,
                               omega2_samples=50, reuse_shift=0.0)
    m = space.poses.count
    grid = np.linspace(*space.limits[1].velocity, 50)
    pose, omega2 = np.repeat(np.arange(m), grid.size), np.tile(grid, m)
    _, table = space.extend(pose, omega2, tabulate=True, solve=False, return_table=True)
    return space, pose, omega2, (table.alpha, table.spin, table.speed, table.sight)


def test_bounded_cells_reach_no_target_speed(case):
    """Every cell the bound skips has no valid point (NumPy reference impacts) at or above
    the table's smallest finite v*; and it skips most no-bracket cells here."""
    space, pose, omega2, table = case
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    n = space.settings.omega1_intervals
    star_min = cells_numba.star_floor(table[2])
    assert math.isfinite(star_min)
    v, _, valid, _, _, ok1 = cells._points(P, r2lo, r2hi, unit, obj, pose, omega2, n)
    lo, hi = cells._omega1_range(P, pose, omega2)
    v_o, _, mass, _ = obj
    skipped = np.zeros(pose.size, bool)
    for k in np.nonzero(ok1)[0]:
        skipped[k] = cells_numba._too_slow(P, unit, float(v_o[0]), float(v_o[1]), float(mass),
                                           int(pose[k]), float(lo[k]), float(hi[k]),
                                           float(omega2[k]), star_min)
    speed = np.where(valid, np.hypot(v[..., 0], v[..., 1]), 0.0)
    assert np.all(speed[skipped].max(axis=1) < star_min)
    *_, reason = cells.feasible_cells(P, r1lo, r1hi, r2lo, r2hi, unit, obj, table, pose,
                                      omega2, n)
    assert np.all(reason[skipped] == 3)
    assert skipped.sum() > 0.5 * np.sum(reason == 3)
    # NaN: never skip
    assert not cells_numba._too_slow(P, unit, 0.0, 0.0, 1.0, 0, float(lo[ok1][0]),
                                     float(hi[ok1][0]), float(omega2[ok1][0]), math.nan)


def test_bound_changes_no_answer(case):
    """The compiled cells with the bound give exactly the answers without it and the NumPy
    reference's (found, reason; ω1 to 1e-9), in all three compiled passes."""
    space, pose, omega2, table = case
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    n = space.settings.omega1_intervals
    args = (P, r1lo, r1hi, r2lo, r2hi, unit, obj, table, pose, omega2, n)
    ref = cells.feasible_cells(*args)
    plain = cells_numba.feasible_cells(*args, bound=False)
    _, cached = cells_numba.sample_ranges(P, r2lo, r2hi, unit, obj, pose, omega2, n, keep=True)
    once, _ = cells_numba.cells_with_ranges(*args)
    for answer in (cells_numba.feasible_cells(*args),
                   cells_numba.feasible_cells(*args, cached=cached), once):
        for a, b in zip(answer, plain, strict=True):
            assert np.array_equal(a, b, equal_nan=True)
    assert ref[0].any() and np.array_equal(ref[0], plain[0]) and np.array_equal(ref[2], plain[2])
    assert np.allclose(ref[1][ref[0]], plain[1][plain[0]], rtol=0, atol=1e-9)


def test_no_finite_target_speed_skips_every_reachable_cell(case):
    """A table without any finite v* (no speed reaches d) brackets nothing: with the bound
    every cell past step 2(a) is reason 3 at once, as without it."""
    space, pose, omega2, table = case
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    n = space.settings.omega1_intervals
    none = (table[0], table[1], np.full_like(table[2], np.inf), table[3])
    args = (P, r1lo, r1hi, r2lo, r2hi, unit, obj, none, pose, omega2, n)
    fast, plain = cells_numba.feasible_cells(*args), cells_numba.feasible_cells(*args,
                                                                               bound=False)
    assert not fast[0].any() and np.array_equal(fast[2], plain[2])
    assert cells_numba.star_floor(none[2]) == math.inf


def test_range_pass_solves_only_the_launch_angles_that_can_raise_its_top(case):
    """The range pass leaves α unsolved (NaN) for points provably below the top found so
    far; its range equals the NumPy reference's, the unsolved points lie below that top, and
    the cell pass through these kept impacts answers as without them."""
    space, pose, omega2, table = case
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    n = space.settings.omega1_intervals
    ranges, kept = cells_numba.sample_ranges(P, r2lo, r2hi, unit, obj, pose, omega2, n,
                                             keep=True)
    ref = cells.sample_ranges(P, r2lo, r2hi, unit, obj, pose, omega2, n)
    assert ranges[3] == ref[3] > 0
    assert np.allclose(ranges[:3], ref[:3], rtol=0, atol=1e-12)
    valid = kept[..., 3] > 0
    unsolved = valid & np.isnan(kept[..., 4])
    assert unsolved.sum() > 0.5 * valid.sum()
    alpha = np.arctan2(kept[..., 1], kept[..., 0])
    assert np.all(alpha[unsolved] < ranges[2])
    args = (P, r1lo, r1hi, r2lo, r2hi, unit, obj, table, pose, omega2, n)
    for a, b in zip(cells_numba.feasible_cells(*args, cached=kept),
                    cells_numba.feasible_cells(*args), strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def test_star_floor_is_the_masked_minimum():
    """`star_floor` (compiled) equals NumPy's minimum over the finite entries, inf when there
    are none, on 500 random tables with NaN and ±inf among their entries."""
    rng = np.random.default_rng(2)
    for i in range(500):
        star = rng.uniform(0.5, 20.0, (int(rng.integers(1, 20)), int(rng.integers(1, 8))))
        star[rng.random(star.shape) < 0.2] = np.nan
        star[rng.random(star.shape) < 0.1] = np.inf
        star[rng.random(star.shape) < 0.05] = -np.inf
        if i % 50 == 0:
            star[:] = np.nan
        finite = star[np.isfinite(star)]
        ref = float(finite.min()) if finite.size else math.inf
        assert cells_numba.star_floor(star) == ref


def test_the_bound_s_atan2_is_within_its_error_on_dense_directions():
    """`_atan2_near` (the speed bound's node range) is within ATAN_ERROR of math.atan2 on
    200 000 directions spaced evenly round the circle and 200 000 random vectors of
    magnitudes 1e-6 to 1e3, axes and ±0 included; `_direction_range` holds `_direction`'s
    index for 20 000 random v⁻ at the three objects' poses."""
    theta = np.linspace(-np.pi, np.pi, 200_001)
    rng = np.random.default_rng(4)
    v = rng.normal(size=(200_000, 2)) * 10.0 ** rng.uniform(-6, 3, (200_000, 1))
    points = [(np.sin(t), np.cos(t)) for t in theta] + [tuple(p) for p in v]
    points += [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (-0.0, -1.0), (0.0, 0.0)]
    worst = 0.0
    for y, x in points:
        err = abs(cells_numba._atan2_near(float(y), float(x)) - math.atan2(y, x))
        worst = max(worst, min(err, abs(err - 2 * math.pi)))
    assert worst < cells_numba.ATAN_ERROR
    assert worst > 0.5 * cells_numba.ATAN_ERROR        # the stated error is the fit's own


def test_direction_range_holds_the_exact_index(case):
    """`_direction_range` brackets `_direction`'s index of random v⁻ at every pose."""
    space, *_ = case
    P, _, _, _, _, unit, _ = space._packed
    D = unit.shape[1]
    rng = np.random.default_rng(6)
    for _ in range(20_000):
        p = int(rng.integers(P.shape[0]))
        vx, vy = rng.normal(size=2) * 10.0 ** rng.uniform(-3, 1.5)
        x, inside = cells_numba._direction(P, D, p, float(vx), float(vy))
        lo, hi, inside2 = cells_numba._direction_range(P, D, p, float(vx), float(vy))
        assert inside == inside2 and lo <= x <= hi and hi - lo < 0.05   # nodes
