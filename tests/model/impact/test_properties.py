"""Impact invariants over >= 1e4 random configurations per run, and the closed form against
an independent numerical integration in I_n; Theorem 4's special cases (23)-(25)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wambat.model.impact import solve, solve_batch
from wambat.model.impact.examples import random_impacts
from wambat.model.impact.reference import integrate_batch

ROWS = 1000  # configurations per hypothesis example
EXAMPLES = 10  # examples per run: 1e4 configurations per property
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=False,
                    suppress_health_check=[HealthCheck.too_slow])
seeds = st.integers(min_value=0, max_value=2**63 - 1)
mu_max = st.floats(min_value=0.05, max_value=3.0)


def _tangent(n):
    return np.stack((n[..., 1], -n[..., 0]), axis=-1)


@SETTINGS
@given(seed=seeds, mu_max=mu_max)
def test_stronge_never_increases_kinetic_energy(seed, mu_max):
    """Stronge: T+ <= T-, both dissipations >= 0, and T- - T+ = D_friction + D_restitution."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(seed), ROWS, mu_max=mu_max)
    r = solve_batch(W, n, v, mu, e)
    assert r.valid.all()
    T0 = r.kinetic_before
    assert np.all(r.kinetic_after <= T0 * (1 + 1e-12))
    assert np.all(r.dissipated_friction >= -1e-14 * T0)
    assert np.all(r.dissipated_restitution >= 0.0) and np.all(r.energy_created == 0.0)
    np.testing.assert_allclose(r.kinetic_before - r.kinetic_after,
                               r.dissipated_friction + r.dissipated_restitution,
                               rtol=0, atol=1e-10 * T0.max())
    np.testing.assert_allclose((T0 - r.kinetic_after) / T0,
                               (r.dissipated_friction + r.dissipated_restitution) / T0, atol=1e-9)


@SETTINGS
@given(seed=seeds, mu_max=mu_max)
def test_normal_impulse_increases_and_impulse_in_friction_cone(seed, mu_max):
    """0 <= I_ns, 0 < I_nc <= I_nr (= I_nc (1 + e) when nothing switches); the sequence
    orders the events; |dI_t/dI_n| <= mu in both modes, so |I_t| <= mu I_n; v_n^+ >= 0."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(seed), ROWS, mu_max=mu_max)
    for hyp in ("stronge", "poisson"):
        r = solve_batch(W, n, v, mu, e, hyp)
        assert r.valid.all()
        assert np.all(r.I_ns >= 0.0) and np.all(r.I_nc > 0.0)
        assert np.all(r.I_nr >= r.I_nc * (1 - 1e-12))
        scr, csr, cr = r.sequence == 1, r.sequence == 2, r.sequence == 0
        assert np.all(r.I_ns[scr] <= r.I_nc[scr])
        assert np.all((r.I_nc[csr] < r.I_ns[csr]) & (r.I_ns[csr] <= r.I_nr[csr] * (1 + 1e-12)))
        assert np.all(r.I_ns[cr] >= r.I_nr[cr] * (1 - 1e-12))
        assert np.all(np.abs(r.rate_initial) <= mu) and np.all(np.abs(r.rate_after) <= mu + 1e-15)
        assert np.all(np.abs(r.I_t) <= mu * r.I_nr * (1 + 1e-12) + 1e-300)
        vn_after = np.einsum("ki,ki->k", n, r.v_after)
        scale = np.linalg.norm(v, axis=-1)
        assert np.all(vn_after >= -1e-12 * scale)  # the bodies separate (or stay, e = 0)
        if hyp == "stronge":  # Stronge: v_n^+ = 0 exactly when e = 0
            np.testing.assert_allclose(vn_after[e == 0.0], 0.0, atol=1e-12 * scale.max())


@SETTINGS
@given(seed=seeds, mu_max=mu_max)
def test_poisson_reports_created_energy(seed, mu_max):
    """Poisson: the balance T- - T+ = D_friction + D_restitution holds with D_restitution
    possibly negative; energy_created = max(0, -D_restitution) and equals the excess."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(seed), ROWS, mu_max=mu_max)
    r = solve_batch(W, n, v, mu, e, "poisson")
    T0 = r.kinetic_before
    np.testing.assert_allclose((T0 - r.kinetic_after - r.dissipated_friction) / T0,
                               r.dissipated_restitution / T0, atol=1e-9)
    np.testing.assert_array_equal(r.energy_created, np.maximum(0.0, -r.dissipated_restitution))
    np.testing.assert_array_equal(r.residual_energy, r.dissipated_restitution)
    assert np.all(r.dissipated_friction >= -1e-14 * T0)
    s = solve_batch(W, n, v, mu, e, "stronge")
    single_mode = (s.sequence == 0) | (s.I_ns == 0.0) & (s.final_mode == 1)
    np.testing.assert_allclose(r.impulse[single_mode], s.impulse[single_mode], rtol=1e-12,
                               atol=1e-14)  # Section 2.6: same when I' is constant


def _compare_with_integration(seed, mu_max, hypothesis, rows):
    W, n, v, mu, e = random_impacts(np.random.default_rng(seed), rows, mu_max=mu_max)
    c = solve_batch(W, n, v, mu, e, hypothesis)
    r = integrate_batch(W, n, v, mu, e, hypothesis)
    scale = np.linalg.norm(c.impulse, axis=-1)
    assert np.max(np.linalg.norm(r.impulse - c.impulse, axis=-1) / scale) < 1e-6
    for name in ("I_nr", "I_nc"):
        rel = np.abs(getattr(r, name) - getattr(c, name)) / getattr(c, name)
        assert rel.max() < 1e-6, name
    reached = c.I_ns < c.I_nr
    np.testing.assert_array_equal(np.isfinite(r.I_ns), reached | (c.I_ns == c.I_nr))
    assert np.max(np.abs(r.I_ns[reached] - c.I_ns[reached]) / c.I_nr[reached]) < 1e-6
    np.testing.assert_array_equal(r.sequence, c.sequence)
    np.testing.assert_array_equal(r.final_mode, c.final_mode)
    T0 = c.kinetic_before
    for name in ("dissipated_friction", "dissipated_restitution"):
        assert np.max(np.abs(getattr(r, name) - getattr(c, name)) / T0) < 1e-6, name
    dv = np.linalg.norm(r.v_after - c.v_after, axis=-1) / np.linalg.norm(v, axis=-1)
    assert dv.max() < 1e-6
    assert np.all(r.max_rate_ratio <= 1 + 1e-12)  # the integrated rate never leaves the cone


@settings(max_examples=2, deadline=None)
@given(seed=seeds, mu_max=mu_max)
@pytest.mark.parametrize("hypothesis", ["stronge", "poisson"])
def test_closed_form_matches_numerical_integration(hypothesis, seed, mu_max):
    """Impulse, I_nc, I_ns, I_nr, v+, sequence, final mode and energies of the closed form
    equal an independent RK4 integration in I_n with event location, to 1e-6 relative,
    over 2 x 5000 = 1e4 random configurations per hypothesis per run."""
    _compare_with_integration(seed, mu_max, hypothesis, rows=5000)


THEOREM4_ROWS = 50  # rows per example: 200 examples x 50 = 1e4 configurations per run


@settings(max_examples=200, deadline=None)
@given(seed=seeds, e=st.floats(0.0, 1.0), hypothesis=st.sampled_from(["stronge", "poisson"]))
def test_theorem4_frictionless(seed, e, hypothesis):
    """Theorem 4, case mu = 0: I' = n, I_nc = -v_n/(n^T W n) (23), I_nr = (1+e) I_nc (24),
    I_r = I_nr n (25), under either hypothesis; `solve` on one row equals the batch."""
    W, n, v, _, _ = random_impacts(np.random.default_rng(seed), THEOREM4_ROWS)
    r = solve_batch(W, n, v, 0.0, e, hypothesis)
    assert r.valid.all()
    I_nc = -np.einsum("ki,ki->k", n, v) / np.einsum("ki,kij,kj->k", n, W, n)  # eq. (23), a = n
    np.testing.assert_allclose(r.I_nc, I_nc, rtol=1e-12)
    np.testing.assert_allclose(r.I_nr, (1 + e) * I_nc, rtol=1e-12)  # eq. (24)
    np.testing.assert_allclose(r.impulse, (1 + e) * I_nc[:, None] * n, rtol=1e-12,
                               atol=1e-15 * I_nc.max())  # eq. (25)
    assert np.all(np.abs(r.dissipated_friction) <= 1e-15 * r.kinetic_before)
    one = solve(W[0], n[0], v[0], 0.0, e, hypothesis)
    np.testing.assert_array_equal(one.impulse, r.impulse[0])


@settings(max_examples=200, deadline=None)
@given(seed=seeds, e=st.floats(0.0, 1.0), hypothesis=st.sampled_from(["stronge", "poisson"]),
       margin=st.floats(1.0 + 1e-9, 3.0))  # strictly inside: the boundary is rounding
def test_theorem4_sticking_from_the_start(seed, e, hypothesis, margin):
    """Theorem 4 with v_t^- = 0 and |t^T W n| <= mu t^T W t: the contact sticks throughout,
    a = n - (t^T W n / t^T W t) t and (23)-(25) hold (50 rows per example)."""
    rng = np.random.default_rng(seed)
    W, _, _, _, _ = random_impacts(rng, THEOREM4_ROWS)
    axes = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    n = axes[rng.integers(0, 4, THEOREM4_ROWS)]
    t = _tangent(n)
    v = -rng.uniform(0.1, 10.0, THEOREM4_ROWS)[:, None] * n  # v_t^- = 0 exactly
    tWn = np.einsum("ki,kij,kj->k", t, W, n)
    tWt = np.einsum("ki,kij,kj->k", t, W, t)
    mu = margin * np.abs(tWn) / tWt  # inside the friction cone
    r = solve_batch(W, n, v, mu, e, hypothesis)
    assert r.valid.all()
    a = n - (tWn / tWt)[:, None] * t
    I_nc = -np.einsum("ki,ki->k", n, v) / np.einsum("ki,kij,kj->k", n, W, a)  # eq. (23)
    assert np.all(r.sequence == 1) and np.all(r.final_mode == 1) and np.all(r.I_ns == 0.0)
    np.testing.assert_allclose(r.I_nc, I_nc, rtol=1e-12)
    np.testing.assert_allclose(r.I_nr, (1 + e) * I_nc, rtol=1e-12)  # eq. (24)
    np.testing.assert_allclose(r.impulse, (1 + e) * I_nc[:, None] * a, rtol=1e-12,
                               atol=1e-14 * I_nc.max())  # eq. (25)
    assert np.all(r.dissipated_friction == 0.0)  # no slip, no friction work
    if hypothesis == "stronge":
        np.testing.assert_allclose(r.kinetic_before - r.kinetic_after,
                                   (1 - e**2) * r.energy_compression, rtol=1e-9,
                                   atol=1e-15 * r.kinetic_before.max())


def test_theorem4_delta_equals_sigma():
    """Theorem 4 when delta = sigma: v_t^- > 0 and t^T W n = mu t^T W t, so I' = n - mu t
    throughout and I_r = -(1+e) v_n^-/(n^T W delta) delta, eq. (25). Then dv_t/dI_n =
    t^T W delta = 0: v_t stays at v_t^- and the contact slips throughout (c-r)."""
    n = np.array([0.6, 0.8])
    t = _tangent(n)
    mu, e = 0.4, 0.7
    c_tt, a_nn = 2.0, 5.0
    b_tn = mu * c_tt  # boundary of the stick condition
    B = np.stack((t, n), axis=1)  # columns t, n
    W = B @ np.array([[c_tt, b_tn], [b_tn, a_nn]]) @ B.T
    v = 1.5 * t - 2.0 * n
    r = solve(W, n, v, mu, e)
    delta = n - mu * t
    expected = -(1 + e) * (n @ v) / (n @ W @ delta) * delta  # eq. (25)
    np.testing.assert_allclose(r.impulse, expected, rtol=1e-12)
    assert (r.sequence, r.final_mode, r.I_ns) == ("c-r", "slip", np.inf)
    assert r.v_after @ t == pytest.approx(v @ t, rel=1e-12)


def test_paper_energy_forms_give_the_same_restitution_end():
    """The printed quadratics (27), (29) with c_1 and (30) with c_2, built literally from
    Phi_1 (19) and Phi_2 (20), have the solver's I_nr as their root beyond I_nc, and (28)
    is the vertex of Phi_2 (compression ends where E' = 0), on 1e4 random impacts."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(7), 10_000)
    r = solve_batch(W, n, v, mu, e)
    t = _tangent(n)
    nWn = np.einsum("ki,kij,kj->k", n, W, n)
    nWt = np.einsum("ki,kij,kj->k", n, W, t)
    p1 = nWn + r.rate_initial * nWt  # n^T W delta
    p2 = nWn + r.rate_after * nWt  # n^T W sigma
    vn = np.einsum("ki,ki->k", n, v)
    Ins, Inc = r.I_ns, r.I_nc

    def phi1(x):  # eq. (19)
        return -vn * x - 0.5 * p1 * x**2

    def phi2(x):  # eq. (20)
        return -vn * x - p1 * Ins * x - 0.5 * p2 * (x - Ins) ** 2

    def larger_root(A, B, C):  # A x^2 + B x + C = 0 with A < 0: the larger root, naively
        # (the discriminant is ~0 and may round negative when e = 0: a double root at I_nc)
        return (-B - np.sqrt(np.maximum(B * B - 4 * A * C, 0.0))) / (2 * A)

    cr, scr, csr = r.sequence == 0, r.sequence == 1, r.sequence == 2
    with np.errstate(invalid="ignore"):
        root27 = larger_root(-0.5 * p1, -vn, (e**2 - 1) * phi1(Inc))  # eq. (27)
        B = -(vn + (p1 - p2) * Ins)
        c1 = (e**2 - 1) * phi2(Inc) + e**2 * (phi1(Ins) - phi2(Ins)) - 0.5 * p2 * Ins**2
        c2 = (e**2 - 1) * phi1(Inc) + phi1(Ins) - phi2(Ins) - 0.5 * p2 * Ins**2
        root29 = larger_root(-0.5 * p2, B, c1)  # eq. (29)
        root30 = larger_root(-0.5 * p2, B, c2)  # eq. (30)
    np.testing.assert_allclose(root27[cr], r.I_nr[cr], rtol=1e-7)
    np.testing.assert_allclose(root29[scr], r.I_nr[scr], rtol=1e-7)
    np.testing.assert_allclose(root30[csr], r.I_nr[csr], rtol=1e-7)
    inc28 = -(vn[scr] + (p1 - p2)[scr] * Ins[scr]) / p2[scr]  # eq. (28)
    np.testing.assert_allclose(inc28, Inc[scr], rtol=1e-9)
    assert cr.sum() > 1000 and scr.sum() > 1000 and csr.sum() > 200


def _edge_impacts(rng, N):
    """N rows of each edge class: |t^T W n| = mu t^T W t exactly (v_t^- of either sign, and
    v_t^- = 0), nearly tangential approach (1e-7..1e-3 rad), tiny |v_n| (1e-9..1e-6 of |v|),
    very anisotropic W (condition number 1e5..1e7). Axis-aligned normals where v_n or v_t
    must be exact. Returns (W, n, v, mu, e, class index)."""
    W, n, v, mu, e = random_impacts(rng, 5 * N, zero_tangential=0.0, frictionless=0.0)
    cls = np.repeat(np.arange(5), N)
    axes = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    speed = 10.0 ** rng.uniform(-1.0, 1.0, 5 * N)
    sgn = rng.choice([-1.0, 1.0], 5 * N)
    k = cls == 1  # v_t = 0 exactly on the stick boundary
    n[k] = axes[rng.integers(0, 4, k.sum())]
    v[k] = -speed[k, None] * n[k]
    for j, (lo, hi) in ((2, (-7.0, -3.0)), (3, (-9.0, -6.0))):
        k = cls == j
        n[k] = axes[rng.integers(0, 4, k.sum())]
        small = 10.0 ** rng.uniform(lo, hi, k.sum())
        vn = -speed[k] * (np.sin(small) if j == 2 else small)
        vt = sgn[k] * speed[k] * (np.cos(small) if j == 2 else 1.0)
        v[k] = vn[:, None] * n[k] + vt[:, None] * _tangent(n[k])
    k = cls == 4
    phi = rng.uniform(0.0, np.pi, k.sum())
    lam = 10.0 ** rng.uniform(-1.0, 1.0, k.sum())
    lam2 = lam * 10.0 ** rng.uniform(5.0, 7.0, k.sum())
    c, s = np.cos(phi), np.sin(phi)
    W[k, 0, 0] = lam * c * c + lam2 * s * s
    W[k, 1, 1] = lam * s * s + lam2 * c * c
    W[k, 0, 1] = W[k, 1, 0] = (lam - lam2) * c * s
    t = _tangent(n)
    b = np.einsum("ki,kij,kj->k", t, W, n)
    cc = np.einsum("ki,kij,kj->k", t, W, t)
    k = cls <= 1
    mu[k] = np.abs(b[k]) / cc[k]
    return W, n, v, mu, e, cls


@pytest.mark.parametrize("hypothesis", ["stronge", "poisson"])
def test_edge_classes_match_numerical_integration(hypothesis):
    """On the friction-cone boundary |t^T W n| = mu t^T W t (v_t^- != 0 and = 0), nearly
    tangential approach, tiny |v_n| and very anisotropic W, the closed form equals the
    numerical integration in I_n to 1e-6 relative (impulse, I_nr, v+, energies) and gives
    the same sequence; on the boundary the final mode may read stick, slip or reverse slip
    at zero rate (rounding decides; the impulse is the same), elsewhere it must agree.
    400 rows per class."""
    W, n, v, mu, e, cls = _edge_impacts(np.random.default_rng(42), 400)
    c = solve_batch(W, n, v, mu, e, hypothesis)
    assert c.valid.all()
    r = integrate_batch(W, n, v, mu, e, hypothesis)
    rel = np.linalg.norm(r.impulse - c.impulse, axis=-1) / np.linalg.norm(c.impulse, axis=-1)
    assert rel.max() < 1e-6
    assert np.max(np.abs(r.I_nr - c.I_nr) / c.I_nr) < 1e-6
    dv = np.linalg.norm(r.v_after - c.v_after, axis=-1) / np.linalg.norm(v, axis=-1)
    assert dv.max() < 1e-6
    T0 = c.kinetic_before
    for name in ("dissipated_friction", "dissipated_restitution"):
        assert np.max(np.abs(getattr(r, name) - getattr(c, name)) / T0) < 1e-6, name
    np.testing.assert_array_equal(r.sequence, c.sequence)
    boundary = cls <= 1
    np.testing.assert_array_equal(r.final_mode[~boundary], c.final_mode[~boundary])
    # the classes are what they claim: every boundary row reaches v_t = 0 or starts there
    assert np.all(np.isfinite(r.I_ns[cls == 1]))
