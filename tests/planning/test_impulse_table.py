"""The per-pose impulse table against the exact closed-form impact of Section 2."""

from __future__ import annotations

import numpy as np

from wambat.config import load_object
from wambat.model.impact import inverse_inertia_object, solve_batch
from wambat.planning.impulse_table import build_impulse_table


def test_tabulated_impulse_is_homogeneous_and_close_to_the_closed_form():
    obj = load_object("dumbbell")
    rng = np.random.default_rng(42)
    m, K = 6, 400
    a = rng.uniform(0, 2 * np.pi, m)
    n = np.stack([np.cos(a), np.sin(a)], -1)
    r_o = -0.05 * n + 0.03 * np.stack([-n[:, 1], n[:, 0]], -1) * rng.uniform(-1, 1, (m, 1))
    W = inverse_inertia_object(obj.mass, obj.moment_of_inertia, r_o)
    table = build_impulse_table(W, n, obj.friction, obj.restitution)
    pose = rng.integers(0, m, K)
    v = rng.normal(0.0, 4.0, (K, 2))
    got, valid = table.impulse(pose, v)
    exact = solve_batch(W[pose], n[pose], v, obj.friction, obj.restitution)
    assert np.array_equal(valid, exact.valid)             # approaching iff v_n < 0
    err = np.linalg.norm(got[valid] - exact.impulse[valid], axis=1)
    # against the largest impulse at that speed (a head-on strike): grazing impacts are small
    scale = obj.mass * (1 + obj.restitution) * np.linalg.norm(v[valid], axis=1)
    # measured with 64 directions: median 1.4e-4, max 6.0e-3 (next to a change of mode)
    assert np.median(err / scale) < 5e-4 and np.max(err / scale) < 1e-2
    # homogeneity: doubling v⁻ doubles the tabulated impulse exactly
    got2, _ = table.impulse(pose, 2 * v)
    assert np.allclose(got2[valid], 2 * got[valid], rtol=1e-12)
