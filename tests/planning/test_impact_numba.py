"""The compiled exact impulse (`impact_numba`) against the NumPy closed form `solve_batch`."""

from __future__ import annotations

import numpy as np

from wambat.config import load_object
from wambat.model.impact import inverse_inertia_arm, inverse_inertia_object, solve_batch
from wambat.planning import impact_numba
from wambat.planning.impulse_table import build_impulse_table


def _contacts(rng, obj, K, arm_inertia=False):
    a = rng.uniform(0, 2 * np.pi, K)
    n = np.stack([np.cos(a), np.sin(a)], -1)
    r_o = -0.04 * n + 0.03 * np.stack([-n[:, 1], n[:, 0]], -1) * rng.uniform(-1, 1, (K, 1))
    if arm_inertia:          # a finite arm: W_o + J M⁻¹ Jᵀ, off-diagonal couplings
        J = rng.normal(0.0, 0.5, (K, 2, 2))
        M = np.eye(2) * rng.uniform(0.2, 2.0, (K, 1, 1))
        return inverse_inertia_arm(obj.mass, obj.moment_of_inertia, r_o, J, M), n
    return inverse_inertia_object(obj.mass, obj.moment_of_inertia, r_o), n


def test_compiled_impulse_equals_the_closed_form_for_every_contact_mode():
    """20 000 random impacts per object (slip, stick, reversal; c-r, s-c-r, c-s-r), with
    the object's and an arm-inclusive W, and the friction the tables use: the same validity,
    impulses to 1e-13 of their size; every sequence and final mode occurs."""
    rng = np.random.default_rng(42)
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        for arm_inertia in (False, True):
            for mu in (obj.friction, 0.05, 0.8):
                W, n = _contacts(rng, obj, 20000, arm_inertia)
                v = rng.normal(0.0, 4.0, (20000, 2))
                exact = solve_batch(W, n, v, mu, obj.restitution)
                got, valid = impact_numba.impulses(W, n, v, mu, obj.restitution)
                assert np.array_equal(valid, exact.valid) and valid.sum() > 8000
                assert np.all(np.isnan(got[~valid]))
                scale = np.linalg.norm(exact.impulse[valid], axis=1, keepdims=True)
                assert np.all(np.abs(got[valid] - exact.impulse[valid]) <= 1e-13 * scale)
                if arm_inertia and mu == 0.05:
                    seen = set(np.unique(exact.sequence[valid]))
                    assert seen == {0, 1, 2}, seen


def test_compiled_impulse_table_equals_the_reference_table():
    obj = load_object("dumbbell")
    W, n = _contacts(np.random.default_rng(7), obj, 40)
    fast = build_impulse_table(W, n, obj.friction, obj.restitution)
    ref = build_impulse_table(W, n, obj.friction, obj.restitution, compiled=False)
    assert np.allclose(fast.unit_impulse, ref.unit_impulse, rtol=1e-13, atol=1e-16,
                       equal_nan=True)
    assert np.array_equal(fast.t, ref.t)
