"""The simulated world: true flight, throws, noise model, shapes, contact, strikes, targets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wambat.config import load_experiments, load_object
from wambat.errors import InputError
from wambat.model.flight import simulate_reference
from wambat.sim.arm import JointReference, SimulatedArm
from wambat.sim.contact import (
    ArmMotion,
    bat_shape,
    first_contact,
    point_jacobian,
    resolve_strike,
)
from wambat.sim.flight import BodyState, fly
from wambat.sim.noise import NOISE_SOURCES, NoiseModel, parse_noise
from wambat.sim.shapes import Circle, Contact, Polygon, distance, object_shape, place
from wambat.sim.targets import judge
from wambat.sim.throws import BattingZone, LaunchRanges, draw_throw, throw_generators


def test_true_flight_without_decay_matches_the_reference():
    """(35) as a rigid body with τ = ∞ equals simulate_reference; θ advances by ω t."""
    start = BodyState(0.0, np.array([3.9, 0.1]), np.array([-6.0, 2.5]), 0.3, 11.0)
    seg = fly(start, 0.8, 0.0738, 0.0016)
    t = np.linspace(0.0, 0.8, 17)
    p, v = simulate_reference(start.position, start.velocity, 11.0, 0.0738, 0.0016, t)
    y = seg.states(t)
    np.testing.assert_allclose(y[:, :2], p, atol=1e-8)
    np.testing.assert_allclose(y[:, 2:4], v, atol=1e-8)
    np.testing.assert_allclose(y[:, 4], 0.3 + 11.0 * t, atol=1e-8)


def test_spin_decays_exponentially():
    start = BodyState(0.0, np.zeros(2), np.array([-5.0, 3.0]), 0.0, 10.0)
    s = fly(start, 1.0, 0.07, 0.0016, decay_time=2.5).state(1.0)
    assert s.spin == pytest.approx(10.0 * math.exp(-1.0 / 2.5), rel=1e-8)
    assert s.angle == pytest.approx(10.0 * 2.5 * (1 - math.exp(-0.4)), rel=1e-8)


def test_throws_enter_the_zone_and_are_reproducible():
    """Per-throw generators from SeedSequence.spawn: throw k is the same for any count."""
    a = [draw_throw(g, i, 0.1064, 0.0149, math.inf, LaunchRanges.for_object("pingpong"))
         for i, g in enumerate(throw_generators(5, 4))]
    b = draw_throw(throw_generators(5, 2)[1], 1, 0.1064, 0.0149, math.inf,
                   LaunchRanges.for_object("pingpong"))
    np.testing.assert_array_equal(a[1].launch.vector(), b.launch.vector())
    zone = BattingZone()
    for th in a:
        assert 3.7 < th.launch.position[0] < 4.3
        assert zone.inside(th.flight.state(th.zone_time).position)


def test_noise_model_parse_and_draw():
    assert parse_noise(["camera=0.5", "latency=0"]) == {"camera": 0.5, "latency": 0.0}
    with pytest.raises(InputError, match="bogus"):
        parse_noise(["bogus=1"])
    with pytest.raises(InputError, match="NAME=FACTOR"):
        parse_noise(["camera"])
    with pytest.raises(InputError, match="-1"):
        parse_noise(["camera=-1"])
    rng = np.random.default_rng(42)
    draws = [NoiseModel().draw(rng, 0.1, 0.01, 0.7, 0.6) for _ in range(300)]
    e_d = np.array([w.e_d for w in draws])
    assert 0.09 <= e_d.min() < 0.092 and 0.108 < e_d.max() <= 0.11
    fr = np.array([w.arm.viscous_friction for w in draws])
    assert fr[:, 0].min() >= 0.78 * 0.8 and fr[:, 0].max() <= 0.78 * 1.2
    off = NoiseModel.off().draw(rng, 0.1, 0.01, 0.7, 0.6)
    assert (off.e_d, off.e_m, off.restitution, off.friction) == (0.1, 0.01, 0.7, 0.6)
    assert off.latency == 0.0 and math.isinf(off.spin_decay_time)
    assert set(NoiseModel().record()) == set(NOISE_SOURCES)


def test_shape_distances():
    disc = (Circle(np.array([0.0, 0.0]), 0.02),)
    box = (Polygon(np.array([[0.1, -0.1], [0.3, -0.1], [0.3, 0.1], [0.1, 0.1]])),)
    c = distance(box, disc)
    assert c.gap == pytest.approx(0.08)
    np.testing.assert_allclose(c.normal, [-1.0, 0.0])
    sq = object_shape(load_object("square"))
    c2 = distance(box, place(sq, np.array([0.0, 0.0]), math.pi / 4))
    assert c2.gap == pytest.approx(0.1 - 0.035 * math.sqrt(2))
    db = object_shape(load_object("dumbbell"))
    assert len(db) == 3


def _strike_setup(arm, obj_name="dumbbell", spin=8.0):
    obj = load_object(obj_name)
    sim = SimulatedArm(arm, angle=(0.4, 1.2), velocity=(1.0, 3.0))
    phi0 = sim.angle.copy()
    # place the object just in front of the bat's front face, moving onto it
    mount = arm.link2_end(phi0)
    psi = phi0.sum() + arm.phi_b
    b, n = np.array([np.cos(psi), np.sin(psi)]), np.array([np.sin(psi), -np.cos(psi)])
    p = mount + 0.12 * b + (arm.face_offset + 0.12) * n
    start = BodyState(0.0, p, -5.0 * n + np.array([0.5, 0.0]), 0.7, spin)
    flight = fly(start, 0.1, obj.e_d, obj.e_m)
    return obj, sim, flight


def test_contact_is_found_continuously_and_strike_books_balance(arm):
    """First touch by advancement; impulse = m Δv_o, σ Δω_o = r × I, M Δω = −Jᵀ I, KE ≤."""
    for name in ("pingpong", "dumbbell", "square"):
        obj, sim, flight = _strike_setup(arm, name)
        shape = object_shape(obj)
        hit = None
        t = 0.0
        while hit is None and t < 0.05:
            phi0, w0 = sim.angle.copy(), sim.velocity.copy()
            st = sim.step(JointReference(phi0 + w0 * 0.002, w0))
            motion = ArmMotion(t, t + 0.002, phi0, w0, st.angle, st.velocity)
            hit = first_contact(arm, motion, flight, shape, 0.12)
            t += 0.002
        assert hit is not None, name
        t_c, contact, o = hit
        phi_c, w_c = motion.at(t_c)
        assert abs(distance(bat_shape(arm, phi_c), place(shape, o.position, o.angle)).gap) < 2e-5
        M = sim.mass_matrix(phi_c)
        s = resolve_strike(arm, M, phi_c, w_c, contact, o, obj.mass, obj.moment_of_inertia,
                           obj.restitution, obj.friction)
        assert s.approaching
        np.testing.assert_allclose(obj.mass * (s.object_after.velocity - o.velocity), s.impulse,
                                   atol=1e-12)
        r = s.offset
        np.testing.assert_allclose(obj.moment_of_inertia * (s.object_after.spin - o.spin),
                                   r[0] * s.impulse[1] - r[1] * s.impulse[0], atol=1e-12)
        J = point_jacobian(arm, phi_c, s.contact_point)
        np.testing.assert_allclose(M @ s.arm_velocity_jump, -J.T @ s.impulse, atol=1e-10)
        assert s.kinetic_after <= s.kinetic_before + 1e-12
        assert float(s.impulse @ s.normal) > 0.0


def test_kinetic_energy_never_created_over_random_strikes(arm):
    rng = np.random.default_rng(42)
    obj = load_object("square")
    for _ in range(50):
        phi, w = rng.uniform([0.0, 0.5], [1.5, 2.5]), rng.normal(0, 2, 2)
        psi = phi.sum() + arm.phi_b
        n = np.array([np.sin(psi), -np.cos(psi)])
        c = arm.link2_end(phi) + 0.1 * np.array([np.cos(psi), np.sin(psi)]) + arm.face_offset * n
        o = BodyState(0.0, c + 0.035 * n, -rng.uniform(2, 8) * n + rng.normal(0, 1, 2),
                      0.0, rng.normal(0, 10))
        contact = Contact(0.0, c, c, n)
        s = resolve_strike(arm, SimulatedArm(arm).mass_matrix(phi), phi, w, contact, o, obj.mass,
                           obj.moment_of_inertia, rng.uniform(0.3, 1.0), rng.uniform(0, 1))
        assert s.kinetic_after <= s.kinetic_before * (1 + 1e-12) + 1e-15


def test_targets_judge_crossings():
    targets = load_experiments().targets
    ball = object_shape(load_object("pingpong"))
    # a flight aimed through the board's centre at x = 2.5
    start = BodyState(0.0, np.array([0.5, 0.3]), np.array([4.0, 4.0]), 0.0, 0.0)
    seg = fly(start, 2.0, 0.0, 0.0)
    t_cross = 0.5
    y_cross = 0.3 + 4.0 * t_cross - 0.5 * 9.81 * t_cross**2
    board = targets["board"]
    j = judge(board, 2.5, seg, ball, 0.02)
    assert j.point[1] == pytest.approx(y_cross, abs=1e-6)
    assert j.success == (abs(y_cross - board.y) <= 0.12 + 0.02)
    j_rings = judge(targets["rings"], 2.8321, seg, ball, 0.02)
    assert j_rings.point is not None and j_rings.ring in (None, 0, 1, 2)
    net = judge(targets["net"], 2.5, seg, object_shape(load_object("square")), 0.05)
    assert net.point is not None and net.point[1] == pytest.approx(targets["net"].y)
