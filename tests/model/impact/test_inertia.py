"""Inverse inertia matrices (5), (57) and the arm-inclusive W = W_o + J M^-1 J^T, eq. (56)."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.model.impact import (
    contact_velocity,
    inverse_inertia,
    inverse_inertia_arm,
    inverse_inertia_free,
    inverse_inertia_object,
    joint_velocity_jump,
    kinetic_energy,
    object_after,
    object_after_impact,
    perp,
    point_velocity,
    solve_batch,
)

RNG_SEED = 42


def _random_bodies(rng, N):
    m = 10.0 ** rng.uniform(-3, 0, N)
    sigma = m * (10.0 ** rng.uniform(-2, -0.5, N)) ** 2
    r = rng.normal(scale=0.05, size=(N, 2))
    return m, sigma, r


def _random_arm(rng, N, k=2):
    """Random SPD joint mass matrices (N, k, k) [kg m^2] and Jacobians (N, 2, k) [m]."""
    A = rng.normal(size=(N, k, k))
    M = A @ np.swapaxes(A, -1, -2) + 0.1 * np.eye(k)
    J = rng.normal(scale=0.4, size=(N, 2, k))
    return J, M


def test_object_form_is_eq57_and_spd():
    """(57): W = 1/m_o + r_perp r_perp^T / sigma_o, symmetric positive definite, batched."""
    rng = np.random.default_rng(RNG_SEED)
    m, s, r = _random_bodies(rng, 1000)
    W = inverse_inertia_object(m, s, r)
    assert W.shape == (1000, 2, 2)
    i = 17
    rp = np.array([-r[i, 1], r[i, 0]])
    np.testing.assert_allclose(W[i], np.eye(2) / m[i] + np.outer(rp, rp) / s[i], rtol=1e-14)
    np.testing.assert_array_equal(W, np.swapaxes(W, -1, -2))
    assert np.all(np.linalg.eigvalsh(W) > 0.0)
    # W applied to an impulse is the change of the contact-point velocity, eqs. (4), (6), (7)
    impulse = rng.normal(size=(1000, 2))
    v0, w0 = rng.normal(size=(1000, 2)), rng.normal(size=1000)
    v1, w1 = object_after(v0, w0, m, s, r, impulse)
    np.testing.assert_allclose(point_velocity(v1, w1, r) - point_velocity(v0, w0, r),
                               np.einsum("kij,kj->ki", W, impulse), rtol=1e-10, atol=1e-10)


def test_free_form_is_eq5_and_equals_arm_form_of_a_free_bat():
    """(5) = (57) of the object + (57) of the bat, and equals W_o + J M^-1 J^T for a free bat
    with generalized coordinates (x, y, angle): J = [1 | r_b_perp], M = diag(m_b, m_b, sigma_b)."""
    rng = np.random.default_rng(RNG_SEED)
    m_o, s_o, r_o = _random_bodies(rng, 500)
    m_b, s_b, r_b = _random_bodies(rng, 500)
    W5 = inverse_inertia_free(m_o, s_o, r_o, m_b, s_b, r_b)
    np.testing.assert_allclose(W5, inverse_inertia_object(m_o, s_o, r_o)
                               + inverse_inertia_object(m_b, s_b, r_b), rtol=1e-14)
    i = 3  # against the printed form (m_o + m_b)/(m_o m_b) 1 + ...
    ro, rb = perp(r_o[i]), perp(r_b[i])
    printed = ((m_o[i] + m_b[i]) / (m_o[i] * m_b[i]) * np.eye(2)
               + np.outer(ro, ro) / s_o[i] + np.outer(rb, rb) / s_b[i])
    np.testing.assert_allclose(W5[i], printed, rtol=1e-13)
    J = np.concatenate((np.broadcast_to(np.eye(2), (500, 2, 2)), perp(r_b)[..., None]), axis=-1)
    M = np.zeros((500, 3, 3))
    M[:, 0, 0] = M[:, 1, 1] = m_b
    M[:, 2, 2] = s_b
    np.testing.assert_allclose(inverse_inertia_arm(m_o, s_o, r_o, J, M), W5, rtol=1e-12)


def test_arm_form_tends_to_eq57_as_the_arm_mass_grows():
    """W_arm(k M) - W_o = J M^-1 J^T / k: it vanishes like 1/k as the arm's inertia grows."""
    rng = np.random.default_rng(RNG_SEED)
    m, s, r = _random_bodies(rng, 200)
    J, M = _random_arm(rng, 200)
    W_o = inverse_inertia_object(m, s, r)
    base = inverse_inertia_arm(m, s, r, J, M) - W_o
    assert np.all(np.linalg.eigvalsh(base) >= -1e-12)  # the arm only adds compliance
    for k in (10.0, 1e3, 1e6):
        diff = inverse_inertia_arm(m, s, r, J, k * M) - W_o
        np.testing.assert_allclose(diff * k, base, rtol=1e-6, atol=1e-9 * np.abs(W_o).max())
    far = inverse_inertia_arm(m, s, r, J, 1e12 * M)
    np.testing.assert_allclose(far, W_o, rtol=1e-9)


def test_joint_velocity_jump_conserves_momentum_and_energy_balance():
    """eq. (56): M dtheta_dot = -J^T I; the post-impact object and arm velocities give
    v+ = u_o+ - J theta_dot+ = v- + W I, and the object's plus the arm's kinetic energy
    change equals the relative-motion energy change (-(D_friction + D_restitution))."""
    rng = np.random.default_rng(RNG_SEED)
    N = 2000
    m, s, r = _random_bodies(rng, N)
    J, M = _random_arm(rng, N)
    W = inverse_inertia_arm(m, s, r, J, M)
    th = rng.uniform(0, 2 * np.pi, N)
    n = np.stack((np.cos(th), np.sin(th)), -1)
    v_o, w_o = rng.normal(size=(N, 2)), rng.normal(scale=10, size=N)
    theta_dot = rng.normal(size=(N, 2))
    u_b = np.einsum("kij,kj->ki", J, theta_dot)
    v = point_velocity(v_o, w_o, r) - u_b
    flip = np.einsum("ki,ki->k", v, n) > 0
    n[flip] *= -1.0  # make every row an approach along n
    mu, e = rng.uniform(0, 1.5, N), rng.uniform(0, 1, N)
    res = solve_batch(W, n, v, mu, e)
    assert res.valid.all()
    dtheta = joint_velocity_jump(J, M, res.impulse)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", M, dtheta),
                               -np.einsum("kji,kj->ki", J, res.impulse), rtol=1e-9, atol=1e-12)
    v1, w1 = object_after(v_o, w_o, m, s, r, res.impulse)
    th1 = theta_dot + dtheta
    v_after = point_velocity(v1, w1, r) - np.einsum("kij,kj->ki", J, th1)
    np.testing.assert_allclose(v_after, res.v_after, rtol=1e-8, atol=1e-8)
    arm_ke = lambda w: 0.5 * np.einsum("ki,kij,kj->k", w, M, w)  # noqa: E731
    total0 = kinetic_energy(m, s, v_o, w_o) + arm_ke(theta_dot)
    total1 = kinetic_energy(m, s, v1, w1) + arm_ke(th1)
    scale = total0.max()
    np.testing.assert_allclose(total0 - total1, res.kinetic_before - res.kinetic_after,
                               atol=1e-9 * scale)
    assert np.all(total1 <= total0 * (1 + 1e-12))  # Stronge: the arm-object system loses energy


def test_inverse_inertia_dispatches_on_keywords():
    """inverse_inertia(...) selects (57), (5) or the arm form from its keywords."""
    rng = np.random.default_rng(RNG_SEED)
    m, s, r = _random_bodies(rng, 5)
    mb, sb, rb = _random_bodies(rng, 5)
    J, M = _random_arm(rng, 5)
    np.testing.assert_array_equal(inverse_inertia(m, s, r), inverse_inertia_object(m, s, r))
    np.testing.assert_array_equal(inverse_inertia(m, s, r, m_b=mb, sigma_b=sb, r_b=rb),
                                  inverse_inertia_free(m, s, r, mb, sb, rb))
    np.testing.assert_array_equal(inverse_inertia(m, s, r, J=J, M=M),
                                  inverse_inertia_arm(m, s, r, J, M))
    np.testing.assert_array_equal(inverse_inertia(m, s, r, kind="arm", J=J, M=M),
                                  inverse_inertia_arm(m, s, r, J, M))
    with pytest.raises(InputError, match=r"kind = 'wall' must be one of \['arm', 'free'"):
        inverse_inertia(m, s, r, kind="wall")
    with pytest.raises(InputError, match=r"takes bat keywords \['J', 'M'\], got \['J'\]"):
        inverse_inertia(m, s, r, J=J)
    with pytest.raises(InputError, match=r"takes bat keywords \[\], got \['J', 'M'\]"):
        inverse_inertia(m, s, r, kind="object", J=J, M=M)


def test_contact_velocity_is_eq2():
    """v = v_o + w_o r_o_perp - v_b - w_b r_b_perp (eq. 2)."""
    v = contact_velocity([1.0, 2.0], 3.0, [0.1, 0.2], [0.5, -1.0], -2.0, [0.3, -0.1])
    expected = np.array([1.0 - 3.0 * 0.2, 2.0 + 3.0 * 0.1]) - np.array(
        [0.5 - 2.0 * 0.1, -1.0 - 2.0 * 0.3])
    np.testing.assert_allclose(v, expected, rtol=1e-15)


def test_finite_arm_inertia_effect_on_the_paper_objects():
    """At the batting pose (66) with the WAM model, contact in the middle of the bat's front
    face (on the bat: eq. 44), the arm-inclusive W changes the object's post-impact velocity
    by 0.3-1 % (ball) to under 10 % (square), more for heavier objects (ball < dumbbell <
    square), about m_o / m_eff for the centred ball hit; the arm's effective mass along n
    falls from the mount to the tip of the bat (the change grows towards the tip)."""
    pytest.importorskip("pinocchio")
    arm_module = pytest.importorskip("wambat.model.arm")
    from wambat.studies.impact_energy import arm_effect_along_bat, arm_effect_rows

    arm = arm_module.load_arm()
    rows = {r["object"]: r for r in arm_effect_rows(arm)}
    ball = rows["pingpong"]
    assert arm.on_bat(np.asarray(ball["a"]), ball["side"])
    assert ball["a"] == pytest.approx(-0.5 * arm.l_b)
    change = [rows[k]["velocity_change_rel"] for k in ("pingpong", "dumbbell", "square")]
    assert 0.003 < change[0] < change[1] < change[2] < 0.10
    assert ball["velocity_change_rel"] == pytest.approx(
        ball["mass"] / ball["arm_effective_mass_n"], rel=0.5)
    assert 0.2 < ball["arm_effective_mass_n"] < 2.0
    sweep = arm_effect_along_bat(arm)
    m_eff = [item["rows"][0]["arm_effective_mass_n"] for item in sweep]
    assert np.all(np.diff(m_eff) < 0.0)  # lighter towards the tip
    with pytest.raises(ValueError, match="is not on the bat"):
        arm_effect_rows(arm, a=0.5 * arm.l_b, side=1)  # behind the mount, off the bat


def test_object_after_impact_composes_eq2_W_solve_and_eqs6_7():
    """object_after_impact = (2) + W (57 or arm form) + solve_batch + (6), (7), batched,
    with NaN rows where the bodies separate."""
    rng = np.random.default_rng(RNG_SEED)
    N = 500
    m, s, r = _random_bodies(rng, N)
    J, M = _random_arm(rng, N)
    th = rng.uniform(0, 2 * np.pi, N)
    n = np.stack((np.cos(th), np.sin(th)), -1)
    v_o, w_o, u_b = rng.normal(size=(N, 2)), rng.normal(size=N), rng.normal(size=(N, 2))
    mu, e = rng.uniform(0, 1, N), rng.uniform(0, 1, N)
    v = point_velocity(v_o, w_o, r) - u_b
    approaching = np.einsum("ki,ki->k", v, n) < 0
    for kw, W in (({}, inverse_inertia_object(m, s, r)),
                  ({"J": J, "M": M}, inverse_inertia_arm(m, s, r, J, M))):
        out = object_after_impact(v_o, w_o, m, s, r, n, u_b, mu, e, **kw)
        res = solve_batch(W, n, v, mu, e)
        np.testing.assert_array_equal(out.valid, approaching)
        vo1, wo1 = object_after(v_o, w_o, m, s, r, res.impulse)
        np.testing.assert_array_equal(out.v, vo1)
        np.testing.assert_array_equal(out.omega, wo1)
        assert np.all(np.isnan(out.v[~approaching])) and np.all(np.isfinite(out.v[approaching]))
    with pytest.raises(InputError, match="J and M must be given together"):
        object_after_impact(v_o, w_o, m, s, r, n, u_b, mu, e, J=J)
