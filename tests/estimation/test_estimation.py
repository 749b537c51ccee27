"""Tests of wambat.estimation: the flight EKF (Appendix D), the hybrid estimator (Section 3.2),
its convergence test (Algorithm 1 line 6) and the online e_d, e_m (Section 9.1).

Synthetic flights (wambat.sim.synthetic): accurate integration of eq. (35) with the
Table 2 coefficients, throws of 5-8 m/s across ~4 m, N(0, R) noise with R = 1.11e-5 m² at
142 fps.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import chi2

from wambat.errors import InputError, StateError, WambatError
from wambat.estimation import (
    ConvergenceCriterion,
    EKFSettings,
    FlightEKF,
    FrameStatus,
    HybridEstimator,
    HybridSettings,
    flight_derivatives,
    initial_state,
    propagate,
)
from wambat.model.flight import acceleration, acceleration_jacobian, simulate_reference
from wambat.sim.synthetic import synthetic_flight
from wambat.studies.online_coefficients import track_coefficients

TABLE2 = {"pingpong": (0.1064, 0.0149), "dumbbell": (0.0738, 0.0016), "square": (0.0353, 0.0002)}
OBJECTS = list(TABLE2)
R = 1.11e-5


def settings_for(name, **ekf):
    e_d, e_m = TABLE2[name]
    return HybridSettings(ekf=EKFSettings(e_d=e_d, e_m=e_m, **ekf), track_spin=name != "pingpong")


def run(est, flight, frames):
    out = []
    for k in range(frames):
        out.append(est.update(flight.t[k], flight.z[k], flight.angle[k]))
    return out


# ----------------------------------------------------------------------------- dynamics


def test_derivatives_match_flight_dynamics_and_finite_differences():
    """χ of eq. (89) equals wambat.model.flight.acceleration; N of eq. (91) equals
    acceleration_jacobian and, for the augmented state, central differences of χ."""
    rng = np.random.default_rng(42)
    for _ in range(20):
        x = np.concatenate([rng.normal(size=2), rng.uniform(-8, 8, 2), [0.07, 0.002]])
        w = rng.uniform(-15, 15)
        dx, _ = flight_derivatives(x[:4], np.zeros((4, 4)), w, 0.07, 0.002)
        np.testing.assert_allclose(dx[2:], acceleration(x[2:4], w, 0.07, 0.002), atol=1e-13)
        _, dP = flight_derivatives(x[:4], np.eye(4), w, 0.07, 0.002)  # Ṗ = N + Nᵀ at P = I
        J = acceleration_jacobian(x[2:4], w, 0.07, 0.002)
        np.testing.assert_allclose(dP[2:, 2:], J + J.T, atol=1e-12)
        # augmented state: with P = e_j e_jᵀ, Ṗ[:, j] = N[:, j] (twice on the diagonal)
        E = np.eye(6)
        for j in range(6):
            h = 1e-6
            fd = (flight_derivatives(x + h * E[j], np.zeros((6, 6)), w, 0, 0)[0]
                  - flight_derivatives(x - h * E[j], np.zeros((6, 6)), w, 0, 0)[0]) / (2 * h)
            col = flight_derivatives(x, np.outer(E[j], E[j]), w, 0, 0)[1][:, j]
            col[j] /= 2.0
            np.testing.assert_allclose(col, fd, atol=1e-7)


def test_rk4_propagation_against_a_fine_reference():
    """One 142-fps frame by the default RK4 (one step) matches solve_ivp (rtol 1e-13) to
    1e-10 m in the state and 1e-9 relative in P; a 0.3 s prediction matches
    simulate_reference to 1e-6 m with the shared 0.05 s step (measured 4.0e-7 m) and to
    1e-8 m with 0.01 s steps (6e-10 m)."""
    x = np.array([3.0, -0.3, -6.5, 3.5])
    w, e_d, e_m = 12.0, 0.1064, 0.0149
    for P in (np.eye(4) * 100.0, np.diag([1e-5, 1e-5, 1e-3, 1e-3])):
        def rhs(_, y):
            dx, dP = flight_derivatives(y[:4], y[4:].reshape(4, 4), w, e_d, e_m)
            return np.concatenate([dx, dP.ravel()])

        dt = 1.0 / 142.0
        ref = solve_ivp(rhs, (0, dt), np.concatenate([x, P.ravel()]), method="DOP853",
                        rtol=1e-13, atol=1e-15).y[:, -1]
        xx, PP = propagate(x, P, dt, w, e_d, e_m)
        assert np.max(np.abs(xx - ref[:4])) < 1e-10
        assert np.max(np.abs(PP - ref[4:].reshape(4, 4))) < 1e-9 * np.max(np.abs(PP))
    p_ref, v_ref = simulate_reference(x[:2], x[2:], w, e_d, e_m, np.array([0.3]))
    xx, _ = propagate(x, np.eye(4), 0.3, w, e_d, e_m)
    assert np.max(np.abs(xx[:2] - p_ref[0])) < 1e-6 and np.max(np.abs(xx[2:] - v_ref[0])) < 1e-6
    xx, _ = propagate(x, np.eye(4), 0.3, w, e_d, e_m, max_step=0.01)
    assert np.max(np.abs(xx[:2] - p_ref[0])) < 1e-8 and np.max(np.abs(xx[2:] - v_ref[0])) < 1e-8


def test_propagation_is_the_predictors_rk4():
    """The EKF's state propagation is the RK4 predictor's step (issue 11): the same positions
    and velocities bit for bit over 0.27 s (6 steps of 0.045 s), spin and drag on."""
    from wambat.model.flight import rk4

    x = np.array([3.0, -0.3, -6.5, 3.5])
    xx, _ = propagate(x, np.eye(4), 0.27, 12.0, 0.1064, 0.0149)
    p, v = rk4(x[:2], x[2:], 12.0, 0.1064, 0.0149, np.array([0.27]))
    assert np.array_equal(xx[:2], p[0]) and np.array_equal(xx[2:], v[0])


def test_initial_state_recovers_a_gravity_parabola():
    """The five-frame least squares with gravity known returns (p₁, v₁) exactly for noise-free
    gravity-only positions, even at irregular times."""
    t = np.array([0.01, 0.017, 0.025, 0.031, 0.04])
    p1, v1 = np.array([3.3, -0.5]), np.array([-6.0, 3.0])
    tau = t - t[0]
    z = p1 + v1 * tau[:, None] - 0.5 * 9.81 * np.stack([0 * tau, tau**2], axis=1)
    x0, res = initial_state(t, z)
    np.testing.assert_allclose(x0, np.concatenate([p1, v1]), atol=1e-10)
    assert np.max(np.abs(res)) < 1e-12


# ----------------------------------------------------------------------------- statistics


@pytest.fixture(scope="module")
def sweep():
    """200 seeded flights (the three objects in turn), 40 frames each, through the hybrid
    estimator; errors and covariances after 30 and 40 frames (estimates 29 and 39)."""
    rng = np.random.default_rng(42)
    rows = []
    for i in range(200):
        name = OBJECTS[i % 3]
        fl = synthetic_flight(rng, *TABLE2[name], object_name=name, n_frames=40, spin_decay=None)
        est = run(HybridEstimator(settings_for(name)), fl, 40)
        rows.append({"e30": est[29].position - fl.p[29], "P30": est[29].covariance,
                     "x30": np.concatenate([est[29].position, est[29].velocity])
                     - np.concatenate([fl.p[29], fl.v[29]]),
                     "v40": np.linalg.norm(est[39].velocity - fl.v[39]),
                     "nis": [e.nis for e in est if np.isfinite(e.nis)]})
    return rows


def test_position_consistency_after_30_frames(sweep):
    """Consistency over 200 flights: after 30 frames each coordinate's position error lies
    within 3σ of the EKF's own covariance in ≥ 97 % of flights (measured 100 % / 99.5 %),
    and the mean 4-D NEES lies inside the two-sided 99 % χ² band of 200 flights (measured
    4.17)."""
    e = np.array([r["e30"] for r in sweep])
    sig = np.sqrt(np.array([np.diag(r["P30"])[:2] for r in sweep]))
    inside = np.abs(e) <= 3.0 * sig
    assert np.all(inside.mean(axis=0) >= 0.97)
    nees = np.array([r["x30"] @ np.linalg.solve(r["P30"], r["x30"]) for r in sweep])
    lo, hi = chi2.ppf([0.005, 0.995], 4 * 200) / 200
    assert lo <= nees.mean() <= hi


def test_velocity_within_5_cm_per_s_after_40_frames(sweep):
    """After 40 frames (estimate 39) the velocity error |v̂ - v| over 200 flights: 95th
    percentile below 5 cm/s (measured 1.45 cm/s) and every flight below 5 cm/s (measured max
    1.80 cm/s)."""
    v = np.array([r["v40"] for r in sweep])
    assert np.percentile(v, 95) < 0.05
    assert v.max() < 0.05


def test_innovations_are_chi2(sweep):
    """The normalized innovations squared average 2 (2 measured coordinates): the mean over
    all ~7000 gated-in frames lies within 2 ± 0.15."""
    nis = np.concatenate([r["nis"] for r in sweep])
    assert nis.size > 6000
    assert nis.mean() == pytest.approx(2.0, abs=0.15)


def test_irregular_frames_stay_consistent():
    """Frame times with 20 % jitter (irregular intervals): mean 2-D position NEES at frame 40
    over 60 flights within the 99 % χ² band."""
    rng = np.random.default_rng(42)
    nees = []
    for i in range(60):
        name = OBJECTS[i % 3]
        fl = synthetic_flight(rng, *TABLE2[name], object_name=name, n_frames=40, spin_decay=None,
                              frame_jitter=0.2)
        e = run(HybridEstimator(settings_for(name)), fl, 40)[-1]
        d = e.position - fl.p[39]
        nees.append(d @ np.linalg.solve(e.covariance[:2, :2], d))
    lo, hi = chi2.ppf([0.005, 0.995], 2 * 60) / 60
    assert lo <= np.mean(nees) <= hi


# ----------------------------------------------------------------------------- bad input


@pytest.fixture()
def flight():
    return synthetic_flight(np.random.default_rng(7), *TABLE2["dumbbell"], n_frames=60)


def twin(flight, frames):
    est = HybridEstimator(settings_for("dumbbell"))
    run(est, flight, frames)
    return est


def test_outlier_is_gated_and_counted(flight):
    """A measurement 5 cm off at frame 30 is refused (NIS ≫ gate), counted, and leaves the
    state equal to a prediction-only step."""
    a, b = twin(flight, 30), twin(flight, 30)
    ea = a.update(flight.t[30], flight.z[30] + [0.05, 0.0], flight.angle[30])
    eb = b.update(flight.t[30], None, flight.angle[30])
    assert ea.status is FrameStatus.GATED and ea.nis > 100
    assert ea.counters.gated == 1 and ea.counters.updates == 30
    np.testing.assert_array_equal(ea.position, eb.position)
    np.testing.assert_array_equal(ea.covariance, eb.covariance)
    nxt = a.update(flight.t[31], flight.z[31], flight.angle[31])
    assert nxt.status is FrameStatus.UPDATED


@pytest.mark.parametrize("bad, status, counter", [
    ([math.nan, 0.2], FrameStatus.REJECTED_NONFINITE, "rejected_nonfinite"),
    ([math.inf, 0.2], FrameStatus.REJECTED_NONFINITE, "rejected_nonfinite"),
    ([9.0, 0.0], FrameStatus.REJECTED_OUTSIDE, "rejected_outside"),
])
def test_nan_and_out_of_field_never_reach_the_filter(flight, bad, status, counter):
    """NaN / inf / out-of-field positions are refused and counted; the state is exactly the
    prediction-only one."""
    s = settings_for("dumbbell", field=(-0.6, 3.6, -1.1, 1.1))
    a, b = HybridEstimator(s), HybridEstimator(s)
    run(a, flight, 20)
    run(b, flight, 20)
    ea = a.update(flight.t[20], np.array(bad), flight.angle[20])
    eb = b.update(flight.t[20], None, flight.angle[20])
    assert ea.status is status and getattr(ea.counters, counter) == 1
    np.testing.assert_array_equal(ea.position, eb.position)
    np.testing.assert_array_equal(ea.covariance, eb.covariance)


def test_in_view_predicate_refuses_unseen_positions(flight):
    """A camera-visibility predicate (here: x > 1 m) refuses positions it rejects as
    out-of-field, and a predicate that raises ValueError counts as "not seen"."""
    def in_view(p):
        if p[1] > 5.0:
            raise ValueError("cannot project")
        return p[0] > 1.0

    est = HybridEstimator(settings_for("dumbbell"), in_view=in_view)
    run(est, flight, 20)
    e = est.update(flight.t[20], [0.5, 0.0], flight.angle[20])
    assert e.status is FrameStatus.REJECTED_OUTSIDE
    e = est.update(flight.t[21], [2.0, 6.0], flight.angle[21])
    assert e.status is FrameStatus.REJECTED_OUTSIDE and e.counters.rejected_outside == 2


def test_missing_frames_are_prediction_only(flight):
    """Frames 20-29 without detection: status PREDICTED, position σ grows, the error at
    frame 29 stays within 3σ, and filtering resumes at frame 30."""
    est = HybridEstimator(settings_for("dumbbell"))
    run(est, flight, 20)
    sig = []
    for k in range(20, 30):
        e = est.update(flight.t[k], None, None)
        assert e.status is FrameStatus.PREDICTED
        sig.append(e.position_sigma.max())
    assert np.all(np.diff(sig) > 0)
    assert np.all(np.abs(e.position - flight.p[29]) <= 3 * e.position_sigma)
    assert e.counters.predictions_only == 10 and e.spin_counters.missing == 10
    assert est.update(flight.t[30], flight.z[30], flight.angle[30]).status is FrameStatus.UPDATED


def test_non_increasing_time_is_ignored(flight):
    est = twin(flight, 20)
    before = est.ekf.x
    e = est.update(flight.t[19], flight.z[19], flight.angle[19])
    assert e.status is FrameStatus.REJECTED_TIME and e.counters.rejected_time == 1
    np.testing.assert_array_equal(est.ekf.x, before)


def test_outlier_among_the_first_frames_is_dropped(flight):
    """A 5 cm outlier among the first five frames is dropped from the initial fit; the filter
    initialises one frame later and is as accurate at frame 30 (within 1 mm of the clean run)."""
    z = flight.z.copy()
    z[2] += [0.0, 0.05]
    est = HybridEstimator(settings_for("dumbbell"))
    status = [est.update(flight.t[k], z[k], flight.angle[k]).status for k in range(6)]
    assert status[:5] == [FrameStatus.INITIALIZING] * 5 and status[5] is FrameStatus.UPDATED
    for k in range(6, 30):
        e = est.update(flight.t[k], z[k], flight.angle[k])
    clean = run(HybridEstimator(settings_for("dumbbell")), flight, 30)[-1]
    assert np.max(np.abs(e.position - clean.position)) < 1e-3


def test_lost_track_resets(flight):
    """Six refused positions in a row (the object 'jumps' 0.3 m) restart the filter, which
    then re-initialises on the new track."""
    est = twin(flight, 20)
    statuses = [est.update(flight.t[k], flight.z[k] + [0.3, 0.0], None).status
                for k in range(20, 32)]
    assert statuses[:5] == [FrameStatus.GATED] * 5 and statuses[5] is FrameStatus.RESET
    assert FrameStatus.UPDATED in statuses[6:]
    assert est.ekf.counters.resets == 1


# ----------------------------------------------------------------------------- convergence


def test_convergence_flips_at_a_sensible_frame():
    """At the paper's noise the flag flips after 19-22 frames (0.13-0.15 s; the paper starts
    0.14-0.17 s after the throw) for every object, never before `min_updates`, and stays on."""
    rng = np.random.default_rng(42)
    for i in range(9):
        name = OBJECTS[i % 3]
        fl = synthetic_flight(rng, *TABLE2[name], object_name=name, n_frames=60)
        flags = [e.converged for e in run(HybridEstimator(settings_for(name)), fl, 60)]
        first = flags.index(True) + 1
        assert 15 <= first <= 22, (name, first)
        assert all(flags[first - 1:])


def test_convergence_refuses_an_inconsistent_filter():
    """With the true noise 3× the R the filter assumes (NIS ≈ 18), the NIS condition keeps
    the flag off although the covariance is small."""
    rng = np.random.default_rng(42)
    fl = synthetic_flight(rng, *TABLE2["pingpong"], object_name="pingpong", n_frames=40,
                          noise=9 * R)
    est = run(HybridEstimator(settings_for("pingpong", gate_chi2=1e9)), fl, 40)[-1]
    assert not est.converged and est.convergence.failing == ("nis",)
    assert est.convergence.nis_mean > est.convergence.nis_limit


def test_convergence_needs_the_spin_for_the_dumbbell(flight):
    """Without any angle the dumbbell never converges (ω unknown); the ball does not need one."""
    est = HybridEstimator(settings_for("dumbbell"))
    for k in range(40):
        e = est.update(flight.t[k], flight.z[k], None)
    assert not e.converged and "min_spin_frames" in e.convergence.failing


# ----------------------------------------------------------------------------- predict, options


def test_prediction_ahead_is_consistent():
    """predict(t*) 0.1 s after frame 45, 90 flights (decaying spin): the mean 2-D NEES of the
    predicted position lies inside the 99 % χ² band (measured ≈ 1.9), ≥ 95 % of the
    coordinates are within 3σ, and ω is within 1 rad/s in ≥ 95 % of the spinning flights."""
    rng = np.random.default_rng(42)
    nees, inside, w_ok = [], [], []
    for i in range(90):
        name = OBJECTS[i % 3]
        fl = synthetic_flight(rng, *TABLE2[name], object_name=name, n_frames=60)
        est = HybridEstimator(settings_for(name))
        run(est, fl, 45)
        pred = est.predict(fl.t[58])
        d = pred.position - fl.p[58]
        nees.append(d @ np.linalg.solve(pred.covariance[:2, :2], d))
        inside.append(np.abs(d) <= 3 * np.sqrt(np.diag(pred.covariance)[:2]))
        if name != "pingpong":
            w_ok.append(abs(pred.omega - fl.omega[58]) < 1.0)
    lo, hi = chi2.ppf([0.005, 0.995], 2 * 90) / 90
    assert lo <= np.mean(nees) <= hi
    assert np.all(np.mean(inside, axis=0) >= 0.95)
    assert np.mean(w_ok) >= 0.95


def test_predict_with_the_flight_predictors():
    """predict(t*) by default equals wambat.model.flight's "rk4" predictor for the ball (ω = 0) to
    1e-7 m; the paper's closed form (37)-(38) differs from it by < 2 mm over 0.1 s; an unknown
    name raises InputError listing the valid ones."""
    fl = synthetic_flight(np.random.default_rng(3), *TABLE2["pingpong"], object_name="pingpong",
                          n_frames=40)
    est = HybridEstimator(settings_for("pingpong"))
    run(est, fl, 30)
    t_star = fl.t[29] + 0.1
    ours, rk4 = est.predict(t_star), est.predict(t_star, predictor="rk4")
    closed = est.predict(t_star, predictor="closed_form")
    assert np.max(np.abs(ours.position - rk4.position)) < 1e-7
    assert np.max(np.abs(ours.velocity - rk4.velocity)) < 1e-6
    assert np.max(np.abs(ours.position - closed.position)) < 2e-3
    np.testing.assert_array_equal(ours.covariance, closed.covariance)
    with pytest.raises(InputError, match="predictor = 'spline' is not one of"):
        est.predict(t_star, predictor="spline")


def test_process_noise_restores_consistency_under_a_wrong_drag_constant():
    """Filter e_d = 0.7 × true: without process noise the 4-D NEES at frame 47 is ≫ 4
    (overconfident); q = 0.1 m²/s³ brings it to ≲ 4 at the cost of velocity accuracy when
    the model is right (measured in docs/estimation.md)."""
    def mean_nees(scale, q):
        rng = np.random.default_rng(42)
        out = []
        for i in range(30):
            name = OBJECTS[i % 3]
            e_d, e_m = TABLE2[name]
            fl = synthetic_flight(rng, e_d, e_m, object_name=name, n_frames=47, spin_decay=None)
            s = HybridSettings(ekf=EKFSettings(e_d=scale * e_d, e_m=e_m, process_noise=q),
                               track_spin=name != "pingpong")
            e = run(HybridEstimator(s), fl, 47)[-1]
            d = np.concatenate([e.position - fl.p[46], e.velocity - fl.v[46]])
            out.append(d @ np.linalg.solve(e.covariance, d))
        return np.mean(out)

    assert mean_nees(0.7, 0.0) > 100.0
    assert mean_nees(0.7, 0.1) < 4.5
    assert mean_nees(1.0, 0.0) < 5.5


def test_online_coefficients_converge():
    """The augmented EKF (Section 9.1) estimates the dumbbell's e_d within 5 % (median over
    10 flights) after 85 frames, starting from a prior 0.05 ± 0.05, and its σ shrinks."""
    rng = np.random.default_rng(42)
    err, sig = [], []
    for _ in range(10):
        fl = synthetic_flight(rng, *TABLE2["dumbbell"], n_frames=85, spin_decay=None)
        tr = track_coefficients(fl, settings_for("dumbbell", estimate_coefficients=True))
        err.append(abs(tr.e_d[-1] / TABLE2["dumbbell"][0] - 1.0))
        sig.append((tr.sigma_e_d[10], tr.sigma_e_d[-1]))
    assert np.median(err) < 0.05
    assert all(s1 < 0.3 * s0 for s0, s1 in sig)


# ----------------------------------------------------------------------------- settings


def test_from_config_uses_table2_and_camera():
    s = HybridSettings.from_config("square", process_noise=0.01)
    assert s.ekf.e_d == 0.0353 and s.ekf.e_m == 0.0002
    assert s.ekf.measurement_noise == 1.11e-5 and s.ekf.process_noise == 0.01
    assert s.track_spin and not HybridSettings.from_config("pingpong").track_spin


def test_settings_validation_messages():
    with pytest.raises(InputError, match="measurement_noise = -1.0 must be > 0"):
        EKFSettings(measurement_noise=-1.0)
    with pytest.raises(InputError, match="process_noise = -0.1 must be >= 0"):
        EKFSettings(process_noise=-0.1)
    with pytest.raises(InputError, match="field = .* min < max"):
        EKFSettings(field=(1.0, 0.0, -1.0, 1.0))
    with pytest.raises(InputError, match="nis_probability = 2.0 must lie in"):
        ConvergenceCriterion(nis_probability=2.0)


def test_wrong_measurement_shape_raises(flight):
    with pytest.raises(InputError, match=r"measurement .*has shape \(3,\), expected shape \(2\)"):
        HybridEstimator(settings_for("dumbbell")).update(0.0, [1.0, 2.0, 3.0], None)


def test_predict_before_initialisation_raises(flight):
    est = HybridEstimator(settings_for("dumbbell"))
    e = est.update(flight.t[0], flight.z[0], flight.angle[0])
    assert not e.initialized and e.status is FrameStatus.INITIALIZING
    assert np.all(np.isnan(e.position))
    with pytest.raises(StateError, match="not initialized"):
        est.predict(0.1)
    with pytest.raises(StateError, match="not initialized"):
        FlightEKF().predict(0.1)
    assert issubclass(StateError, RuntimeError) and issubclass(StateError, WambatError)


def test_plot_estimate_command(tmp_path, capsys):
    """`wambat plot estimate --json` writes a PNG and prints the summary: converged at frame
    19, final position error below 3 mm and velocity error below 2 cm/s, no refused input."""
    import json

    from wambat.cli import main

    out = tmp_path / "estimate.png"
    assert main(["plot", "estimate", "--object", "dumbbell", "--seed", "1", "--out", str(out),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["converged_at_frame"] == 19
    assert summary["position_error_mm"]["final"] < 3.0
    assert summary["velocity_error_cm_s"]["final"] < 2.0
    assert summary["counters"]["gated"] == 0 and summary["spin_counters"]["accepted"] == 99
    try:  # too few frames: exit status 2 (argparse's own exit or main's return)
        code = main(["plot", "estimate", "--frames", "3", "--out", str(out)])
    except SystemExit as err:
        code = err.code
    assert code == 2


def test_measured_topspin_flights_need_the_online_coefficients(tmp_path):
    """On the 15 measured topspin ping-pong flights (tests/data/real-ball-flights, 179 Hz, no
    angles), the paper's filter with Table 2's e_d and no Magnus term gates many frames and
    restarts (measured: 94 gated, 15 resets), while the filter estimating e_d and e_m·ω online
    never restarts, has mean NIS < 2 and predicts 0.1 s ahead of frame 60 within 5 mm (median;
    measured 2.7 mm)."""
    from wambat.paths import TEST_DATA_DIR
    from wambat.studies.estimation_studies import real_flight_study

    (tmp_path / "mn5008_topspin.hdf5").symlink_to(
        TEST_DATA_DIR / "real-ball-flights" / "mn5008_topspin.hdf5")  # only this flight class
    res = real_flight_study(directory=tmp_path)["classes"]["mn5008_topspin"]
    assert res["table2"]["resets"] >= 5 and res["table2"]["gated"] >= 50
    assert res["online"]["resets"] == 0 and res["online"]["nis_mean"] < 2.0
    assert res["online"]["prediction"]["60"]["error_mm_median"] < 5.0



# ----------------------------------------------------------------------------- launch prior


def _pingpong_flight(seed=3):
    return synthetic_flight(np.random.default_rng(seed), *TABLE2["pingpong"],
                            object_name="pingpong")


def test_an_initial_prior_replaces_the_five_frame_fit():
    """A tight prior (mean, covariance) on (p, v, e_d, e_m) at the first frame is where the
    filter starts: with the true state and σ = 1e-5 its estimate after the five initial frames
    stays within 0.1 mm and 1 mm/s of the truth, while the five-frame fit alone is ~1 mm off."""
    f = _pingpong_flight()
    e_d, e_m = TABLE2["pingpong"]
    truth = (*f.p[0], *f.v[0], e_d, e_m)
    prior = (truth, tuple(map(tuple, np.eye(6) * 1e-10)))
    ekf = EKFSettings(e_d=e_d, e_m=e_m, estimate_coefficients=True, initial_prior=prior)
    est = HybridEstimator(HybridSettings(ekf=ekf, track_spin=False))
    plain = HybridEstimator(HybridSettings(ekf=replace(ekf, initial_prior=None),
                                           track_spin=False))
    for k in range(5):
        e = est.update(f.t[k], f.z[k], None)
        e_plain = plain.update(f.t[k], f.z[k], None)
    assert e.initialized and e_plain.initialized
    assert np.linalg.norm(e.position - f.p[4]) < 1e-4
    assert np.linalg.norm(e.velocity - f.v[4]) < 1e-3
    assert np.linalg.norm(e_plain.velocity - f.v[4]) > 10 * np.linalg.norm(e.velocity - f.v[4])


@pytest.mark.parametrize("prior, needle", [
    (((0.0,) * 4, tuple(map(tuple, np.eye(4)))), "(4,)"),              # 6 states augmented
    (((0.0,) * 6, tuple(map(tuple, -np.eye(6)))), "positive definite"),
    (((math.nan,) + (0.0,) * 5, tuple(map(tuple, np.eye(6)))), "finite"),
    ("prior", "must be (mean, covariance)"),
])
def test_a_bad_initial_prior_is_refused_naming_it(prior, needle):
    with pytest.raises(InputError) as exc:
        EKFSettings(estimate_coefficients=True, initial_prior=prior)
    assert needle in str(exc.value)
