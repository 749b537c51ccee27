"""The simulated arm: true dynamics against the closed forms, tracking, saturation, impulses."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.model.arm.drives import DRIVE_ARMATURE, DRIVE_VISCOUS_FRICTION
from wambat.sim.arm import (
    ArmTruth,
    JointReference,
    SimulatedArm,
)


def test_aba_with_armature_and_friction_matches_closed_form(arm):
    """Pinocchio's ABA on the true model = M⁻¹(τ − bω − Cω − N) with M + diag(armature)."""
    sim = SimulatedArm(arm)
    rng = np.random.default_rng(42)
    for _ in range(20):
        phi = rng.uniform([-0.3, -0.5], [3.0, 2.5])
        w, tau = rng.normal(0, 2, 2), rng.normal(0, 5, 2)
        M = arm.mass_matrix(phi) + np.diag(DRIVE_ARMATURE)
        rhs = (tau - np.asarray(DRIVE_VISCOUS_FRICTION) * w - arm.coriolis(phi, w)
               - arm.gravity_torque(phi))
        np.testing.assert_allclose(sim.acceleration(phi, w, tau), np.linalg.solve(M, rhs),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(sim.mass_matrix(phi), M, rtol=1e-12, atol=1e-12)


def test_scaled_bodies_change_the_mass_matrix(arm):
    """Masses and inertias × (1 + u) reach M: J2's body scaled by 1.05 raises M[1, 1]."""
    phi = np.array([0.5, 1.0])
    base = SimulatedArm(arm, ArmTruth(armature=(0.0, 0.0))).mass_matrix(phi)
    heavy = SimulatedArm(arm, ArmTruth(mass_scale=(1.0, 1.05), inertia_scale=(1.0, 1.05),
                                       armature=(0.0, 0.0))).mass_matrix(phi)
    np.testing.assert_allclose(heavy[1, 1], 1.05 * base[1, 1], rtol=1e-12)


def test_holds_still_and_tracks_a_swing(arm):
    """At rest the feed-forward holds the pose; a smooth swing is tracked within a few mrad."""
    sim = SimulatedArm(arm, ArmTruth(mass_scale=(1.05, 0.95), inertia_scale=(0.95, 1.05),
                                     viscous_friction=(0.9, 0.2)))
    for _ in range(100):
        st = sim.step(JointReference(np.array([0.0, 1.6])))
    assert np.max(np.abs(st.angle - [0.0, 1.6])) < 2e-3
    errs = []
    t0 = sim.t
    for _ in range(400):
        s = sim.t - t0 + 0.002
        bump = 1.0 - np.cos(2.0 * s)  # smooth start: zero velocity at s = 0
        ref = JointReference(np.array([0.3 * bump, 1.6 + 0.5 * bump]),
                             np.array([0.6, 1.0]) * np.sin(2.0 * s),
                             np.array([1.2, 2.0]) * np.cos(2.0 * s))
        errs.append(sim.step(ref).tracking_error)
    assert np.max(np.abs(errs)) < 5e-3


def test_torque_saturates_at_limits(arm):
    """A far reference commands more than the limits: the applied torque is clipped."""
    sim = SimulatedArm(arm)
    st = sim.step(JointReference(np.array([2.0, -0.5])))
    lim = np.array([j.torque[1] for j in arm.limits])
    assert np.all(st.saturated)
    np.testing.assert_allclose(np.abs(st.torque), lim)


def test_impulse_jump_conserves_momentum(arm):
    """eq. (56): M Δω = −Jᵀ I, so the arm's generalized momentum changes by −Jᵀ I."""
    sim = SimulatedArm(arm, angle=(0.3, 1.2), velocity=(0.5, 2.0))
    J = arm.contact_jacobian(sim.angle, -0.1, 1)
    impulse = np.array([0.01, -0.02])
    before = sim.mass_matrix() @ sim.velocity
    sim.apply_impulse(J, impulse)
    np.testing.assert_allclose(sim.mass_matrix() @ sim.velocity - before, -J.T @ impulse,
                               atol=1e-12)


def test_bad_truth_is_rejected():
    with pytest.raises(InputError, match="mass_scale"):
        ArmTruth(mass_scale=(1.0, -0.1))


def test_within_tick_states_and_jumps(arm):
    """Re-integration inside a tick: at its end it equals the step; a jump at t_c changes ω by
    Δω there and the rest of the tick follows the same dynamics."""
    sim = SimulatedArm(arm, angle=(0.3, 1.2), velocity=(0.5, 2.0))
    ref = JointReference(np.array([0.31, 1.21]), np.array([0.5, 2.0]))
    end = sim.step(ref)
    phi_end, w_end = sim.state_within_tick(sim.t)
    np.testing.assert_allclose(phi_end, end.angle, atol=1e-12)
    np.testing.assert_allclose(w_end, end.velocity, atol=1e-12)
    t_c = sim.t - 0.0007
    phi_c, w_c = sim.state_within_tick(t_c)
    d = np.array([-0.4, 1.5])
    sim.jump_within_tick(t_c, d)
    other = SimulatedArm(arm, angle=phi_c, velocity=w_c + d)
    phi_ref, w_ref = other._integrate(phi_c, w_c + d, end.torque, 0.0007)
    np.testing.assert_allclose(sim.angle, phi_ref, atol=1e-12)
    np.testing.assert_allclose(sim.velocity, w_ref, atol=1e-12)
    with pytest.raises(InputError, match="outside the last tick"):
        sim.state_within_tick(sim.t + 0.01)


def test_feedforward_is_the_closed_form_plus_the_drives_armature_once(arm):
    """τ_ff = τ(φ, ω, α) of the URDF's planar closed form + armature × α + b₀ ω: Pinocchio's
    rnea already adds the model's armature, so the drives' inertia is counted once (it was
    added a second time: 0.26 N m too much on J1 at α = 2 rad/s²); the drives' nominal viscous
    friction b₀ is fed forward."""
    sim = SimulatedArm(arm)
    rng = np.random.default_rng(5)
    for _ in range(20):
        phi = rng.uniform(-1, 1, 2) + [0.3, 1.5]
        omega, alpha = rng.normal(0, 2, 2), rng.normal(0, 20, 2)
        tau = sim.feedforward(JointReference(phi, omega, alpha))
        expected = (arm.inverse_dynamics(phi, omega, alpha) + np.asarray(DRIVE_ARMATURE) * alpha
                    + np.asarray(DRIVE_VISCOUS_FRICTION) * omega)
        np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)
