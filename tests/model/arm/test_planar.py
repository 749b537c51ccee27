"""Closed forms of wambat.model.arm.planar against Pinocchio and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.model.arm import planar as K

N = 10_000  # random configurations for the placement check



@pytest.fixture(scope="module")
def samples(arm):
    rng = np.random.default_rng(42)
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    phi = np.stack([rng.uniform(lo1, hi1, N), rng.uniform(lo2, hi2, N)], -1)
    a = rng.uniform(-0.3, 0.3, N)
    side = rng.choice([-1, 1], N)
    omega = rng.uniform(-5, 5, (N, 2))
    alpha = rng.uniform(-60, 60, (N, 2))
    return phi, a, side, omega, alpha


def test_contact_point_equals_pinocchio_placement_over_1e4_configurations(arm, samples):
    """eq. (42) vs Pinocchio's bat_mount placement of the point at offset a: < 1e-9 m."""
    phi, a, side, _, _ = samples
    closed, ref = arm.contact_point(phi, a, side), arm.reference.contact_point(phi, a, side)
    err = np.linalg.norm(closed - ref, axis=-1)
    assert err.max() < 1e-9


def test_face_points_equal_pinocchio_over_random_configurations(arm, samples):
    """The point on the face (offset h/2 along n̂) also agrees with Pinocchio to 1e-9 m."""
    phi, a, side, _, _ = (s[:2000] for s in samples)
    h2 = arm.face_offset
    err = arm.contact_point(phi, a, side, h2) - arm.reference.contact_point(phi, a, side, h2)
    assert np.abs(err).max() < 1e-9


def test_normal_and_tangent_are_eq_41(arm):
    """n̂ = ±(sin, -cos)(φ1+φ2+φ_b), t̂ = n̂ turned by -π/2; polar angle of n̂ is (40)."""
    phi = np.array([[0.3, 1.2], [-0.1563, 1.9659]])
    psi = phi.sum(-1) + arm.phi_b
    for side in (1, -1):
        n, t = arm.normal(phi, side), arm.tangent(phi, side)
        assert np.allclose(n, side * np.stack([np.sin(psi), -np.cos(psi)], -1), atol=1e-15)
        assert np.allclose(t, np.stack([n[:, 1], -n[:, 0]], -1), atol=1e-15)
        polar = np.arctan2(n[:, 1], n[:, 0])
        assert np.allclose(np.cos(polar - (psi - side * np.pi / 2)), 1.0, atol=1e-14)  # eq. (40)


def test_jacobian_equals_pinocchio_frame_jacobian_and_finite_differences(arm, samples):
    """∂c/∂φ: closed form vs Pinocchio (1e-12) and central differences (1e-7)."""
    phi, a, side, _, _ = (s[:500] for s in samples)
    for off in (0.0, arm.face_offset):
        J = arm.contact_jacobian(phi, a, side, off)
        assert np.abs(J - arm.reference.contact_jacobian(phi, a, side, off)).max() < 1e-12
        h = 1e-6
        for k in range(2):
            e = np.zeros(2)
            e[k] = h
            fd = arm.contact_point(phi + e, a, side, off) - arm.contact_point(phi - e, a, side, off)
            assert np.abs(J[..., k] - fd / (2 * h)).max() < 1e-7


def test_contact_velocity_is_eq_52_and_pinocchio_frame_velocity(arm, samples):
    """u_b of (52) = Pinocchio's velocity of the bat point (1e-12) = J ω."""
    phi, a, side, omega, _ = (s[:500] for s in samples)
    u = arm.contact_velocity(phi, omega, a, side)
    assert np.abs(u - arm.reference.contact_velocity(phi, omega, a, side)).max() < 1e-12
    l1h, l2h = K.link_directions(phi)
    n = arm.normal(phi, side)
    w1, w12 = omega[:, :1], omega.sum(-1, keepdims=True)
    eq52 = arm.l1 * K.perp(l1h) * w1 + (arm.l2 * K.perp(l2h) + a[:, None] * n) * w12
    assert np.abs(u - eq52).max() < 1e-12


def test_normal_batting_velocity_is_eq_54(arm, samples):
    """n̂ᵀu_b = ∓ l1 cos(φ2+φ_b) ω1 + (a ∓ l2 cos φ_b)(ω1 + ω2)."""
    phi, a, side, omega, _ = (s[:500] for s in samples)
    un = np.sum(arm.normal(phi, side) * arm.contact_velocity(phi, omega, a, side), -1)
    eq54 = (-side * arm.l1 * np.cos(phi[:, 1] + arm.phi_b) * omega[:, 0]
            + (a - side * arm.l2 * np.cos(arm.phi_b)) * omega.sum(-1))
    assert np.abs(un - eq54).max() < 1e-12


def test_mass_matrix_is_spd_on_a_dense_grid_and_equals_crba(arm):
    """M(φ) symmetric positive definite on a 200 x 200 grid over Φ1 x Φ2; = crba to 1e-12."""
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    g1, g2 = np.meshgrid(np.linspace(lo1, hi1, 200), np.linspace(lo2, hi2, 200))
    phi = np.stack([g1, g2], -1)
    M = arm.mass_matrix(phi)
    assert np.array_equal(M, np.swapaxes(M, -1, -2))
    assert np.linalg.eigvalsh(M).min() > 1e-3
    sub = phi[::20, ::20].reshape(-1, 2)
    assert np.abs(arm.mass_matrix(sub) - arm.reference.mass_matrix(sub)).max() < 1e-12


def test_mass_matrix_depends_on_phi2_only(arm):
    """M is invariant under φ1 (the arm turns about a fixed axis)."""
    rng = np.random.default_rng(42)
    phi = rng.uniform(-3, 3, (100, 2))
    shifted = phi + np.array([1.234, 0.0])
    assert np.abs(arm.mass_matrix(phi) - arm.mass_matrix(shifted)).max() < 1e-15


def test_inverse_dynamics_equals_rnea_with_gravity(arm, samples):
    """τ = M α + C ω + N vs RNEA (1e-10 N m); gravity vs computeGeneralizedGravity."""
    phi, _, _, omega, alpha = (s[:1000] for s in samples)
    tau = arm.inverse_dynamics(phi, omega, alpha)
    assert np.abs(tau - arm.reference.inverse_dynamics(phi, omega, alpha)).max() < 1e-10
    assert np.abs(arm.gravity_torque(phi) - arm.reference.gravity_torque(phi)).max() < 1e-11


def test_gravity_pulls_down_in_the_plane(arm):
    """Stretched horizontally to the right (φ = 0), holding the arm takes a positive (ccw)
    torque g Σ m_i x_i: gravity acts along -y of Π."""
    p = arm.planar
    tau = arm.gravity_torque(np.array([0.0, 0.0]))
    x1 = p.r1 * np.cos(p.beta1)
    x2 = p.l1 + p.r2 * np.cos(p.beta2)
    assert tau[0] == pytest.approx(p.gravity * (p.m1 * x1 + p.m2 * x2), rel=1e-12)
    assert tau[0] > 10.0
    assert tau[1] == pytest.approx(p.gravity * p.m2 * p.r2 * np.cos(p.beta2), rel=1e-12)


def test_forward_dynamics_inverts_inverse_dynamics_and_equals_aba(arm, samples):
    phi, _, _, omega, alpha = (s[:1000] for s in samples)
    tau = arm.inverse_dynamics(phi, omega, alpha)
    assert np.abs(arm.forward_dynamics(phi, omega, tau) - alpha).max() < 1e-9
    assert np.abs(arm.reference.forward_dynamics(phi, omega, tau) - alpha).max() < 1e-9


def test_coriolis_does_no_work_with_mdot(arm):
    """ωᵀ(Ṁ - 2C)ω = 0 (skew-symmetry): Ṁ by finite differences along ω."""
    rng = np.random.default_rng(42)
    phi, omega = rng.uniform(-3, 3, (200, 2)), rng.uniform(-5, 5, (200, 2))
    h = 1e-6
    mdot = (arm.mass_matrix(phi + h * omega) - arm.mass_matrix(phi - h * omega)) / (2 * h)
    power = np.einsum("ni,nij,nj->n", omega, mdot, omega) - 2 * np.sum(
        omega * arm.coriolis(phi, omega), -1)
    assert np.abs(power).max() < 1e-6


def test_contact_offset_and_on_bat_are_eq_44(arm):
    """a is recovered from c; (44): front side needs -a in (0, l_b], back side a in (0, l_b]."""
    phi = np.array([0.3, 1.1])
    a = np.array([-0.3, -0.21, -0.1, 0.0, 0.1, 0.21, 0.3])
    for side in (1, -1):
        c = arm.contact_point(phi, a, side)
        assert np.allclose(arm.contact_offset(phi, c, side), a, atol=1e-15)
    assert arm.on_bat(a, 1).tolist() == [False, True, True, False, False, False, False]
    assert arm.on_bat(a, -1).tolist() == [False, False, False, False, True, True, False]


def test_bad_side_is_refused_with_its_value(arm):
    with pytest.raises(InputError, match=r"side = 0 must be \+1 \(front\) or -1 \(back\)"):
        arm.normal(np.zeros(2), 0)


def test_bad_planar_parameters_are_refused():
    with pytest.raises(InputError, match=r"PlanarModel.l1 = -1.0 must be > 0"):
        K.PlanarModel(l1=-1.0, l2=0.4, phi_b=0.1, l_b=0.2, m1=1, r1=0.1, beta1=0, inertia1=0.1,
                      m2=1, r2=0.1, beta2=0, inertia2=0.1, gravity=9.81)


def test_non_finite_angles_are_refused_by_the_angle_map(arm):
    with pytest.raises(InputError, match=r"phi = \[nan  0\.\] must be finite"):
        arm.wam_from_planar(np.array([np.nan, 0.0]))
