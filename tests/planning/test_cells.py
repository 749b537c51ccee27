"""The compiled cell test (`cells_numba`) against its NumPy reference (`cells`), and both
against the planner's generic sign tests through the same tables."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from wambat.planning import cells, cells_numba

TAU_P = 0.02   # [s] switch delay used below (any positive value serves)


@pytest.fixture(scope="module", params=[("pingpong", "board", 2.5, (0.30, 0.40)),
                                        ("dumbbell", "pins", 2.6, (0.40, 0.60))])
def space(request, arm):
    name, target, x, point = request.param
    pl = planner(arm, name, target, x)
    t0 = 0.2
    state = true_state(name, t0, batting_point=point)
    start = pl._start(at_rest(t0), t0 + TAU_P)
    t_star = pl.initial_t_star(state, at_rest(t0), t0 + TAU_P)
    return pl.space_at(pl.predict(state, t_star), start, t0 + TAU_P)


def _cells(space):
    m = space.poses.count
    grid = np.linspace(*space.limits[1].velocity, 50)
    return np.repeat(np.arange(m), grid.size), np.tile(grid, m)


def test_compiled_cells_match_the_numpy_reference(space):
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    pose, omega2 = _cells(space)
    n = space.settings.omega1_intervals
    ranges = [impl.sample_ranges(P, r2lo, r2hi, unit, obj, pose, omega2, n)
              for impl in (cells, cells_numba)]
    assert ranges[0][3] == ranges[1][3] > 0
    assert np.allclose(ranges[0][:3], ranges[1][:3], rtol=0, atol=1e-12)
    table = space.task_table(pose, np.stack([omega2, omega2], -1))   # any table serves
    packed = (table.alpha, table.spin, table.speed, table.sight)
    ref = cells.feasible_cells(P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed, pose, omega2, n)
    jit = cells_numba.feasible_cells(P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed, pose,
                                     omega2, n)
    assert ref[0].any() and np.array_equal(ref[0], jit[0])
    assert np.array_equal(ref[2], jit[2]) and set(np.unique(ref[2])) <= {0, 1, 2, 3}
    assert np.allclose(ref[1][ref[0]], jit[1][jit[0]], rtol=0, atol=1e-9)
    # region mode's path: the points' impacts kept from the range pass, not solved again
    (_, cached) = cells_numba.sample_ranges(P, r2lo, r2hi, unit, obj, pose, omega2, n, keep=True)
    again = cells_numba.feasible_cells(P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed, pose,
                                       omega2, n, cached=cached)
    for a, b in zip(jit, again, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    # the one-pass path through a kept table: the same answer, and the range it evaluated
    # lies within the range pass's (it stops at each cell's first bracket)
    once, (lo, hi, top, any_valid) = cells_numba.cells_with_ranges(
        P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed, pose, omega2, n)
    for a, b in zip(jit, once, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    full = ranges[1]
    assert any_valid and full[0] <= lo <= hi <= full[1] and top <= full[2]


def test_cells_agree_with_the_generic_tabulated_sign_tests(space):
    """The same cells decided by `StateSpace.omega1_range`, `objective` (through the same
    impulse and task tables) and the reachable sets, one NumPy call each."""
    pose, omega2 = _cells(space)
    ext, table = space.extend(pose, omega2, tabulate=True, solve=False, return_table=True)
    n = space.settings.omega1_intervals
    lo, hi = space.omega1_range(pose, omega2)
    ok = space.reach2[pose].contains(omega2) & (lo <= hi)
    w1 = np.where(ok[:, None], lo[:, None] + (hi - lo)[:, None] * np.linspace(0, 1, n + 1), 0)
    om = np.stack([w1.ravel(), np.repeat(omega2, n + 1)], -1)
    g = space.objective(np.repeat(pose, n + 1), om, table).reshape(w1.shape)
    g = np.where(space.reach1[pose].contains(w1.T).T & ok[:, None], g, np.nan)
    flip = ~np.isnan(g[:, :-1]) & ~np.isnan(g[:, 1:]) & (
        (np.sign(g[:, :-1]) != np.sign(g[:, 1:])) | (g[:, :-1] == 0.0))
    assert ext.found.any() and np.array_equal(ext.found, flip.any(axis=1))
    rows = np.nonzero(ext.found)[0]
    first = np.argmax(flip[rows], axis=1)
    a, b = w1[rows, first], w1[rows, first + 1]
    assert np.all((ext.omega1[rows] >= np.minimum(a, b) - 1e-12)
                  & (ext.omega1[rows] <= np.maximum(a, b) + 1e-12))


def test_region_search_without_numba_gives_the_same_cells(space, monkeypatch):
    """The planner's NumPy fallback (`cells` instead of `cells_numba`) on a whole region."""
    from wambat.planning import states
    from wambat.planning.search import region_search

    compiled = region_search(space)
    monkeypatch.setattr(states, "_cells_backend", lambda: cells)
    fallback = region_search(space)
    assert compiled.cells_found.any()
    assert np.array_equal(compiled.cells_found, fallback.cells_found)
    assert np.allclose(compiled.cells_omega1, fallback.cells_omega1, rtol=0, atol=1e-9,
                       equal_nan=True)
    assert compiled.area == fallback.area


def test_compiled_solved_cells_match_the_numpy_bisection(space):
    """Step 2(b)iii on the table (`extend(..., table=...)`, solve=True): the compiled
    Illinois iteration gives the NumPy path's cells and ω1, and |g(ω1)| ≤ the tolerance."""
    from wambat.planning.states import TABLE_TOLERANCE

    pose, omega2 = _cells(space)
    _, table = space.extend(pose, omega2, tabulate=True, solve=False, return_table=True)
    fast = space.extend(pose, omega2, table=table)
    ref = space.extend(pose, omega2, table=table, compiled=False)
    assert fast.found.any()
    assert np.array_equal(fast.found, ref.found) and np.array_equal(fast.reason, ref.reason)
    assert np.allclose(fast.omega1[fast.found], ref.omega1[ref.found], rtol=0, atol=1e-9)
    g = space.objective(pose[fast.found], np.stack([fast.omega1, omega2], -1)[fast.found],
                        table)
    assert np.all(np.abs(g) <= TABLE_TOLERANCE)


def test_compiled_coarse_table_equals_the_numpy_one(space):
    """Paper mode's coarse task table: the sample ranges in one compiled pass give the
    table of the NumPy lookups."""
    space = dataclasses.replace(space, reuse=None)     # a table of its own, none kept
    fast, ref = space.coarse_table(), space.coarse_table(compiled=False)
    for field in ("alpha", "spin", "speed"):
        assert np.allclose(getattr(fast, field), getattr(ref, field), rtol=1e-12, atol=1e-12)
    assert fast.sight == ref.sight
