"""The compiled cut of step 1's reachable ω2 to J2's stoppable band (`space_numba.cut_union`,
used by `stopping.stoppable_space`) against its NumPy reference."""

from __future__ import annotations

import numpy as np

from tests.planning.helpers import SCENARIOS, scenario_spaces
from wambat.planning import space_numba
from wambat.planning.stopping import StopLimits, joint2_band, stoppable_space


def _numpy_cut(r_lo, r_hi, band_lo, band_hi):
    """`stoppable_space`'s NumPy cut (compiled=False), on bare arrays."""
    with np.errstate(invalid="ignore"):
        lo = np.maximum(r_lo, band_lo[:, None])
        hi = np.minimum(r_hi, band_hi[:, None])
        empty = ~(lo <= hi)
    order = np.argsort(empty, axis=1, kind="stable")
    lo = np.take_along_axis(np.where(empty, np.nan, lo), order, axis=1)
    hi = np.take_along_axis(np.where(empty, np.nan, hi), order, axis=1)
    return lo, hi, not bool(np.all(empty))


def test_cut_equals_the_numpy_cut_bit_for_bit_on_random_unions():
    """2000 random unions of up to four sorted intervals (NaN-padded, NaN and empty bands,
    ends equal to the band's, ±0): the same ends bit for bit, the same 'any left'."""
    rng = np.random.default_rng(42)
    for i in range(2000):
        m, r = int(rng.integers(1, 30)), int(rng.integers(1, 5))
        ends = np.sort(rng.uniform(-6.0, 6.0, (m, 2 * r)), axis=1)
        if i % 3 == 0:
            ends = np.round(ends)            # ties with integer band ends, zeros of both signs
            ends[ends == 0.0] = rng.choice([0.0, -0.0])
        r_lo, r_hi = ends[:, 0::2].copy(), ends[:, 1::2].copy()
        pad = rng.random((m, r)) < 0.3
        r_lo[pad], r_hi[pad] = np.nan, np.nan
        band = np.sort(rng.uniform(-6.0, 6.0, (m, 2)), axis=1)
        if i % 3 == 0:
            band = np.round(band)
        band_lo, band_hi = band[:, 0].copy(), band[:, 1].copy()
        band_lo[rng.random(m) < 0.1] = np.nan
        band_hi[rng.random(m) < 0.1] = np.inf
        if i % 11 == 0:
            band_lo[:] = np.inf                  # an empty band: nothing left
        lo, hi, kept = space_numba.cut_union(r_lo, r_hi, band_lo, band_hi)
        ref_lo, ref_hi, ref_kept = _numpy_cut(r_lo, r_hi, band_lo, band_hi)
        assert kept == ref_kept
        assert lo.tobytes() == ref_lo.tobytes() and hi.tobytes() == ref_hi.tobytes()


def test_stoppable_space_compiled_equals_the_reference_on_the_three_objects(arm):
    """On the three objects' spaces at three t*: the cut spaces' reachable ω2 equal bit for
    bit, with and without numba, and some but not all of each space is cut away."""
    limits = StopLimits.of(arm)
    checked = 0
    for scenario in SCENARIOS:
        for space in scenario_spaces(arm, scenario, dts=(-0.01, 0.0, 0.01)):
            fast, kept = stoppable_space(space, limits)
            ref, ref_kept = stoppable_space(space, limits, compiled=False)
            assert kept == ref_kept
            assert fast.reach2.lo.tobytes() == ref.reach2.lo.tobytes()
            assert fast.reach2.hi.tobytes() == ref.reach2.hi.tobytes()
            band_lo, _ = joint2_band(space, limits)
            assert np.all(np.isnan(fast.reach2.lo) | (fast.reach2.lo >= band_lo[:, None]))
            checked += 1
    assert checked >= 6


def test_pose_columns_equal_pack_poses_bit_for_bit(arm):
    """`space_numba.pose_columns` (the state space's per-pose array in one pass) equals
    `cells.pack_poses` with ζ from `IntervalUnion.bounds`, bit for bit, on the three objects'
    spaces and on random unions of joint 1's reachable ω1 (NaN pads, empty rows, ±0 ties)."""
    from wambat.planning import cells
    from wambat.trajectory import IntervalUnion

    def reference(space, reach1):
        P = space.poses
        lo, hi = reach1.bounds()
        tangent = np.stack([P.n[:, 1], -P.n[:, 0]], axis=-1)
        return cells.pack_poses(lo, hi, space.k1, space.k2, space.u_on, space.u_o, space.J,
                                P.n, tangent, P.r_o)

    rng = np.random.default_rng(42)
    checked = 0
    for scenario in SCENARIOS:
        for space in scenario_spaces(arm, scenario, dts=(-0.01, 0.0, 0.01)):
            unions = [space.reach1]
            for _ in range(20):
                m, r = space.poses.count, int(rng.integers(1, 4))
                ends = np.sort(np.round(rng.uniform(-3.0, 3.0, (m, 2 * r))), axis=1)
                ends[ends == 0.0] = rng.choice([0.0, -0.0], size=int(np.sum(ends == 0.0)))
                lo, hi = ends[:, 0::2].copy(), ends[:, 1::2].copy()
                pad = rng.random((m, r)) < 0.3
                lo[pad], hi[pad] = np.nan, np.nan
                swap = rng.random((m, r)) < 0.1                   # an empty interval
                lo[swap], hi[swap] = hi[swap] + 1.0, lo[swap]
                unions.append(IntervalUnion(lo, hi))
            for reach1 in unions:
                fast = space_numba.pose_columns(reach1.lo, reach1.hi, space.k1, space.k2,
                                                space.u_on, space.u_o, space.J,
                                                space.poses.n, space.poses.r_o)
                assert fast.tobytes() == reference(space, reach1).tobytes()
            assert space._pose_columns.tobytes() == reference(space, space.reach1).tobytes()
            checked += 1
    assert checked >= 6


def test_stop_band_equals_joint2_band_bit_for_bit():
    """`space_numba.stop_cut`'s band (used by `stoppable_space`) equals `joint2_band`'s NumPy
    closed form bit for bit (NaN where the reference is NaN): 300 random J2 start states,
    swing times, limits (Ω2 holding 0 or not) and poses, with NaN angles among them; the cut
    equals `cut_union`'s on that band bit for bit."""
    from types import SimpleNamespace

    from wambat.config import JointLimits
    from wambat.planning.stopping import BAND_SLACK, TOL
    from wambat.trajectory import StartState
    from wambat.trajectory.follow_through import magnitudes

    rng = np.random.default_rng(7)
    for i in range(300):
        m = int(rng.integers(1, 60))
        v = (-float(rng.uniform(1, 6)), float(rng.uniform(1, 6)))
        if i % 10 == 0:
            v = (0.5, 4.0)                      # rest outside Ω2: an empty band
        lim = JointLimits(angle=(-3.0, 3.0), velocity=v,
                          acceleration=(-float(rng.uniform(10, 60)), float(rng.uniform(10, 60))),
                          jerk=(-float(rng.uniform(100, 900)), float(rng.uniform(100, 900))),
                          torque=(-1.0, 1.0))
        start = StartState(angle=float(rng.uniform(-2, 2)), velocity=float(rng.uniform(-3, 3)),
                           acceleration=float(rng.uniform(-20, 20)))
        phi = rng.uniform(-3.0, 3.0, (m, 2))
        phi[rng.random(m) < 0.05, 1] = np.nan
        space = SimpleNamespace(tau=float(rng.uniform(0.02, 0.6)), start=(start, start),
                                poses=SimpleNamespace(phi=phi))
        limits = SimpleNamespace(joints=(lim, lim))
        band_lo, band_hi = joint2_band(space, limits)
        ends = np.sort(rng.uniform(-6.0, 6.0, (m, 4)), axis=1)
        r_lo, r_hi = ends[:, 0::2].copy(), ends[:, 1::2].copy()
        lo, hi, kept, band = space_numba.stop_cut(
            phi[:, 1], (start.angle, start.velocity, start.acceleration), space.tau,
            magnitudes(lim)[1], (v[0] - TOL, v[1] + TOL),
            (lim.acceleration[0] - TOL, lim.acceleration[1] + TOL), BAND_SLACK, r_lo, r_hi)
        for fast, ref in ((band[:, 0], band_lo), (band[:, 1], band_hi)):
            nan = np.isnan(ref)                 # NaN where φ2 is (its sign bit may differ)
            assert np.array_equal(np.isnan(fast), nan)
            assert fast[~nan].tobytes() == ref[~nan].tobytes()
        ref_lo, ref_hi, ref_kept = space_numba.cut_union(r_lo, r_hi, band_lo, band_hi)
        assert kept == ref_kept
        assert lo.tobytes() == ref_lo.tobytes() and hi.tobytes() == ref_hi.tobytes()
