"""The compiled IK scan (`poses_numba`) against its NumPy reference `ik.solve`."""

from __future__ import annotations

import numpy as np

from wambat.config import load_object
from wambat.model.arm.ik import solve
from wambat.planning import poses_numba
from wambat.planning.boundary import boundary_of, contact_samples
from wambat.planning.poses import feasible_angles, feasible_poses, joint_ranges


def test_compiled_candidates_equal_the_numpy_ik_on_random_contacts(arm):
    """Poses, offsets and the (44)/(49) flags of all four candidates, 4000 random contacts
    around the arm (both range choices)."""
    rng = np.random.default_rng(42)
    c = rng.uniform([-0.6, -0.6], [1.0, 1.0], (4000, 2))
    angle = rng.uniform(-np.pi, np.pi, 4000)
    for limits in ("wam", "paper"):
        ranges = joint_ranges(arm, limits)
        ik = solve(arm.planar, c, angle, side=None, ranges=ranges, offset=arm.face_offset)
        phi, a, valid = poses_numba.ik_candidates(arm.planar, c, angle, ranges,
                                                  arm.face_offset)
        assert valid.sum() > 200
        assert np.array_equal(valid, ik.valid)
        assert np.allclose(phi, ik.phi, atol=1e-12, rtol=0, equal_nan=True)
        assert np.allclose(a, ik.a, atol=1e-12, rtol=0, equal_nan=True)


def test_compiled_feasible_poses_equal_the_reference_for_each_object(arm):
    """The same poses and segments through either path, for the three objects."""
    ranges = joint_ranges(arm)
    for name, theta in (("pingpong", 0.0), ("dumbbell", 0.4), ("square", -0.7)):
        obj = load_object(name)
        b = boundary_of(obj.shape, obj.geometry)
        cs = contact_samples(b, obj.geometry, 720, np.array([0.32, 0.42]), theta=theta)
        fast, ref = feasible_poses(arm, cs, ranges), feasible_poses(arm, cs, ranges,
                                                                    compiled=False)
        assert fast.count == ref.count > 0
        for field in ("s", "phi", "a", "c", "n", "r_o"):
            assert np.allclose(getattr(fast, field), getattr(ref, field), atol=1e-12, rtol=0)
        assert np.array_equal(fast.side, ref.side) and np.array_equal(fast.branch, ref.branch)
        assert [list(s) for s in fast.segments] == [list(s) for s in ref.segments]
        assert np.array_equal(feasible_angles(arm, cs, ranges), np.unique(ref.s))


def test_pose_arrays_equal_the_candidates_selected_and_indexed_bit_for_bit(arm):
    """`pose_arrays` (the compiled `feasible_poses`: candidates, selection and gathering in
    one pass) equals `ik_candidates` + `select_poses` + NumPy's indexing bit for bit (values
    and dtypes) and gives the same segments, on 60 contact windows of each object (the
    planner's for random centres and rotations, and random ones)."""
    from wambat.planning.poses import BRANCH_SIGNS, SIDES, scan_window

    rng = np.random.default_rng(9)
    ranges = joint_ranges(arm)
    poses_seen = 0
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        b = boundary_of(obj.shape, obj.geometry)
        for _ in range(60):
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            theta = float(rng.uniform(-10.0, 10.0))
            window = scan_window(arm, b, obj.geometry, 720, centre, theta, ranges)
            if window is None or rng.random() < 0.2:     # a window with no pose, too
                window = (float(rng.uniform(0.0, 6.3)), float(rng.uniform(0.05, 1.5)))
            cs = contact_samples(b, obj.geometry, 50, centre, theta, window=window)
            angle = np.arctan2(cs.n[:, 1], cs.n[:, 0])
            front = cs.n[:, 0] > 0.0
            phi, a, valid = poses_numba.ik_candidates(arm.planar, cs.c, angle, ranges,
                                                      arm.face_offset, mask=front)
            rows, cols, segments = poses_numba.select_poses(valid & front[:, None])
            ref = (cs.angle[rows], phi[rows, cols], SIDES[cols], BRANCH_SIGNS[cols],
                   a[rows, cols], cs.c[rows], cs.n[rows], cs.r_o[rows])
            fast, fast_segments = poses_numba.pose_arrays(arm.planar, cs.angle, cs.c, cs.n,
                                                          cs.r_o, angle, ranges,
                                                          arm.face_offset)
            for x, y in zip(fast, ref, strict=True):
                assert x.dtype == y.dtype and x.shape == y.shape
                assert x.tobytes() == y.tobytes()
            assert [s.tolist() for s in fast_segments] == [s.tolist() for s in segments]
            poses_seen += rows.size
    assert poses_seen > 1000


def test_masked_contacts_have_no_candidate_and_the_others_are_unchanged(arm):
    rng = np.random.default_rng(3)
    c = rng.uniform([-0.6, -0.6], [1.0, 1.0], (2000, 2))
    angle = rng.uniform(-np.pi, np.pi, 2000)
    mask = rng.random(2000) < 0.5
    ranges = joint_ranges(arm)
    full = poses_numba.ik_candidates(arm.planar, c, angle, ranges, arm.face_offset)
    part = poses_numba.ik_candidates(arm.planar, c, angle, ranges, arm.face_offset, mask=mask)
    assert not part[2][~mask].any() and np.all(np.isnan(part[0][~mask]))
    for a, b in zip(full, part, strict=True):
        assert np.array_equal(a[mask], b[mask], equal_nan=True)


def test_fused_scan_gives_the_reference_feasible_angles(arm):
    """The planner's 720-normal scan in one compiled call (`scan_angles`: contact samples by
    the support's closed forms + the IK) finds the same feasible normal angles as
    `contact_samples` + the NumPy IK, for the three objects at 150 random centres and
    rotations each."""
    from wambat.planning.poses import scan_angles

    rng = np.random.default_rng(3)
    ranges = joint_ranges(arm)
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        b = boundary_of(obj.shape, obj.geometry)
        found = 0
        for _ in range(150):
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            theta = float(rng.uniform(-10.0, 10.0))
            fast = scan_angles(arm, b, obj.geometry, 720, centre, theta, ranges)
            ref = scan_angles(arm, b, obj.geometry, 720, centre, theta, ranges, compiled=False)
            assert np.array_equal(fast, ref), (name, centre, theta)
            found += fast.size
        assert found > 0


def test_scan_window_equals_the_reference_window(arm):
    """`scan_window` (the flags outside the feasible stretch only) gives the window of the
    reference scan (`feasible_window` of the NumPy IK's feasible angles) to the bit, or None
    with it, for the three objects at 100 random centres and rotations and 720 normals, and
    at 8-30 normals (where the gap footnote 7 leaves can be less than half: every flag); the
    path that computes every flag, forced, gives the same windows."""
    from wambat.planning import poses_numba
    from wambat.planning.poses import scan_window

    rng = np.random.default_rng(5)
    ranges = joint_ranges(arm)
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        b = boundary_of(obj.shape, obj.geometry)
        windows = 0
        for i in range(160):
            count = 720 if i < 100 else int(rng.integers(8, 31))
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            theta = float(rng.uniform(-10.0, 10.0))
            fast = scan_window(arm, b, obj.geometry, count, centre, theta, ranges)
            ref = scan_window(arm, b, obj.geometry, count, centre, theta, ranges,
                              compiled=False)
            assert fast == ref, (name, count, centre, theta)
            every = poses_numba.scan_window(obj.shape, obj.geometry, count, centre, theta,
                                            arm.planar, ranges, arm.face_offset, outside=False)
            assert every == ref, (name, count, centre, theta)
            windows += fast is not None
        assert 20 < windows < 160


def test_the_scan_certificate_never_rejects_a_feasible_sample(arm):
    """`_rejects` (the scan's trig-free test that a sample has no pose) changes no flag:
    the scan with and without it finds the same feasible angles for the three objects at
    300 random centres and rotations each, 720 normals (about 300 000 samples posed); on
    6000 single contacts (their polar angle given up to a multiple of 2π) it rejects none
    that has a pose, and most of those that have none."""
    from wambat.model.arm.ik import ARCCOS_SLACK
    from wambat.model.arm.planar import ON_BAT_SLACK

    rng = np.random.default_rng(11)
    ranges = joint_ranges(arm)
    m = arm.planar
    rejected = infeasible = 0
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        kind, r, d = poses_numba._support_constants(obj.shape, obj.geometry)
        for _ in range(300):
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            theta = float(rng.uniform(-10.0, 10.0))
            args = (obj.shape, obj.geometry, 720, centre, theta, m, ranges, arm.face_offset)
            fast = poses_numba.scan_feasible_angles(*args)
            exact = poses_numba.scan_feasible_angles(*args, certify=False)
            assert np.array_equal(fast, exact), (name, centre, theta)
        for _ in range(2000):       # the certificate alone, on single samples
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            a = float(rng.uniform(-0.5 * np.pi, 0.5 * np.pi))
            nx, ny = np.cos(a), np.sin(a)
            cx, cy = centre - r * np.array([nx, ny])
            ang = float(np.arctan2(ny, nx))
            ok = poses_numba._any_pose(cx, cy, ang, m.l1, m.l2, m.phi_b, m.l_b,
                                       arm.face_offset, *ranges[0], *ranges[1])
            no = poses_numba._rejects(cx, cy, nx, ny, ang + 2 * np.pi * rng.integers(-3, 4),
                                      m.l1, m.l2, m.phi_b, np.sin(m.phi_b), np.cos(m.phi_b),
                                      m.l_b, arm.face_offset, *ranges[0], *ranges[1])
            assert not (ok and no), (name, centre, a)
            infeasible += not ok
            rejected += no
    assert ARCCOS_SLACK < poses_numba.CERT_ARG and ON_BAT_SLACK < poses_numba.CERT_OFFSET
    assert rejected > 0.8 * infeasible


def _reference_selection(keep):
    """`poses.feasible_poses`' NumPy order (column-major) and segments (`poses._runs`)."""
    from wambat.planning.poses import _runs

    index = np.full(keep.shape, -1)
    rows, cols = np.nonzero(keep)
    order = np.lexsort((rows, cols))
    rows, cols = rows[order], cols[order]
    index[rows, cols] = np.arange(rows.shape[0])
    segments = [index[run, k] for k in range(keep.shape[1]) for run in _runs(keep[:, k])]
    return rows, cols, segments


def test_compiled_selection_equals_the_numpy_order_and_segments():
    """`select_poses` gives the kept candidates in the same column-major order and the same
    circular runs as the NumPy selection, on 600 random masks (runs that wrap around the
    circle, whole columns kept, empty columns, single rows)."""
    rng = np.random.default_rng(42)
    shapes = 0
    for i in range(600):
        n = int(rng.integers(1, 60))
        keep = rng.random((n, 4)) < rng.uniform(0.0, 1.0, 4)
        if i % 5 == 0:
            keep[:, int(rng.integers(4))] = True          # a column kept entirely
        if i % 7 == 0:
            keep[:, int(rng.integers(4))] = False         # a column without poses
        rows, cols, segments = poses_numba.select_poses(keep)
        ref_rows, ref_cols, ref_segments = _reference_selection(keep)
        assert np.array_equal(rows, ref_rows) and np.array_equal(cols, ref_cols)
        assert [s.tolist() for s in segments] == [s.tolist() for s in ref_segments]
        shapes += int(keep[0].any() and keep[-1].any())
    assert shapes > 50      # many masks have runs across the circle's seam
