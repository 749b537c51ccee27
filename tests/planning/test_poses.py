"""Feasible poses re-checked by forward kinematics: contact, normal, (44), (48), (49)."""

from __future__ import annotations

import numpy as np

from wambat.config import load_object
from wambat.model.arm import planar
from wambat.planning.boundary import boundary_of, contact_samples
from wambat.planning.poses import feasible_poses, joint_ranges


def test_default_ranges_are_the_papers_within_the_wam_stops(arm):
    wam, paper = arm.wam_ranges(), (arm.limits[0].angle, arm.limits[1].angle)
    ranges = joint_ranges(arm)
    for k in range(2):
        assert ranges[k] == (max(paper[k][0], wam[k][0]), min(paper[k][1], wam[k][1]))
    assert ranges[0][0] > paper[0][0] and ranges[1][1] < paper[1][1]   # the WAM is tighter
    assert joint_ranges(arm, "paper") == paper


def test_every_feasible_pose_puts_the_bat_face_on_the_contact_with_its_normal(arm):
    obj = load_object("dumbbell")
    b = boundary_of(obj.shape, obj.geometry)
    cs = contact_samples(b, obj.geometry, 2000, np.array([0.35, 0.45]), theta=0.4)
    ranges = joint_ranges(arm)
    poses = feasible_poses(arm, cs, ranges)
    assert poses.count > 10
    c = arm.contact_point(poses.phi, poses.a, poses.side, offset=arm.face_offset)
    assert np.allclose(c, poses.c, atol=1e-9)                                   # (42), (43)
    assert np.allclose(arm.normal(poses.phi, poses.side), poses.n, atol=1e-9)   # (40), (41)
    # (48): φ2 = φ ± π/2 − φ1 − φ_b, modulo 2π
    phi_n = np.arctan2(poses.n[:, 1], poses.n[:, 0])
    residual = phi_n + poses.side * np.pi / 2 - poses.phi[:, 0] - arm.phi_b - poses.phi[:, 1]
    assert np.allclose(np.angle(np.exp(1j * residual)), 0.0, atol=1e-9)
    u = -poses.side * poses.a                                                   # (44)
    assert np.all((u > 0) & (u <= arm.l_b + planar.ON_BAT_SLACK))
    for k in range(2):                                                          # (49)
        assert np.all((poses.phi[:, k] >= ranges[k][0]) & (poses.phi[:, k] <= ranges[k][1]))
    # segments partition the poses, each one side and branch at consecutive samples
    seen = np.concatenate(poses.segments)
    assert np.array_equal(np.sort(seen), np.arange(poses.count))
    for seg in poses.segments:
        assert len(set(poses.side[seg])) == 1 and len(set(poses.branch[seg])) == 1


def test_poses_missing_from_the_feasible_set_fail_a_condition(arm):
    """Completeness: a sample with no kept pose has no IK solution passing (44) and (49)."""
    obj = load_object("pingpong")
    b = boundary_of(obj.shape, obj.geometry)
    cs = contact_samples(b, obj.geometry, 360, np.array([0.3, 0.4]), theta=0.0)
    poses = feasible_poses(arm, cs, joint_ranges(arm))
    kept = set(np.round(poses.s, 12))
    ik = arm.inverse_kinematics(cs.c, np.arctan2(cs.n[:, 1], cs.n[:, 0]),
                                offset=arm.face_offset)
    for i, s in enumerate(cs.angle):
        if round(s, 12) not in kept:
            ok = ik.exists[i] & ik.on_bat[i]
            phi = ik.phi[i]
            r = joint_ranges(arm)
            inr = ((phi[:, 0] >= r[0][0]) & (phi[:, 0] <= r[0][1]) & (phi[:, 1] >= r[1][0])
                   & (phi[:, 1] <= r[1][1]))
            assert not np.any(ok & inr & (cs.n[i, 0] > 0))


def test_the_second_starting_configuration_has_its_own_ranges():
    """Configuration b (Φ2 = [−3.1, 0.9], wam_j3 locked at π): its ranges ∩ the WAM's."""
    import math
    from dataclasses import replace
    from types import MappingProxyType

    from wambat.config import load_arm as load_arm_config
    from wambat.model.arm import load_arm

    c = load_arm_config()
    cb = replace(c, configuration="b", locked=MappingProxyType({"wam_j1": 0.0, "wam_j3": math.pi}),
                 joints=(c.joints[0], replace(c.joints[1], angle=c.phi2_ranges["b"])))
    arm_b = load_arm(cb)
    r1, r2 = joint_ranges(arm_b)
    wam = arm_b.wam_ranges()
    assert r2 == (max(-3.1, wam[1][0]), min(0.9, wam[1][1])) and r2[1] == 0.9
    assert joint_ranges(arm_b, "paper")[1] == (-3.1, 0.9)
