"""The paper's quartic (59): coefficients (92)-(96), exact checks (60)-(64), reachable sets."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.trajectory import GENERATORS, make_generator
from wambat.trajectory.base import JointLimits, StartState, Terminal
from wambat.trajectory.dense_check import dense_check
from wambat.trajectory.quartic import generator as Q
from wambat.trajectory.quartic import reachable as QR
from wambat.trajectory.roots import root_candidates

# the paper's J2 ranges (Fig. 7(b)); no jerk limit: the quartic checks only (60)
J2 = JointLimits((-0.9, 3.1), (-5.0, 5.0), (-60.0, 60.0), (-np.inf, np.inf), (-27.0, 27.0))
J1 = JointLimits((-0.429, 3.571), (-1.6, 1.6), (-8.0, 8.0), (-np.inf, np.inf), (-84.0, 84.0))


def _random_starts(rng, n, lim):
    return StartState(rng.uniform(*lim.angle, n), rng.uniform(*lim.velocity, n),
                      rng.uniform(*lim.acceleration, n))


def test_coefficients_meet_the_five_boundary_conditions():
    """θ(0) = φ_a, θ̇(0) = ω_a, θ̈(0) = ψ_a, θ(τ) = φ, θ̇(τ) = ω to 1e-12, relative to the size
    of the polynomial's terms (the sums cancel large terms when τ is short)."""
    rng = np.random.default_rng(42)
    n = 1000
    start = _random_starts(rng, n, J2)
    term = Terminal(rng.uniform(-0.9, 3.1, n), rng.uniform(-5, 5, n))
    for tau in (0.01, 0.1, 0.7):
        c = Q.coefficients(start, term, tau)
        powers = tau ** np.arange(5)
        angle_terms = c * powers
        velocity_terms = c[:, 1:] * np.arange(1, 5) * powers[:4]
        traj = Q.plan(start, term, tau, J2)
        a0, v0, c0 = traj.sample(np.array([0.0]))
        a1, v1, _ = traj.sample(np.array([tau]))
        assert np.all(a0[:, 0] == start.angle) and np.all(v0[:, 0] == start.velocity)
        assert np.all(c0[:, 0] == start.acceleration)
        scale_a = np.sum(np.abs(angle_terms), axis=1)
        scale_v = np.sum(np.abs(velocity_terms), axis=1)
        assert np.all(np.abs(angle_terms.sum(axis=1) - term.angle) <= 1e-12 * scale_a)
        assert np.all(np.abs(velocity_terms.sum(axis=1) - term.velocity) <= 1e-12 * scale_v)
        assert np.all(np.abs(a1[:, 0] - term.angle) <= 1e-12 * scale_a)
        assert np.all(np.abs(v1[:, 0] - term.velocity) <= 1e-12 * scale_v)


def test_coefficients_match_a_linear_solve():
    """Eqs. (95), (96) equal the solution of the two terminal conditions solved numerically."""
    rng = np.random.default_rng(42)
    pa, wa, sa, p, w, tau = rng.uniform(-1, 1, 6) * [1, 3, 20, 1, 3, 0] + [0, 0, 0, 0, 0, 0.3]
    c = Q.coefficients(StartState(pa, wa, sa), Terminal(p, w), tau)
    A = np.array([[tau**3, tau**4], [3 * tau**2, 4 * tau**3]])
    rhs = np.array([p - pa - wa * tau - sa / 2 * tau**2, w - wa - sa * tau])
    np.testing.assert_allclose(c[3:], np.linalg.solve(A, rhs), rtol=1e-12)
    np.testing.assert_allclose(c[:3], [pa, wa, sa / 2], rtol=1e-15)


@pytest.mark.parametrize("degree", [2, 3, 4])
def test_closed_form_roots_match_numpy(degree):
    """Every real root np.roots finds is among the closed-form candidates (1e-9)."""
    rng = np.random.default_rng(42)
    c = rng.normal(size=(3000, degree + 1))
    # a few with (near) double roots and tiny leading coefficients
    c[:300, -1] *= 1e-10
    r = np.stack(root_candidates(list(c.T)), axis=-1)
    worst = 0.0
    for i in range(len(c)):
        ref = np.roots(c[i, ::-1])
        for x in ref[(np.abs(ref.imag) < 1e-9) & (np.abs(ref.real) < 10)].real:
            worst = max(worst, np.nanmin(np.abs(r[i] - x)) / (1 + abs(x)))
    assert worst < 1e-7


def test_stationarity_polynomial_truncation_is_exact():
    """The dropped coefficients of D = P′B − (P − L)B′ vanish for random P (built-in check)."""
    rng = np.random.default_rng(42)
    for free in ("velocity", "angle"):
        B = np.array(QR._BASIS[free])
        for k in range(3):
            lowest, degree = QR._STATIONARY[k]
            P = [x for x in rng.normal(size=5 - k)]
            D = np.array([float(x) for x in QR.stationarity_polynomial(P, B, 0.7)])
            kept = np.zeros(len(D), bool)
            kept[lowest:lowest + degree + 1] = True
            assert np.max(np.abs(D[~kept])) <= 1e-12 * np.max(np.abs(D))
            B = np.polynomial.polynomial.polyder(B)


def test_exact_check_agrees_with_dense_validator_on_1e5_cases():
    """Exact (60)-(64) pass/fail equals dense sampling (10 kHz + refinement) on 10⁵ cases;
    a disagreement is allowed only within 1e-9 of a limit."""
    rng = np.random.default_rng(42)
    total = disagreements = passes = 0
    for tau in np.linspace(0.01, 0.04, 10):
        n = 10_000
        lim = J2 if tau < 0.025 else J1
        start = _random_starts(rng, n, lim)
        # terminal angles near where the start state drifts, so that many quartics pass
        drift = start.angle + start.velocity * tau + 0.5 * start.acceleration * tau**2
        spread = 0.5 * (lim.acceleration[1] - lim.acceleration[0]) * tau**2
        phi = drift + spread * rng.uniform(-1.0, 1.0, n)
        lo, hi = Q.reachable_velocities(start, tau, lim, phi).bounds()
        # mostly near or inside the passing set, the rest anywhere
        near = lo + (hi - lo) * rng.uniform(-0.1, 1.1, n)
        omega = np.where(np.isfinite(near) & (rng.uniform(size=n) < 0.8), near,
                         rng.uniform(*lim.velocity, n) * 1.05)
        term = Terminal(phi, omega)
        exact = Q.check(start, term, tau, lim)
        ext = Q.extrema(start, term, tau, lim)
        report = dense_check(Q.plan(start, term, tau, lim), lim, rate_hz=10_000)
        differ = exact.ok != report.ok
        margin = np.full(n, np.inf)
        for name in ("angle", "velocity", "acceleration"):
            l, h = getattr(lim, name)
            vmin, vmax = getattr(ext, name)
            margin = np.minimum(margin, np.minimum(np.abs(vmin - l), np.abs(vmax - h)))
            # the extremes themselves agree (relative to the limit or the value)
            r = report.limits[name]
            scale = max(abs(l), abs(h))
            assert np.all(np.abs(r.max - vmax) < 1e-9 * np.maximum(scale, np.abs(vmax)))
            assert np.all(np.abs(r.min - vmin) < 1e-9 * np.maximum(scale, np.abs(vmin)))
        assert np.all(margin[differ] <= 1e-9)
        total += n
        disagreements += int(differ.sum())
        passes += int(exact.ok.sum())
    assert total >= 100_000
    assert passes > 20_000   # the sample has teeth: many passing and many failing cases
    assert total - passes > 20_000


@pytest.mark.parametrize("tau", [0.05, 0.2, 0.6])
def test_reachable_velocities_contain_exactly_the_passing_states(tau):
    """Dense ω grid per φ: membership in the interval equals the exact check, except next to
    an interval end (within one grid step)."""
    rng = np.random.default_rng(42)
    n = 200
    for lim in (J1, J2):
        start = _random_starts(rng, n, lim)
        drift = start.angle + start.velocity * tau + 0.5 * start.acceleration * tau**2
        spread = 0.5 * (lim.acceleration[1] - lim.acceleration[0]) * tau**2
        phi = np.where(rng.uniform(size=n) < 0.8, drift + spread * rng.uniform(-1.0, 1.0, n),
                       rng.uniform(lim.angle[0] - 0.1, lim.angle[1] + 0.1, n))
        reach = Q.reachable_velocities(start, tau, lim, phi)
        omega = np.linspace(lim.velocity[0] * 1.1, lim.velocity[1] * 1.1, 1201)
        step = omega[1] - omega[0]
        term = Terminal(phi[:, None], omega[None, :])
        s2 = StartState(start.angle[:, None], start.velocity[:, None],
                        start.acceleration[:, None])
        ok = Q.check(s2, term, tau, lim).ok
        inside = np.stack([reach.contains(np.full(n, w)) for w in omega], axis=-1)
        lo, hi = reach.bounds()
        near_end = (np.abs(omega[None, :] - lo[:, None]) < step) | \
            (np.abs(omega[None, :] - hi[:, None]) < step)
        assert np.all((inside == ok) | near_end)
        assert ok.any() and (~ok).any()
        # the reachable set never exceeds Ω (eq. (58))
        assert np.all(reach.lo[np.isfinite(reach.lo)] >= lim.velocity[0] - 1e-12)


def test_reachable_angles_contain_exactly_the_passing_states():
    """The reverse set (φ for given ω) against a dense φ grid, as above."""
    rng = np.random.default_rng(42)
    n, tau = 200, 0.15
    start = _random_starts(rng, n, J2)
    omega = rng.uniform(-5.2, 5.2, n)
    reach = Q.reachable_angles(start, tau, J2, omega)
    phi = np.linspace(-1.0, 3.2, 1501)
    step = phi[1] - phi[0]
    s2 = StartState(start.angle[:, None], start.velocity[:, None], start.acceleration[:, None])
    ok = Q.check(s2, Terminal(phi[None, :], omega[:, None]), tau, J2).ok
    inside = np.stack([reach.contains(np.full(n, p)) for p in phi], axis=-1)
    lo, hi = reach.bounds()
    near_end = (np.abs(phi - lo[:, None]) < step) | (np.abs(phi - hi[:, None]) < step)
    assert np.all((inside == ok) | near_end)
    assert ok.sum() > 1000


def test_interval_ends_are_on_the_limit():
    """At an end of the reachable interval the quartic touches a limit (to 1e-9)."""
    rng = np.random.default_rng(42)
    n, tau = 500, 0.2
    start = _random_starts(rng, n, J2)
    phi = rng.uniform(-0.9, 3.1, n)
    lo, hi = Q.reachable_velocities(start, tau, J2, phi).bounds()
    keep = np.isfinite(lo) & (hi > lo)
    for end in (lo, hi):
        ext = Q.extrema(StartState(start.angle[keep], start.velocity[keep],
                                   start.acceleration[keep]), Terminal(phi[keep], end[keep]),
                        tau, J2)
        gap = np.full(keep.sum(), np.inf)
        for name in ("angle", "velocity", "acceleration"):
            l, h = getattr(J2, name)
            vmin, vmax = getattr(ext, name)
            gap = np.minimum(gap, np.minimum(np.abs(vmin - l), np.abs(vmax - h)) / max(-l, h))
            assert np.all(vmin >= l - 1e-9 * abs(l)) and np.all(vmax <= h + 1e-9 * abs(h))
        assert np.all(gap < 1e-9)


def test_generator_registry_and_interface():
    """GENERATORS["quartic"] implements the interface; an unknown key lists the valid ones."""
    gen = make_generator("quartic")
    assert gen.name == "quartic"
    r = gen.reachable_velocities(StartState(1.0), 0.3, J2, np.array([1.0, 1.5]))
    assert r.shape == (2,) and np.all(r.measure() > 0)
    assert gen.check(StartState(1.0), Terminal(1.0, 0.0), 0.3, J2).ok
    with pytest.raises(InputError, match="valid: mpc, quartic, ruckig"):
        GENERATORS["cubic"]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"tau": 0.0}, "tau = 0.0 must be > 0"),
    ({"tau": -1.0}, "tau = -1.0 must be > 0"),
    ({"start": StartState(np.nan)}, "start.angle = nan must be finite"),
    ({"start": StartState(0.0, np.inf)}, "start.velocity = inf must be finite"),
    ({"start": StartState(3.5)}, "start.angle = 3.5 lies outside the joint range"),
    ({"start": StartState(0.0, 0.0, 61.0)}, "start.acceleration = 61.0 lies outside"),
    ({"limits": JointLimits((1.0, 0.5), (-5, 5), (-60, 60), (-1, 1), (-1, 1))},
     r"limits.angle = \[1.0, 0.5\] must have min < max"),
    ({"limits": JointLimits((-1, 1), (5, 5), (-60, 60), (-1, 1), (-1, 1))},
     r"limits.velocity = \[5.0, 5.0\] must have min < max"),
    ({"terminal": Terminal(np.nan, 0.0)}, "terminal.angle = nan must be finite"),
])
def test_bad_inputs_raise_input_error_naming_the_value(kwargs, message):
    args = {"start": StartState(0.5), "terminal": Terminal(1.0, 0.0), "tau": 0.2,
            "limits": J2} | kwargs
    with pytest.raises(InputError, match=message):
        Q.check(args["start"], args["terminal"], args["tau"], args["limits"])
    if "terminal" not in kwargs:
        with pytest.raises(ValueError, match=message):
            Q.reachable_velocities(args["start"], args["tau"], args["limits"], 1.0)


@pytest.mark.parametrize("start", [StartState(1.1, 0.0, 0.0), StartState(0.0, 0.0, 0.0),
                                   StartState(1.0, 2.0, -20.0), StartState(2.5, -4.0, 30.0)])
def test_reachable_width_is_concave_in_phi_on_round_grids(start):
    """The passing set is convex in (φ, ω) (an intersection of half-planes), so its width per
    φ is concave on its support: no isolated gaps, also at round values of φ where a
    stationarity root lands exactly on t* (a former bug at φ = 0.6)."""
    phi = np.linspace(-0.9, 3.1, 2001)
    for tau in (0.1, 0.3, 0.5):
        w = Q.reachable_velocities(start, tau, J2, phi).measure()
        support = np.nonzero(w > 0)[0]
        inner = np.arange(support[0] + 1, support[-1])
        assert np.all(w[inner] > 0)
        assert np.all(w[inner] >= 0.5 * (w[inner - 1] + w[inner + 1]) - 1e-9)


def test_check_one_agrees_with_the_vectorized_check():
    """The plain-float single-state check returns the same Violation flags as `check`."""
    rng = np.random.default_rng(42)
    n, tau = 20_000, 0.2
    start = _random_starts(rng, n, J2)
    drift = start.angle + start.velocity * tau + 0.5 * start.acceleration * tau**2
    phi = drift + rng.uniform(-1.2, 1.2, n)
    lo, hi = Q.reachable_velocities(start, tau, J2, phi).bounds()
    omega = np.where(np.isfinite(lo), lo + (hi - lo) * rng.uniform(-0.2, 1.2, n),
                     rng.uniform(-5, 5, n))
    ref = Q.check(start, Terminal(phi, omega), tau, J2).reason
    one = np.array([Q.check_one(start.angle[i], start.velocity[i], start.acceleration[i],
                                phi[i], omega[i], tau, J2) for i in range(n)])
    assert np.array_equal(ref, one)
    assert 0.1 < np.mean(ref == 0) < 0.9


def _degenerate_and_random_cases(rng, lim, n_random):
    """Starts, τ and given values: random ones plus the round-number and on-limit cases the
    tests above cover (starts exactly on an angle, velocity or acceleration limit, tangential
    starts, given values on a limit and on round grids)."""
    starts, given, taus = [], [], []
    for tau in (0.01, 0.05, 0.2, 0.6):
        s = _random_starts(rng, n_random, lim)
        drift = s.angle + s.velocity * tau + 0.5 * s.acceleration * tau**2
        spread = 0.5 * (lim.acceleration[1] - lim.acceleration[0]) * tau**2
        phi = np.where(rng.uniform(size=n_random) < 0.7,
                       drift + spread * rng.uniform(-1.0, 1.0, n_random),
                       rng.uniform(lim.angle[0] - 0.1, lim.angle[1] + 0.1, n_random))
        starts.append(np.stack([s.angle, s.velocity, s.acceleration], -1))
        given.append(phi)
        taus.append(np.full(n_random, tau))
        # round grids and limits: every combination of these starts and given values
        ends = [lim.angle, lim.velocity, lim.acceleration]
        grid = [np.unique(np.r_[e, 0.0, 0.5 * e[0], 0.5 * e[1], 1.0]) for e in ends]
        grid = [g[(g >= e[0]) & (g <= e[1])] for g, e in zip(grid, ends, strict=True)]
        combos = np.array(np.meshgrid(*grid, indexing="ij")).reshape(3, -1).T
        values = np.r_[np.linspace(lim.angle[0], lim.angle[1], 9), 0.0, 0.6, 1.1]
        starts.append(np.repeat(combos, len(values), axis=0))
        given.append(np.tile(values, len(combos)))
        taus.append(np.full(len(combos) * len(values), tau))
    return np.concatenate(starts), np.concatenate(given), np.concatenate(taus)


@pytest.mark.parametrize("free", ["velocity", "angle"])
def test_compiled_backend_equals_the_numpy_reference(free):
    """The numba kernel gives the NumPy reference's intervals to 1e-12 (relative, ≥ 1) and the
    same empty/non-empty pattern, on ≥ 10⁴ random and degenerate cases per joint, also with
    its root pruning off (then bit-for-bit the pruned result)."""
    rng = np.random.default_rng(42)
    total = nonempty = 0
    for lim in (J1, J2):
        st, given, taus = _degenerate_and_random_cases(rng, lim, 3000)
        if free == "angle":   # the given value is ω
            given = np.where(rng.uniform(size=len(given)) < 0.5, given * 2.0,
                             rng.uniform(lim.velocity[0] * 1.05, lim.velocity[1] * 1.05,
                                         len(given)))
        fn = Q.reachable_velocities if free == "velocity" else Q.reachable_angles
        for tau in np.unique(taus):
            sel = taus == tau
            start = StartState(st[sel, 0], st[sel, 1], st[sel, 2])
            ref = fn(start, tau, lim, given[sel], backend="numpy")
            jit = fn(start, tau, lim, given[sel], backend="numba")
            assert np.array_equal(np.isnan(ref.lo), np.isnan(jit.lo))
            assert np.array_equal(np.isnan(ref.hi), np.isnan(jit.hi))
            for a, b in ((ref.lo, jit.lo), (ref.hi, jit.hi)):
                both = ~np.isnan(a)
                assert np.all(np.abs(a[both] - b[both]) <= 1e-12 * np.maximum(1.0, np.abs(a[both])))
            old = QR.PRUNE_MARGIN
            try:
                QR.PRUNE_MARGIN = 0.0
                full = fn(start, tau, lim, given[sel], backend="numba")
            finally:
                QR.PRUNE_MARGIN = old
            np.testing.assert_array_equal(full.lo, jit.lo)
            np.testing.assert_array_equal(full.hi, jit.hi)
            total += int(sel.sum())
            nonempty += int((~np.isnan(ref.lo)).sum())
    assert total >= 10_000
    assert 0.1 * total < nonempty < 0.9 * total   # many non-empty and many empty sets


@pytest.mark.skipif(not QR._numba_installed(), reason="numba is not installed")
def test_compiled_reachable_sets_on_threads_equal_one_serial_pass():
    """`_reachable_jit.reachable_bounds` (the states in parts on numba's threads) gives
    bit for bit the intervals of one serial `reachable_range` over all states, with 1 and with
    all threads, for batches below and above SERIAL_BELOW (3, 1000 and 1001 states)."""
    import numba

    from wambat.trajectory.quartic import reachable_numba as RJ

    rng = np.random.default_rng(3)
    jit, tables = QR._kernel_tables("velocity")
    tau = 0.3
    lims = np.array([[v * tau**k for v in getattr(J2, name)]
                     for k, name in enumerate(("angle", "velocity", "acceleration"))])
    threads = numba.get_num_threads()
    for n in (3, 1000, 1001):
        flat = [rng.uniform(0, 2, n), rng.uniform(-3, 3, n), rng.uniform(-40, 40, n),
                rng.uniform(*J2.angle, n)]
        ref_lo, ref_hi = np.empty(n), np.empty(n)
        RJ.reachable_range(0, n, *flat, tau, lims, True, *tables, QR.ROUNDING, QR.SIDE_STEP,
                           QR.PRUNE_MARGIN, ref_lo, ref_hi)
        assert 0 < np.sum(~np.isnan(ref_lo)) < n or n == 3
        for count in (1, threads):
            numba.set_num_threads(count)
            try:
                lo, hi = np.empty(n), np.empty(n)
                RJ.reachable_bounds(*flat, tau, lims, True, *tables, QR.ROUNDING,
                                    QR.SIDE_STEP, QR.PRUNE_MARGIN, lo, hi)
            finally:
                numba.set_num_threads(threads)
            np.testing.assert_array_equal(lo, ref_lo)
            np.testing.assert_array_equal(hi, ref_hi)


def test_backend_names():
    """backend="auto" is the compiled path when numba imports; an unknown name raises
    InputError listing the valid ones."""
    from wambat.trajectory.quartic import reachable_numba as _reachable_jit
    assert Q.resolve_backend("auto") == ("numba" if _reachable_jit.available() else "numpy")
    assert QR._numba_installed() == _reachable_jit.available()
    with pytest.raises(InputError,
                       match="backend = 'fortran' is unknown; valid: auto, numba, numpy"):
        Q.reachable_velocities(StartState(1.0), 0.3, J2, 1.0, backend="fortran")
    r = Q.reachable_angles(StartState(1.0), 0.3, J2, np.array([[0.0, 1.0]]), backend="numba")
    assert r.shape == (1, 2) and np.all(r.measure() > 0)


@pytest.mark.skipif(not QR._numba_installed(), reason="numba is not installed")
@pytest.mark.parametrize("free", ["velocity", "angle"])
def test_compiled_batch_call_checks_its_inputs_in_one_pass(free, monkeypatch):
    """The planner's batch call (1-d float arrays of one length) checks its inputs in one
    compiled pass (`_reachable_jit.inputs_within`) instead of `validate_problem`: the
    intervals are bit for bit those of the general path (the same arrays as lists); a start
    outside its range, a NaN or inf anywhere, or a bad τ still raises the general path's
    error naming the value; limits given as ints or Fractions give the general path's
    intervals too."""
    fn = Q.reachable_velocities if free == "velocity" else Q.reachable_angles
    rng = np.random.default_rng(8)
    start = _random_starts(rng, 500, J2)
    given = rng.uniform(*(J2.angle if free == "velocity" else J2.velocity), 500)
    as_lists = StartState(start.angle.tolist(), start.velocity.tolist(),
                          start.acceleration.tolist())
    general = fn(as_lists, 0.3, J2, given.tolist(), backend="numba")
    calls = []
    real = QR.validate_problem
    monkeypatch.setattr(QR, "validate_problem", lambda *a: calls.append(a) or real(*a))
    fast = fn(start, 0.3, J2, given, backend="numba")
    assert not calls                      # the compiled checks passed
    np.testing.assert_array_equal(fast.lo, general.lo)
    np.testing.assert_array_equal(fast.hi, general.hi)
    name = "phi" if free == "velocity" else "omega"
    for field, index, value, message in (
            ("angle", 7, 3.5, "start.angle = 3.5 lies outside the joint range"),
            ("velocity", 0, np.nan, r"start.velocity = \[\s*nan .* must be finite"),
            ("acceleration", 499, -61.0, "start.acceleration = -61.0 lies outside"),
            ("given", 3, np.inf, f"{name} = .*must be finite"),
            ("given", 9, np.nan, f"{name} = .*must be finite")):
        bad = StartState(start.angle.copy(), start.velocity.copy(), start.acceleration.copy())
        values = given.copy()
        (values if field == "given" else getattr(bad, field))[index] = value
        with pytest.raises(InputError, match=message):
            fn(bad, 0.3, J2, values, backend="numba")
    with pytest.raises(InputError, match="tau = 0.0 must be > 0"):
        fn(start, 0.0, J2, given, backend="numba")
    with pytest.raises(InputError, match="tau = 'x' must be a number"):
        fn(start, "x", J2, given, backend="numba")
    assert len(calls) == 5   # the five the compiled check rejected went through the general
    # checks (a bad τ raises before, with the same message)
    # ranges of other number types, which validate_limits takes: the same intervals
    for lim in (JointLimits((-1, 4), (-5, 5), (-60, 60), (-np.inf, np.inf), (-27, 27)),
                JointLimits((Fraction(-9, 10), Fraction(31, 10)), (-5.0, 5.0),
                            (-60.0, 60.0), (-np.inf, np.inf), (-27.0, 27.0))):
        calls.clear()
        fast = fn(start, 0.3, lim, given, backend="numba")
        assert not calls
        general = fn(as_lists, 0.3, lim, given.tolist(), backend="numba")
        np.testing.assert_array_equal(fast.lo, general.lo)
        np.testing.assert_array_equal(fast.hi, general.hi)
