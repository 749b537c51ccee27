"""Closed-form inverse kinematics (45)-(48) with the flags (44), (49): wambat.model.arm.ik."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from wambat.errors import InputError
from wambat.model.arm import planar as K
from wambat.model.arm.ik import solve


def _normal_angle(arm, phi, side):
    n = arm.normal(phi, side)
    return np.arctan2(n[..., 1], n[..., 0])


def _cases(arm, n=400, seed=42):
    """Half the contacts placed by forward kinematics (a solution exists), half at random."""
    rng = np.random.default_rng(seed)
    m = n // 2
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    phi = np.stack([rng.uniform(lo1, hi1, m), rng.uniform(lo2, hi2, m)], -1)
    side = rng.choice([-1, 1], m)
    a = -side * rng.uniform(-0.05, arm.l_b + 0.05, m)  # some just off the bat's ends
    c_fk = arm.contact_point(phi, a, side)
    ang_fk = _normal_angle(arm, phi, side)
    c_rand = rng.uniform(-1.1, 1.1, (n - m, 2))
    ang_rand = rng.uniform(-math.pi, math.pi, n - m)
    return np.concatenate([c_fk, c_rand]), np.concatenate([ang_fk, ang_rand])


def test_every_candidate_round_trips_through_forward_kinematics(arm):
    """FK of each existing candidate gives back c and n̂ to 1e-12."""
    c, ang = _cases(arm)
    sol = arm.inverse_kinematics(c, ang)
    assert sol.phi.shape == (len(c), 4, 2)
    assert sol.exists.sum() > 200
    for k in range(4):
        ok = sol.exists[:, k]
        phi, s, a = sol.phi[ok, k], int(sol.side[k]), sol.a[ok, k]
        assert np.abs(arm.contact_point(phi, a, s) - c[ok]).max() < 1e-12
        n = arm.normal(phi, s)
        assert np.abs(n - np.stack([np.cos(ang[ok]), np.sin(ang[ok])], -1)).max() < 1e-12


def test_flags_are_eqs_44_and_49_evaluated_directly(arm):
    """on_bat = (44) from the FK offset; in_range = (49) from the configured ranges."""
    c, ang = _cases(arm)
    sol = arm.inverse_kinematics(c, ang)
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    for k in range(4):
        ok = sol.exists[:, k]
        phi, s = sol.phi[ok, k], int(sol.side[k])
        u = -s * K.contact_offset(arm.planar, phi, c[ok], s)
        assert np.array_equal(sol.on_bat[ok, k], (u > 0) & (u <= arm.l_b + 1e-12))
        inside = (phi[:, 0] >= lo1) & (phi[:, 0] <= hi1) & (phi[:, 1] >= lo2) & (phi[:, 1] <= hi2)
        assert np.array_equal(sol.in_range[ok, k], inside)
        assert not sol.valid[~ok, k].any()


def test_the_generating_pose_is_among_the_valid_candidates(arm):
    """A contact placed by FK at a pose in range with a on the bat is solved by that pose."""
    rng = np.random.default_rng(3)
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    phi = np.stack([rng.uniform(lo1, hi1, 300), rng.uniform(lo2, hi2, 300)], -1)
    side = rng.choice([-1, 1], 300)
    a = -side * rng.uniform(1e-3, arm.l_b, 300)
    sol = arm.inverse_kinematics(arm.contact_point(phi, a, side), _normal_angle(arm, phi, side))
    match = (np.abs(sol.phi - phi[:, None, :]).max(-1) < 1e-12) & (sol.side == side[:, None])
    assert np.all((match & sol.valid).any(-1))


def _dense_valid_poses(arm, c, ang, side, n_grid=20000):
    """Feasible poses by a dense search over φ1 using forward kinematics only.

    The normal fixes φ1 + φ2 (eq. 40); the remaining condition is that c lies on the bat's
    line: r(φ1) = n̂ᵀ(c - (l1 l̂1 + l2 l̂2)) = 0. Roots from sign changes, refined by brentq.
    """
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)

    def pose(phi1):
        phi2 = ang + side * math.pi / 2 - phi1 - arm.phi_b
        phi2 = lo2 + np.mod(phi2 - lo2, 2 * math.pi)
        return np.stack(np.broadcast_arrays(phi1, phi2), -1)

    def residual(phi1):
        p = pose(phi1)
        return np.sum(arm.normal(p, side) * (c - arm.link2_end(p)), -1)

    grid = np.linspace(lo1, hi1, n_grid)
    r = residual(grid)
    found = []
    for i in np.nonzero(np.sign(r[:-1]) != np.sign(r[1:]))[0]:
        root = brentq(lambda x: float(residual(np.array(x))), grid[i], grid[i + 1], xtol=1e-14)
        p = pose(np.array(root))
        in2 = lo2 <= p[1] <= hi2
        on = bool(arm.on_bat(arm.contact_offset(p, c, side), side))
        if in2 and on:
            found.append(p)
    return found


def test_no_valid_candidate_is_missed_against_a_dense_search(arm):
    """The closed form's valid poses = the dense search's, to 1e-8 rad, over 120 contacts."""
    c, ang = _cases(arm, n=120, seed=7)
    sol = arm.inverse_kinematics(c, ang)
    n_found = 0
    for i in range(len(c)):
        for s in (1, -1):
            dense = _dense_valid_poses(arm, c[i], ang[i], s)
            cols = np.nonzero((sol.side == s) & sol.valid[i])[0]
            closed = [sol.phi[i, k] for k in cols]
            assert len(dense) == len(closed), (i, s, dense, closed)
            for p in dense:
                assert min(np.abs(p - q).max() for q in closed) < 1e-8
            n_found += len(dense)
    assert n_found > 40


def test_single_side_gives_two_branches(arm):
    phi = np.array([0.4, 1.2])
    c = arm.contact_point(phi, 0.1, -1)
    sol = arm.inverse_kinematics(c, _normal_angle(arm, phi, -1), side=-1)
    assert sol.side.tolist() == [-1, -1] and sol.branch.tolist() == [1.0, -1.0]
    assert any(np.allclose(sol.phi[k], phi, atol=1e-12) for k in range(2) if sol.valid[k])


def test_points_on_the_face_round_trip_with_the_face_offset(arm):
    """A point on the physical face (h/2 along n̂) gives back the pose with offset=face_offset."""
    rng = np.random.default_rng(42)
    phi = np.stack([rng.uniform(0, 2, 50), rng.uniform(0, 2, 50)], -1)
    a = rng.uniform(-arm.l_b, 0, 50)
    c = arm.contact_point(phi, a, 1, offset=arm.face_offset)
    sol = arm.inverse_kinematics(c, _normal_angle(arm, phi, 1), side=1, offset=arm.face_offset)
    err = np.min(np.abs(sol.phi - phi[:, None, :]).max(-1), axis=-1)
    assert err.max() < 1e-12
    assert np.all(np.abs(sol.a - a[:, None]).min(-1) < 1e-12)


def test_unreachable_contacts_have_no_candidates(arm):
    """|c| > l1 + l2 + l_b: the arccos has no solution; phi is NaN and nothing is valid."""
    sol = arm.inverse_kinematics(np.array([2.0, 0.5]), 0.3)
    assert not sol.exists.any() and np.isnan(sol.phi).all()


def test_bad_inputs_are_refused_with_their_values(arm):
    with pytest.raises(InputError, match=r"c has shape \(3,\), expected trailing shape \(2\)"):
        solve(arm.planar, np.zeros(3), 0.0)
    with pytest.raises(InputError, match=r"side = 2 must be \+1 \(front\) or -1 \(back\)"):
        solve(arm.planar, np.zeros(2), 0.0, side=2)
    with pytest.raises(InputError, match=r"ranges\[0\] = \[1.0, 0.0\] must have min < max"):
        solve(arm.planar, np.zeros(2), 0.0, ranges=((1.0, 0.0), (0.0, 1.0)))


def test_tangent_contact_at_the_arccos_boundary_gives_one_double_solution(arm):
    """Link 1 along n̂ (φ2 = ±π/2 - φ_b): the argument of (47) is 1 up to round-off; both branches
    exist and return the generating pose. Pushed 1e-6 m further along n̂, nothing exists."""
    for s, phi1 in ((1, 0.3), (1, 2.5), (-1, 1.0), (-1, -0.2)):
        phi = np.array([phi1, s * math.pi / 2 - arm.phi_b])
        c = arm.contact_point(phi, -s * 0.1, s)
        ang = float(_normal_angle(arm, phi, s))
        sol = arm.inverse_kinematics(c, ang, side=s)
        assert sol.exists.all()
        err = np.abs(np.remainder(sol.phi - phi + math.pi, 2 * math.pi) - math.pi).max()
        assert err < 1e-7  # arccos near 1 amplifies round-off: sqrt(2 · 1e-16)
        far = c + 1e-6 * np.array([math.cos(ang), math.sin(ang)])
        assert not arm.inverse_kinematics(far, ang, side=s).exists.any()


def test_candidates_are_wrapped_into_the_ranges(arm):
    """Poses with φ1 in (π, 3.571] (beyond atan2's range) are returned as themselves, in range,
    and every candidate lies in [Φ_k min, Φ_k min + 2π)."""
    rng = np.random.default_rng(42)
    (lo1, _), (lo2, hi2) = (j.angle for j in arm.limits)
    phi = np.stack([rng.uniform(math.pi + 0.01, 3.57, 200), rng.uniform(lo2, hi2, 200)], -1)
    side = rng.choice([-1, 1], 200)
    a = -side * rng.uniform(1e-3, arm.l_b, 200)
    sol = arm.inverse_kinematics(arm.contact_point(phi, a, side), _normal_angle(arm, phi, side))
    # 1e-9: one sample lies 1.6e-4 rad from the tangent pose, where arccos amplifies round-off
    match = (np.abs(sol.phi - phi[:, None, :]).max(-1) < 1e-9) & (sol.side == side[:, None])
    assert np.all((match & sol.valid).any(-1))
    ok = sol.exists
    assert np.all((sol.phi[ok][:, 0] >= lo1) & (sol.phi[ok][:, 0] < lo1 + 2 * math.pi))
    assert np.all((sol.phi[ok][:, 1] >= lo2) & (sol.phi[ok][:, 1] < lo2 + 2 * math.pi))
