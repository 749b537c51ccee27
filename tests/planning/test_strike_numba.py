"""The chosen state's compiled refine and final check (`strike_numba`) against their NumPy
references (`StateSpace.refine(..., compiled=False)`, `StateSpace.strike`)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, scenario_spaces


@pytest.fixture(scope="module", params=SCENARIOS, ids=[s[0] for s in SCENARIOS])
def space(request, arm):
    (space,) = scenario_spaces(arm, request.param, mode="region", contact_samples=50,
                               omega2_samples=50)
    return space


def _found_cells(space):
    m = space.poses.count
    grid = np.linspace(*space.limits[1].velocity, space.settings.omega2_samples)
    ext = space.extend(np.repeat(np.arange(m), grid.size), np.tile(grid, m), tabulate=True,
                       solve=False)
    return ext.pose[ext.found], ext.omega2[ext.found], ext.omega1[ext.found]


def test_compiled_refine_is_the_numpy_refine(space):
    """From every feasible cell's tabulated ω1 the compiled refine returns the NumPy path's
    ω1 bit for bit, and that ω1 meets (53) within the tolerance under the predictor."""
    pose, omega2, omega1 = _found_cells(space)
    assert pose.size > 0
    solved = 0
    for p, w2, w1 in zip(pose, omega2, omega1, strict=True):
        fast = space.refine(int(p), float(w2), float(w1))
        ref = space.refine(int(p), float(w2), float(w1), compiled=False)
        assert fast == ref or (np.isnan(fast) and np.isnan(ref))
        if np.isfinite(fast):
            solved += 1
            hit = space.strike(np.array([p]), np.array([[fast, w2]]))
            assert abs(hit.dy[0]) <= space.settings.task_tolerance
    assert solved > 0


def test_compiled_refine_without_a_bracket_is_nan(space):
    """Far from any root (ω1 at the end of a pose's range where (55) fails or no sign change
    lies within ±0.3 rad/s) both paths say NaN alike, on random states."""
    rng = np.random.default_rng(7)
    lo1, hi1 = space.limits[0].velocity
    lo2, hi2 = space.limits[1].velocity
    agree = 0
    for _ in range(40):
        p = int(rng.integers(space.poses.count))
        w1, w2 = float(rng.uniform(lo1, hi1)), float(rng.uniform(lo2, hi2))
        fast = space.refine(p, w2, w1)
        ref = space.refine(p, w2, w1, compiled=False)
        assert fast == ref or (np.isnan(fast) and np.isnan(ref))
        agree += int(np.isnan(fast))
    assert agree > 0


def test_strike_one_is_strike(space):
    """The compiled final check gives `strike`'s impact and crossing bit for bit where the
    impact is valid, and NaN crossings where it is not."""
    rng = np.random.default_rng(3)
    pose, omega2, omega1 = _found_cells(space)
    lo1, hi1 = space.limits[0].velocity
    states = [(int(p), float(w1), float(w2)) for p, w1, w2 in zip(pose, omega1, omega2,
                                                                   strict=True)]
    states += [(int(rng.integers(space.poses.count)), float(rng.uniform(lo1, hi1)),
                float(w2)) for w2 in rng.uniform(*space.limits[1].velocity, 30)]
    valid = invalid = 0
    for p, w1, w2 in states:
        one = space.strike_one(p, np.array([w1, w2]))
        ref = space.strike(np.array([p]), np.array([[w1, w2]]))
        assert one.valid[0] == ref.valid[0]
        if ref.valid[0]:
            valid += 1
            for name in ("dy", "v_after", "spin_after", "crossing", "t_cross"):
                assert np.array_equal(getattr(one, name), getattr(ref, name)), name
        else:
            invalid += 1
            assert np.isnan(one.dy[0]) and np.all(np.isnan(one.crossing))
    assert valid > 0 and invalid > 0


def test_compiled_exact_cells_are_the_numpy_extend(space):
    """Step 2 with the predictor and no table (`extend(pose, ω2)`, as the stop constraint's
    alternates use it): the compiled cells give the NumPy path's reasons and ω1 bit for bit,
    on the region's feasible cells and on a random sample of all cells."""
    rng = np.random.default_rng(5)
    pose, omega2, _ = _found_cells(space)
    m = space.poses.count
    grid = np.linspace(*space.limits[1].velocity, space.settings.omega2_samples)
    pose = np.concatenate([pose, rng.integers(m, size=60)])
    omega2 = np.concatenate([omega2, rng.choice(grid, 60)])
    fast = space.extend(pose, omega2)
    ref = space.extend(pose, omega2, compiled=False)
    assert np.array_equal(fast.reason, ref.reason) and np.array_equal(fast.found, ref.found)
    assert np.array_equal(fast.omega1, ref.omega1, equal_nan=True)
    assert fast.found.any() and set(np.unique(fast.reason)) >= {0, 3}
