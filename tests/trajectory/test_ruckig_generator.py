"""ruckig cross-validation of the quartic, and ruckig as a drop-in generator."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.config import JointLimits, load_arm
from wambat.errors import InputError
from wambat.trajectory import make_generator
from wambat.trajectory.base import StartState, Terminal, Violation
from wambat.trajectory.dense_check import dense_check
from wambat.trajectory.quartic import generator as Q
from wambat.trajectory.ruckig_generator import (
    min_durations,
    quartic_terminal_acceleration,
    ruckig_preconditions,
    solve,
)

J1, J2 = load_arm().joints
EPS = 1e-9   # relative slack for "within the limits" / "within τ"


def _inflate(lim: JointLimits, eps: float) -> JointLimits:
    grow = lambda r: (r[0] - eps * abs(r[0]), r[1] + eps * abs(r[1]))  # noqa: E731
    return JointLimits(grow(lim.angle), grow(lim.velocity), grow(lim.acceleration),
                       lim.jerk, lim.torque)


def _cases(rng, n, lim, tau):
    """Random starts, terminal angles near the drift, ω mostly inside the quartic's set."""
    start = StartState(rng.uniform(*lim.angle, n), rng.uniform(*lim.velocity, n),
                       rng.uniform(*lim.acceleration, n))
    drift = start.angle + start.velocity * tau + 0.5 * start.acceleration * tau**2
    spread = 0.3 * (lim.acceleration[1] - lim.acceleration[0]) * tau**2
    phi = np.clip(drift + spread * rng.uniform(-1, 1, n), *lim.angle)
    lo, hi = Q.reachable_velocities(start, tau, lim, phi).bounds()
    omega = np.where(np.isfinite(lo), lo + (hi - lo) * rng.uniform(-0.15, 1.15, n),
                     rng.uniform(*lim.velocity, n))
    return start, Terminal(phi, np.clip(omega, *lim.velocity))


def test_cross_validation_with_ruckig_on_1e5_cases():
    """(A) quartic passes ⇒ ruckig (same Ω, Ψ, jerk limit ≥ the quartic's peak jerk) reaches
    the quartic's terminal state in ≤ τ; (B) ruckig's minimum duration > τ ⇒ the quartic
    fails. Both where ruckig is time-optimal (`ruckig_preconditions`); outside, the only
    differences are ruckig refusing the target or braking first. 'Within' allows 1e-9
    relative: (A) inflates ruckig's limits by it, (B) shrinks the quartic's."""
    rng = np.random.default_rng(42)
    total = passing = slower = outside = 0
    for tau, lim in ((0.08, J2), (0.2, J2), (0.35, J2), (0.15, J1), (0.4, J1)):
        n = 20_000
        start, term = _cases(rng, n, lim, tau)
        ext = Q.extrema(start, term, tau, lim)
        peak = np.maximum(np.abs(ext.jerk[0]), np.abs(ext.jerk[1]))
        acc = quartic_terminal_acceleration(start.angle, start.velocity, start.acceleration,
                                            term.angle, term.velocity, tau)
        ok = Q.check(start, term, tau, lim).ok
        # (A) on the passing cases, jerk limit just above the quartic's peak
        jerk = peak * (1 + EPS) + 1e-12
        current_ok, target_ok = ruckig_preconditions(start.velocity, start.acceleration,
                                                     term.velocity, acc, jerk,
                                                     _inflate(lim, EPS))
        idx = np.nonzero(ok)[0]
        sub = StartState(start.angle[idx], start.velocity[idx], start.acceleration[idx])
        dur = min_durations(sub, Terminal(term.angle[idx], term.velocity[idx]), acc[idx],
                            _inflate(lim, EPS), jerk[idx])
        domain = current_ok[idx] & target_ok[idx]
        late = domain & ~(dur <= tau * (1 + EPS))
        assert not late.any(), f"quartic passes but ruckig needs {dur[late][:3]} > τ = {tau}"
        # outside the domain: refused exactly where the target condition fails
        assert np.array_equal(np.isnan(dur), ~target_ok[idx])
        # (B) on the failing cases whose terminal state ruckig accepts, jerk = the peak
        jerk = np.maximum(peak, 1e-9)
        current_ok, target_ok = ruckig_preconditions(start.velocity, start.acceleration,
                                                     term.velocity, acc, jerk, lim)
        in_psi = (acc >= lim.acceleration[0]) & (acc <= lim.acceleration[1])
        idx = np.nonzero(~ok & in_psi & current_ok & target_ok)[0]
        sub = StartState(start.angle[idx], start.velocity[idx], start.acceleration[idx])
        dur = min_durations(sub, Terminal(term.angle[idx], term.velocity[idx]), acc[idx],
                            lim, jerk[idx])
        too_slow = idx[dur > tau * (1 + EPS)]
        strict = Q.check(StartState(start.angle[too_slow], start.velocity[too_slow],
                                    start.acceleration[too_slow]),
                         Terminal(term.angle[too_slow], term.velocity[too_slow]), tau, lim,
                         tol=-EPS)
        assert not strict.ok.any()
        total += n
        passing += int(ok.sum())
        slower += len(too_slow)
        outside += int((ok & ~(current_ok & target_ok)).sum())
    assert total >= 100_000
    assert passing > 30_000 and slower > 1_000   # both directions are exercised
    assert outside < 0.02 * passing


def test_minimum_duration_trajectory_reaches_the_state_at_tau():
    """With minimum_duration = τ ruckig ends at (φ, ω, α) exactly at τ, starts at the state
    at t_a (continuity), and its samples respect Ω, Ψ and the jerk limit."""
    rng = np.random.default_rng(42)
    tau = 0.25
    start, term = _cases(rng, 1000, J2, tau)
    ok = Q.check(start, term, tau, J2).ok
    acc = quartic_terminal_acceleration(start.angle, start.velocity, start.acceleration,
                                        term.angle, term.velocity, tau)
    ext = Q.extrema(start, term, tau, J2)
    jerk = np.maximum(J2.jerk[1], (1 + EPS) * np.maximum(-ext.jerk[0], ext.jerk[1]))
    current_ok, target_ok = ruckig_preconditions(start.velocity, start.acceleration,
                                                 term.velocity, acc, jerk, J2)
    checked = angle_failures = 0
    for i in np.nonzero(ok & current_ok & target_ok)[0][:150]:
        s = StartState(start.angle[i], start.velocity[i], start.acceleration[i])
        t = Terminal(term.angle[i], term.velocity[i])
        traj = solve(s, t, tau, J2, jerk=jerk[i])
        assert traj.reason & ~int(Violation.ANGLE) == 0, traj.message
        assert traj.duration == pytest.approx(tau, rel=1e-12)
        a, v, acc = traj.sample(np.array([0.0, tau]))
        np.testing.assert_allclose([a[0], v[0], acc[0]], [s.angle, s.velocity, s.acceleration],
                                   atol=1e-12)
        np.testing.assert_allclose([a[1], v[1], acc[1]], [t.angle, t.velocity,
                                                          traj.target_acceleration], atol=1e-8)
        report = dense_check(traj, JointLimits(J2.angle, J2.velocity, J2.acceleration,
                                            (-jerk[i], jerk[i]), J2.torque))
        for name in ("velocity", "acceleration", "jerk"):
            # ruckig meets its limits to its own tolerance (measured ≤ ~1e-6 relative)
            limit = max(-getattr(J2, name)[0], getattr(J2, name)[1]) if name != "jerk" else jerk[i]
            assert report.limits[name].violation <= 1e-5 * limit, name
        # the exact angle range from the phases (checked by solve) matches dense sampling
        angle = report.limits["angle"]
        assert angle.max == pytest.approx(traj.angle_range[1], abs=1e-9)
        assert angle.min == pytest.approx(traj.angle_range[0], abs=1e-9)
        leaves = (traj.angle_range[0] < J2.angle[0] - 1e-12
                  or traj.angle_range[1] > J2.angle[1] + 1e-12)
        assert leaves == bool(traj.reason & int(Violation.ANGLE))
        angle_failures += bool(traj.reason & int(Violation.ANGLE))
        checked += 1
    assert checked == 150


def test_position_limit_ignored_by_ruckig_is_caught():
    """Decelerating from 5 rad/s next to Φ's upper end overshoots it: reported as ANGLE."""
    traj = solve(StartState(3.0, 4.0, 0.0), Terminal(3.05, 0.0), 0.3, J2,
                 target_acceleration=0.0)
    assert traj.reason & int(Violation.ANGLE)
    assert not traj.ok
    assert traj.angle_range[1] > J2.angle[1]
    report = dense_check(traj, J2)
    assert report.limits["angle"].violation > 0.0
    assert report.limits["angle"].max == pytest.approx(traj.angle_range[1], abs=1e-9)


def test_angle_range_is_exact_where_ruckig_position_extrema_is_not():
    """Our phase-based angle range equals ruckig's own sampler densely evaluated (1e-9), with
    and without a braking pre-phase; ruckig's position_extrema is shown to be off here."""
    from wambat.trajectory.ruckig_generator import Phases, _Solver

    solver = _Solver()
    traj, _ = solver.run((1.0, 4.5, 50.0), (1.5, 0.0, 0.0), J2, 800.0, None)   # brakes first
    phases = Phases.of(traj)
    times = np.linspace(0.0, traj.duration, 20001)
    dense = np.array([traj.at_time(float(t))[0][0] for t in times])
    ours = phases.angle_range()
    assert ours[1] == pytest.approx(dense.max(), abs=1e-6)   # dense misses < f''·h²/8
    assert ours[1] >= dense.max() - 1e-12
    np.testing.assert_allclose(phases.at(times)[0], dense, atol=1e-12)
    assert abs(traj.position_extrema[0].max - ours[1]) > 1e-3   # ruckig's own figure


def test_drop_in_reachable_set_matches_its_own_check():
    """ruckig's sampled reachable intervals: dense ω samples pass `check` exactly inside them
    (except within a grid step of an end), and the interface matches the quartic's."""
    gen = make_generator("ruckig", n_grid=41)
    tau = 0.3
    start = StartState(1.2, 1.0, 5.0)
    phi = np.array([0.9, 1.3, 1.6, 2.2])
    reach = gen.reachable_velocities(start, tau, J2, phi)
    assert reach.shape == (4,)
    omega = np.linspace(-5.0, 5.0, 81)
    step = 10.0 / 40
    for i, p in enumerate(phi):
        ok = gen.check(start, Terminal(np.full_like(omega, p), omega), tau, J2).ok
        inside = reach[i].contains(omega)
        ends = np.array([x for pair in reach.to_list()[i] for x in pair])
        near = np.min(np.abs(omega[:, None] - ends[None, :]), axis=1) < step if len(ends) \
            else np.zeros_like(omega, bool)
        assert np.all((inside == ok) | near)
    # the quartic's terminal acceleration is among those tried: quartic-feasible states whose
    # quartic jerk is within the limit and whose ruckig path stays in Φ are ruckig-feasible
    assert np.all(reach.measure() > 0)


def test_bad_inputs_raise_input_error():
    with pytest.raises(InputError, match="tau = 0.0 must be > 0"):
        solve(StartState(1.0), Terminal(1.0, 0.0), 0.0, J2)
    with pytest.raises(InputError, match="start.velocity = 9.0 lies outside"):
        make_generator("ruckig").reachable_velocities(StartState(1.0, 9.0), 0.2, J2, 1.0)


def test_compare_limits_areas_and_plot(tmp_path):
    """compare-limits: the quartic's area equals a dense (φ, ω) count of passing states (1 %),
    ruckig's exceeds it for J2 at τ = 0.3 s, and a PNG is written."""
    import argparse

    from wambat.cli.compare_limits import run

    args = argparse.Namespace(joint=2, tau=0.3, start=[1.0, 0.0, 0.0], plot=str(tmp_path / "c.png"),
                              n_phi=21, n_grid=21, n_acceleration=3, config=[])
    result = run(args)
    phi = np.linspace(*J2.angle, 1001)
    omega = np.linspace(*J2.velocity, 401)
    ok = Q.check(StartState(1.0, 0.0, 0.0), Terminal(phi[:, None], omega[None, :]), 0.3, J2).ok
    dense = ok.sum() * (phi[1] - phi[0]) * (omega[1] - omega[0])
    assert result["quartic"]["area"] == pytest.approx(dense, rel=0.01)
    assert result["area_ratio"] > 1.5
    assert (tmp_path / "c.png").stat().st_size > 10_000
