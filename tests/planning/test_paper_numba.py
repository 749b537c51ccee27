"""Paper mode's search in one compiled call (`paper_numba`) against the NumPy reference
(`search.paper_search(..., compiled=False)`: `tracking.track_segment` per segment, (65)
through `StateSpace.extend(..., compiled=False)`), and the compiled pieces it is built from
against the ones they replace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, scenario_spaces
from wambat.planning import cells_numba, paper_numba, tracking_numba
from wambat.planning.search import paper_search


def _spaces(arm, scenario, samples):
    """Around the batting line (t* ± 20 ms): runs of several lengths."""
    return scenario_spaces(arm, scenario, dts=(-0.02, 0.0, 0.02), contact_samples=samples,
                           omega2_samples=samples, mode="paper")


@pytest.fixture(scope="module", params=[(s, n) for s in SCENARIOS for n in (50, 16)],
                ids=lambda p: f"{p[0][0]}-{p[1]}")
def spaces(request, arm):
    scenario, samples = request.param
    return _spaces(arm, scenario, samples)


def test_one_call_finds_the_references_intervals_area_and_choice(spaces):
    """Every segment's run (poses, η_a, η_b), the first intervals' cells, the reason counts,
    the area and the choice (65) equal the NumPy reference's."""
    assert spaces
    chosen = 0
    for space in spaces:
        ref, jit = paper_search(space, compiled=False), paper_search(space)
        assert len(ref.runs) == len(jit.runs)
        for a, b in zip(ref.runs, jit.runs, strict=True):
            assert np.array_equal(a.poses, b.poses)
            assert np.allclose(a.eta_a, b.eta_a, rtol=0, atol=1e-9)
            assert np.allclose(a.eta_b, b.eta_b, rtol=0, atol=1e-9)
        assert np.array_equal(ref.cells_pose, jit.cells_pose)
        assert np.allclose(ref.cells_omega2, jit.cells_omega2, rtol=0, atol=1e-12)
        assert np.array_equal(ref.cells_found, jit.cells_found)
        f = ref.cells_found
        assert np.allclose(ref.cells_omega1[f], jit.cells_omega1[f], rtol=0, atol=1e-9)
        assert np.all(np.isnan(jit.cells_omega1[~f]))
        assert ref.reason_counts == jit.reason_counts
        assert jit.area == pytest.approx(ref.area, rel=1e-12, abs=1e-15)
        assert (ref.choice is None) == (jit.choice is None)
        if ref.choice is not None:
            chosen += 1
            assert ref.choice.pose == jit.choice.pose
            assert ref.choice.omega2 == pytest.approx(jit.choice.omega2, abs=1e-9)
            assert ref.choice.omega1 == pytest.approx(jit.choice.omega1, abs=1e-7)
    assert chosen >= 1


def _random_cells(space, count, rng):
    """Cells (pose, ω2): half around the tracked runs' [η_a, η_b] (feasible and not), half
    anywhere near each pose's reachable ω2."""
    w2lo, w2hi = space.omega2_range()
    lo, hi = space.limits[1].velocity
    pose = rng.integers(0, space.poses.count, count)
    w2 = np.where(np.isfinite(w2lo[pose]), rng.uniform(np.nan_to_num(w2lo[pose]) - 0.3,
                                                       np.nan_to_num(w2hi[pose]) + 0.3),
                  rng.uniform(lo, hi, count))
    runs = paper_search(space).runs
    if runs:
        poses = np.concatenate([r.poses for r in runs])
        a = np.concatenate([r.eta_a for r in runs])
        b = np.concatenate([r.eta_b for r in runs])
        k = rng.integers(0, poses.size, count // 2)
        pose[: k.size] = poses[k]
        w2[: k.size] = rng.uniform(a[k] - 0.2, b[k] + 0.2)
    return pose, w2


def test_hinted_cell_test_gives_the_cells_answer(spaces):
    """`tracking_numba.cell_test` against `cells_numba.cell` on random cells near and inside
    the reachable ω2: the same reason with any hint (random, the cell's own root, NaN), and
    without a hint the same ω1 bit for bit."""
    rng = np.random.default_rng(7)
    found = 0
    for space in spaces:
        C = tracking_numba.flat_tables(space, space.coarse_table())
        pose, w2 = _random_cells(space, 400, rng)
        for p, x in zip(pose.tolist(), w2.tolist(), strict=True):
            reason, w1 = cells_numba.cell(*C[:16], p, x)
            r0, h0 = tracking_numba.cell_test(C, p, x, math.nan)
            assert (r0, np.isnan(h0)) == (reason, np.isnan(w1))
            assert r0 != 0 or h0 == w1
            for hint in (rng.uniform(-6.0, 6.0), w1, w1 + 0.05):
                assert tracking_numba.cell_test(C, p, x, hint)[0] == reason
            found += reason == 0
    assert found >= 10


def _point(C, p, w1, w2):
    """`tracking_numba._point` with the arguments `cell_test` unpacks from C."""
    return tracking_numba._point(C[0], C[1], C[2], C[5], (C[6], C[7]), C[8], C[9], C[10],
                                 C[11], C[12], C[13], C[14], (C[16], C[17]), C[18], p, w1, w2)


def test_the_sight_shortcut_returns_the_tables_value(spaces):
    """`_point` with the cross-product test below the line of sight against the same point
    with the test switched off (`_residual_at` for every point): equal values (−∞, NaN and
    finite alike) on states over the whole ω1 × ω2 box, many below the line of sight."""
    rng = np.random.default_rng(11)
    shortcut = 0
    for space in spaces:
        C = tracking_numba.flat_tables(space, space.coarse_table())
        assert C[18]
        off = C[:18] + (False,) + C[19:]
        (lo1, hi1), (lo2, hi2) = space.limits[0].velocity, space.limits[1].velocity
        for _ in range(1500):
            p = int(rng.integers(space.poses.count))
            w1, w2 = rng.uniform(lo1, hi1), rng.uniform(lo2, hi2)
            a, b = _point(C, p, w1, w2), _point(off, p, w1, w2)
            assert (a == b) or (np.isnan(a) and np.isnan(b))
            shortcut += a == -math.inf
    assert shortcut >= 100


def _coarse_grid(space):
    """The coarse pass's packed inputs and its 5 × 5 ω grid, materialized per pose: (P, unit,
    obj, g1, g2, poses m, om (m·25, 2) in pose-major, ω1-major order)."""
    P, _, _, _, _, unit, obj = space._packed
    g1 = np.linspace(*space.limits[0].velocity, 5)
    g2 = np.linspace(*space.limits[1].velocity, 5)
    W1, W2 = np.meshgrid(g1, g2, indexing="ij")
    m = space.poses.count
    return P, unit, obj, g1, g2, m, np.tile(np.stack([W1.ravel(), W2.ravel()], -1), (m, 1))


def test_coarse_ranges_equal_point_ranges_on_the_built_grid(spaces):
    """`paper_numba.coarse_ranges` (the grid looped over) against `cells_numba.point_ranges`
    on the materialized pose × ω1 × ω2 grid the coarse table used before."""
    for space in spaces:
        P, unit, obj, g1, g2, m, om = _coarse_grid(space)
        pose = np.repeat(np.arange(m), g1.size * g2.size)
        assert (paper_numba.coarse_ranges(P, unit, obj, g1, g2)
                == cells_numba.point_ranges(P, unit, obj, pose, om))


def test_step_one_hull_equals_omega2_range(spaces):
    """The compiled hull of joint 2's reachable set per pose against
    `StateSpace.omega2_range` (NaN where empty), and on unions with gaps and empty rows."""
    for space in spaces:
        lo, hi = np.empty(space.poses.count), np.empty(space.poses.count)
        paper_numba._hull(np.ascontiguousarray(space.reach2.lo),
                          np.ascontiguousarray(space.reach2.hi), lo, hi)
        ref = space.omega2_range()
        assert np.array_equal(lo, ref[0], equal_nan=True)
        assert np.array_equal(hi, ref[1], equal_nan=True)
    from wambat.trajectory import IntervalUnion

    u = IntervalUnion.from_arrays(np.array([[0.0, 2.0], [np.nan, np.nan], [1.0, 3.0]]),
                                  np.array([[1.0, 3.0], [np.nan, np.nan], [0.5, 4.0]]))
    lo, hi = np.empty(3), np.empty(3)
    paper_numba._hull(np.ascontiguousarray(u.lo), np.ascontiguousarray(u.hi), lo, hi)
    ref = u.bounds()
    assert np.array_equal(lo, ref[0], equal_nan=True)
    assert np.array_equal(hi, ref[1], equal_nan=True)


def test_coarse_ranges_skip_no_launch_angle_that_raises_the_top(spaces):
    """The coarse pass solves a point's launch angle only when it can raise the top: its
    (spin min, spin max, top, count) equal the plain NumPy ranges of every valid point's
    atan2 over the grid (the impulse table's NumPy lookup, `StateSpace.impact_lookup`)."""
    for space in spaces:
        P, unit, obj, g1, g2, m, om = _coarse_grid(space)
        hit = space.impact_lookup(np.repeat(np.arange(m), g1.size * g2.size), om, space.impulses)
        ok = hit.valid & np.all(np.isfinite(hit.v), axis=-1)
        lo, hi, top, count = paper_numba.coarse_ranges(P, unit, obj, g1, g2)
        assert count == int(ok.sum()) > 0
        assert lo == pytest.approx(float(hit.omega[ok].min()), abs=1e-9)
        assert hi == pytest.approx(float(hit.omega[ok].max()), abs=1e-9)
        assert top == pytest.approx(float(np.max(np.arctan2(hit.v[ok, 1], hit.v[ok, 0]))),
                                    abs=1e-9)
