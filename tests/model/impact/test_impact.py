"""Impact in closed form: the paper's Fig. 3 instances, energy accounting, errors, batch API."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.model.impact import (
    FINAL_MODES,
    SEQUENCES,
    bat_after,
    contact_velocity,
    kinetic_energy,
    object_after,
    point_velocity,
    solve,
    solve_batch,
)
from wambat.model.impact.examples import (
    FIG3_LABELS,
    M_B,
    M_O,
    PENTAGON,
    SIGMA_B,
    SIGMA_O,
    ellipse_level,
    ellipse_properties,
    fig3_instance,
    polygon_properties,
    random_impacts,
)
from wambat.model.impact.reference import integrate_batch

# Section 2.5 and the caption of Fig. 3: (sequence, final contact mode) of (b)..(f)
FIG3_EXPECTED = {
    "b": ("c-r", "slip"),
    "c": ("s-c-r", "stick"),
    "d": ("s-c-r", "reverse"),
    "e": ("c-s-r", "stick"),
    "f": ("c-s-r", "reverse"),
}


def test_fig3_geometry_from_caption():
    """The origin lies on the ellipse (to the caption's 4 digits), the normal points into the
    pentagon, and the caption's moments of inertia match its masses for uniform laminae."""
    assert ellipse_level((0.0, 0.0)) == pytest.approx(1.0, abs=2e-3)  # 1.0012
    f = fig3_instance("b")
    assert np.linalg.norm(f.n) == pytest.approx(1.0, abs=1e-15)
    # n lies strictly between the two pentagon edges leaving the origin (into the object)
    e1, e2 = np.array(PENTAGON[1]), np.array(PENTAGON[-1])
    assert e1[0] * f.n[1] - e1[1] * f.n[0] > 0.0 and f.n[0] * e2[1] - f.n[1] * e2[0] > 0.0
    np.testing.assert_allclose(f.n, [0.968030, -0.250835], atol=1e-6)
    area_o, centroid, j_o = polygon_properties(PENTAGON)
    area_b, j_b = ellipse_properties()
    assert area_o == pytest.approx(0.00325, rel=1e-12)
    np.testing.assert_allclose(centroid, [0.0403077, 0.0141026], atol=1e-7)
    assert SIGMA_O / M_O == pytest.approx(j_o, rel=1e-4)  # sigma_o = m_o J/A
    assert SIGMA_B / M_B == pytest.approx(j_b, rel=1e-5)  # sigma_b = m_b (a^2 + b^2)/4
    # "unit mass density" does not hold in SI units: the two densities differ (55.4 vs 25.5)
    assert M_O / area_o == pytest.approx(55.385, rel=1e-4)
    assert M_B / area_b == pytest.approx(25.465, rel=1e-4)


@pytest.mark.parametrize("label", FIG3_LABELS)
def test_fig3_sequence_and_final_mode(label):
    """Each Fig. 3 instance gives the event sequence and final mode stated in Section 2.5,
    with the event impulses ordered as the sequence says."""
    f = fig3_instance(label)
    r = solve(f.W, f.n, f.v, f.mu, f.e)
    assert (r.sequence, r.final_mode) == FIG3_EXPECTED[label]
    assert np.isfinite(r.I_ns)  # the paper: I_ns finite, second form of (14), in all five
    if r.sequence == "c-r":
        assert r.I_nc < r.I_nr < r.I_ns
    elif r.sequence == "s-c-r":
        assert 0.0 < r.I_ns <= r.I_nc < r.I_nr
    else:
        assert r.I_nc < r.I_ns <= r.I_nr
    v_t = f.v @ np.array([f.n[1], -f.n[0]])
    assert f.v @ f.n < 0.0 and np.sign(v_t) == (-1.0 if label in "df" else 1.0)
    if r.final_mode == "reverse":  # (d), (f): v_t > 0 after I_ns, so dI_t/dI_n = -mu
        assert r.rate_initial == f.mu and r.rate_after == -f.mu


@pytest.mark.parametrize("hypothesis", ["stronge", "poisson"])
def test_fig3_matches_numerical_integration(hypothesis):
    """Closed form and the numerical integration in I_n agree on all five instances."""
    fs = [fig3_instance(k) for k in FIG3_LABELS]
    args = (np.stack([f.W for f in fs]), np.stack([f.n for f in fs]),
            np.stack([f.v for f in fs]), np.array([f.mu for f in fs]), 0.95)
    c = solve_batch(*args, hypothesis=hypothesis)
    r = integrate_batch(*args, hypothesis=hypothesis)
    np.testing.assert_allclose(r.impulse, c.impulse, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r.I_nr, c.I_nr, rtol=1e-9)
    np.testing.assert_allclose(r.I_nc, c.I_nc, rtol=1e-9)
    np.testing.assert_array_equal(r.sequence, c.sequence)
    np.testing.assert_array_equal(r.final_mode, c.final_mode)
    np.testing.assert_allclose(r.dissipated_friction, c.dissipated_friction, rtol=1e-9)


def test_fig3_two_body_velocities_and_energies():
    """Post-impact body velocities by (1), (6), (7) reproduce v^+ = v^- + W I_r, and the two
    bodies' kinetic energy changes by exactly the relative-motion energy change."""
    for label in FIG3_LABELS:
        f = fig3_instance(label)
        r = solve(f.W, f.n, f.v, f.mu, f.e)
        vo, wo = object_after(f.v_o, f.omega_o, f.m_o, f.sigma_o, f.r_o, r.impulse)
        vb, wb = bat_after(f.v_b, f.omega_b, f.m_b, f.sigma_b, f.r_b, r.impulse)
        np.testing.assert_allclose(contact_velocity(vo, wo, f.r_o, vb, wb, f.r_b), r.v_after,
                                   atol=1e-12)
        before = (kinetic_energy(f.m_o, f.sigma_o, f.v_o, f.omega_o)
                  + kinetic_energy(f.m_b, f.sigma_b, f.v_b, f.omega_b))
        after = kinetic_energy(f.m_o, f.sigma_o, vo, wo) + kinetic_energy(f.m_b, f.sigma_b, vb, wb)
        assert before - after == pytest.approx(r.kinetic_before - r.kinetic_after, rel=1e-10)
        assert before - after == pytest.approx(
            r.dissipated_friction + r.dissipated_restitution, rel=1e-10)
        assert r.v_after @ f.n > 0.0  # separating after the impact


def test_fig3c_poisson_creates_energy():
    """Section 2.6: under Poisson's hypothesis instance (c) ends with negative E_r; the
    pre/post energy totals differ by exactly E_r; Stronge's hypothesis creates none."""
    f = fig3_instance("c")
    p = solve(f.W, f.n, f.v, f.mu, f.e, hypothesis="poisson")
    s = solve(f.W, f.n, f.v, f.mu, f.e, hypothesis="stronge")
    assert p.sequence == "s-c-r" and p.I_nr == pytest.approx((1 + f.e) * p.I_nc, rel=1e-15)
    assert p.residual_energy == pytest.approx(-0.37395, abs=1e-5)
    assert p.energy_created == pytest.approx(-p.residual_energy, rel=1e-15)
    assert p.kinetic_before - p.kinetic_after - p.dissipated_friction == pytest.approx(
        p.residual_energy, rel=1e-9)
    # the closed form of Section 2.6, with I_nc^2 in its second term (printed: I_ns^2)
    n, t = f.n, np.array([f.n[1], -f.n[0]])
    delta = n - f.mu * t
    sigma = n + p.rate_after * t
    E_r = (0.5 * n @ f.W @ (delta - sigma) * p.I_ns**2
           + 0.5 * (1 - f.e**2) * (n @ f.W @ sigma) * p.I_nc**2)
    assert p.residual_energy == pytest.approx(E_r, rel=1e-9)
    # friction energy is the same under both hypotheses (contact sticks after I_ns)
    assert p.dissipated_friction == pytest.approx(s.dissipated_friction, rel=1e-12)
    assert s.energy_created == 0.0 and s.residual_energy == 0.0
    assert s.dissipated_restitution == pytest.approx((1 - f.e**2) * s.energy_compression)
    assert s.kinetic_after < s.kinetic_before < p.kinetic_after + p.dissipated_friction


def test_solve_result_fields():
    """The result has the documented names and shapes; arrays are read-only copies."""
    f = fig3_instance("e")
    r = solve(f.W, f.n, f.v, f.mu, f.e)
    assert r.impulse.shape == (2,) and not r.impulse.flags.writeable
    assert r.sequence in SEQUENCES and r.final_mode in FINAL_MODES
    t = np.array([f.n[1], -f.n[0]])
    np.testing.assert_allclose(r.impulse, r.I_nr * f.n + r.I_t * t, atol=1e-15)
    np.testing.assert_allclose(r.v_after, f.v + f.W @ r.impulse, atol=1e-12)
    assert r.rate_initial == -f.mu and r.rate_after == pytest.approx(
        -(t @ f.W @ f.n) / (t @ f.W @ t))  # stick: eq. (15)


GOOD = fig3_instance("b")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"v": -GOOD.v}, "v . n = 2.52198"),
        ({"v": np.array([GOOD.n[1], -GOOD.n[0]])}, "must be < 0: no impact"),
        ({"mu": -0.1}, "mu = -0.1 must be >= 0"),
        ({"mu": np.nan}, "mu = nan must be finite"),
        ({"e": 1.2}, "e = 1.2 must lie in [0.0, 1.0]"),
        ({"e": -0.5}, "e = -0.5 must lie in [0.0, 1.0]"),
        ({"n": 2 * GOOD.n}, "must have unit length (|n| = 2.0)"),
        ({"n": [np.inf, 0.0]}, "n = [inf  0.] must be finite"),
        ({"W": -GOOD.W}, "must be positive definite"),
        ({"W": [[1.0, 0.5], [0.0, 1.0]]}, "must be symmetric"),
        ({"W": [[1.0, 2.0], [2.0, 1.0]]}, "must be positive definite"),
        ({"W": [[1.0, 1.0], [1.0, 1.0]]}, "must be positive definite"),  # singular
        ({"W": [[0.6, 0.5], [0.5 + 1.2e-9, 0.6]]}, "must be symmetric"),  # as validate.spd
        ({"W": np.eye(3)}, "W has shape (3, 3), expected trailing shape (2, 2)"),
        ({"v": [1.0, 2.0, 3.0]}, "v has shape (3,)"),
        ({"hypothesis": "newton"}, "hypothesis = 'newton' must be one of ['poisson', 'stronge']"),
    ],
)
def test_solve_rejects_bad_input_naming_the_value(change, message):
    """`solve` raises InputError (a ValueError) whose message names the bad value."""
    kw = {"W": GOOD.W, "n": GOOD.n, "v": GOOD.v, "mu": GOOD.mu, "e": GOOD.e} | change
    with pytest.raises(InputError) as err:
        solve(**kw)
    assert isinstance(err.value, ValueError)
    assert message in str(err.value)


def test_solve_batch_masks_bad_rows_with_nan():
    """Bad rows come back invalid with NaN and code -1; good rows equal `solve`; no raise."""
    f = GOOD
    rows = [
        (f.W, f.n, f.v, f.mu, f.e),  # good
        (f.W, f.n, -f.v, f.mu, f.e),  # separating
        (f.W, f.n, f.v, -1.0, f.e),  # mu < 0
        (f.W, f.n, f.v, f.mu, 1.5),  # e > 1
        (f.W, 1.01 * f.n, f.v, f.mu, f.e),  # not unit
        (f.W, np.array([np.nan, 1.0]), f.v, f.mu, f.e),  # not finite
        (-f.W, f.n, f.v, f.mu, f.e),  # not positive definite
        (f.W + np.array([[0.0, 1.0], [0.0, 0.0]]), f.n, f.v, f.mu, f.e),  # not symmetric
        (f.W, f.n, f.v, np.inf, f.e),  # mu infinite
        (fig3_instance("d").W, fig3_instance("d").n, fig3_instance("d").v, 0.3, 0.95),  # good
    ]
    W, n, v, mu, e = (np.stack([np.asarray(r[i], float) for r in rows]) for i in range(5))
    b = solve_batch(W, n, v, mu, e)
    np.testing.assert_array_equal(b.valid, [True] + [False] * 8 + [True])
    bad = ~b.valid
    assert np.all(np.isnan(b.impulse[bad])) and np.all(np.isnan(b.I_nr[bad]))
    assert np.all(np.isnan(b.dissipated_friction[bad]))
    assert np.all(b.sequence[bad] == -1) and np.all(b.final_mode[bad] == -1)
    for i in (0, 9):
        r = solve(W[i], n[i], v[i], mu[i], e[i])
        np.testing.assert_array_equal(b.impulse[i], r.impulse)
        assert SEQUENCES[b.sequence[i]] == r.sequence


def test_scalar_solve_is_bitwise_the_batch_kernel():
    """`solve` and `solve_batch` run the same formulas: identical numbers on 300 random rows."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(42), 300)
    for hyp in ("stronge", "poisson"):
        b = solve_batch(W, n, v, mu, e, hyp)
        for i in range(len(mu)):
            r = solve(W[i], n[i], v[i], mu[i], e[i], hyp)
            np.testing.assert_array_equal(r.impulse, b.impulse[i])
            assert (r.I_nr, r.I_nc, r.dissipated_friction, r.kinetic_after) == (
                b.I_nr[i], b.I_nc[i], b.dissipated_friction[i], b.kinetic_after[i])
            assert (r.sequence, r.final_mode) == (SEQUENCES[b.sequence[i]],
                                                  FINAL_MODES[b.final_mode[i]])


def test_solve_batch_broadcasts_leading_axes():
    """One W against a (3, 4) grid of velocities and per-column mu broadcasts to (3, 4)."""
    f = GOOD
    scale = np.linspace(0.5, 2.0, 12).reshape(3, 4)
    v = scale[..., None] * f.v
    mu = np.array([0.0, 0.3, 0.5, 1.0])
    b = solve_batch(f.W, f.n, v, mu, f.e)
    assert b.impulse.shape == (3, 4, 2) and b.sequence.shape == (3, 4) and b.valid.all()
    # the impulse is homogeneous of degree 1 in v^- (Theorem 5: determined by v^-)
    np.testing.assert_allclose(b.impulse / scale[..., None], np.broadcast_to(
        b.impulse[0, :, :] / scale[0, :, None], (3, 4, 2)), rtol=1e-12)


def test_point_velocity_is_rigid_motion():
    """u = v + omega r_perp is the velocity of a point at r on a body spinning at omega."""
    r = np.array([0.3, -0.2])
    u = point_velocity(np.array([1.0, 2.0]), 4.0, r)
    np.testing.assert_allclose(u, [1.0 + 4.0 * 0.2, 2.0 + 4.0 * 0.3])


def test_docs_fig3_table_is_current():
    """docs/impact.md holds the Fig. 3 table exactly as wambat.studies.impact_energy computes it."""
    from wambat.paths import REPO_ROOT
    from wambat.studies.impact_energy import fig3_markdown

    doc = (REPO_ROOT / "docs" / "impact.md").read_text(encoding="utf-8")
    assert fig3_markdown() in doc


def test_solve_raises_exactly_for_the_rows_solve_batch_rejects():
    """On rows with injected bad values (separating, mu < 0, e outside [0, 1], non-unit or
    non-finite n, asymmetric or indefinite W, inf/nan anywhere), `solve_batch` never raises
    and `solve` raises InputError exactly where `valid` is False."""
    rng = np.random.default_rng(42)
    N = 400
    W, n, v, mu, e = random_impacts(rng, N)
    kind = rng.integers(0, 10, N)
    W, n, v, mu, e = W.copy(), n.copy(), v.copy(), mu.copy(), e.copy()
    v[kind == 1] *= -1.0
    mu[kind == 2] = -rng.uniform(0.01, 1.0, (kind == 2).sum())
    e[kind == 3] = 1.0 + rng.uniform(0.01, 1.0, (kind == 3).sum())
    n[kind == 4] *= 1.0 + rng.choice([-1, 1], ((kind == 4).sum(), 1)) * 1e-6
    W[kind == 5, 0, 1] += 1e-3 * np.abs(W[kind == 5]).max(axis=(1, 2))
    W[kind == 6] *= -1.0
    v[kind == 7, 0] = np.nan
    W[kind == 8, 1, 1] = np.inf
    b = solve_batch(W, n, v, mu, e)
    assert not b.valid[(kind >= 1) & (kind <= 8)].any()
    assert b.valid[(kind == 0) | (kind == 9)].all()
    for i in range(N):
        if b.valid[i]:
            assert solve(W[i], n[i], v[i], mu[i], e[i]).I_nr == b.I_nr[i]
        else:
            with pytest.raises(InputError):
                solve(W[i], n[i], v[i], mu[i], e[i])


def test_blocked_large_batches_equal_small_batches():
    """Batches beyond one block (CHUNK rows) give bitwise the results of small batches, for
    a 2-D batch shape with a broadcast scalar e and invalid rows scattered through it."""
    from wambat.model.impact.closed_form import CHUNK

    rng = np.random.default_rng(42)
    N = 2 * CHUNK + 123
    W, n, v, mu, _ = random_impacts(rng, N)
    v[rng.random(N) < 0.02] *= -1.0  # some separating rows
    shape = (3, N // 3)
    N = 3 * (N // 3)
    W, n, v, mu = W[:N], n[:N], v[:N], mu[:N]
    big = solve_batch(W.reshape(shape + (2, 2)), n.reshape(shape + (2,)),
                      v.reshape(shape + (2,)), mu.reshape(shape), 0.7)
    assert big.impulse.shape == shape + (2,) and big.sequence.dtype == np.int8
    assert 0 < (~big.valid).sum() < 0.05 * N
    for lo in range(0, N, 1000):
        sl = slice(lo, lo + 1000)
        small = solve_batch(W[sl], n[sl], v[sl], mu[sl], 0.7)
        for name in ("valid", "impulse", "I_nr", "I_ns", "sequence", "final_mode",
                     "dissipated_friction", "kinetic_after", "rate_initial"):
            np.testing.assert_array_equal(getattr(big, name).reshape((N,) + getattr(
                small, name).shape[1:])[sl], getattr(small, name), err_msg=name)


def test_exactly_singular_W_is_rejected():
    """W = u u^T (exactly singular, positive semi-definite) is not a valid impact: the
    contact-frame determinant a c - b^2 may round to a tiny positive number, so validity
    also needs det W > 0 from W's entries (before: 764 of these 2000 rows passed as valid)."""
    rng = np.random.default_rng(42)
    N = 2000
    u = rng.integers(1, 20, (N, 2)).astype(float)
    W = u[:, :, None] * u[:, None, :]
    th = rng.uniform(0.0, 2.0 * np.pi, N)
    n = np.stack((np.cos(th), np.sin(th)), axis=-1)
    t = np.stack((n[:, 1], -n[:, 0]), axis=-1)
    v = -n + rng.normal(size=(N, 1)) * t
    b = solve_batch(W, n, v, 0.5, 0.5)
    assert not b.valid.any() and np.all(np.isnan(b.impulse))
    for i in range(0, N, 100):
        with pytest.raises(InputError, match="must be positive definite"):
            solve(W[i], n[i], v[i], 0.5, 0.5)
    # the same rows made definite by a small diagonal are valid
    assert solve_batch(W + 1e-3 * np.eye(2), n, v, 0.5, 0.5).valid.all()


def test_fig3_outcomes_hold_under_the_literal_unit_density_reading():
    """The caption's masses are not those of equal-density laminae (see the geometry test);
    with equal densities (m = A, sigma = J_c: W scales, the outcomes are scale-free) the
    five instances give the same sequences and final modes as with the printed masses."""
    from wambat.model.impact import inverse_inertia_free

    area_o, _, j_o = polygon_properties(PENTAGON)
    area_b, j_b = ellipse_properties()
    for label in FIG3_LABELS:
        f = fig3_instance(label)
        W = inverse_inertia_free(area_o, area_o * j_o, f.r_o, area_b, area_b * j_b, f.r_b)
        assert not np.allclose(W / W[0, 0], f.W / f.W[0, 0], rtol=1e-2)  # a different W shape
        r = solve(W, f.n, f.v, f.mu, f.e)
        assert (r.sequence, r.final_mode) == FIG3_EXPECTED[label]
