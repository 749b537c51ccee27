"""Bad frame times and prediction horizons on the estimator's real-time path (issue 12).

`HybridEstimator.update` never raises on a bad frame time and never stays stuck: a frame out of
order, not finite or implausibly far ahead (a stamp in ms among stamps in s) is refused with
status REJECTED_TIME and a reason naming the time, the state is left exactly as it was, and the
next good frame goes on from it. `predict(t*)` into the past or beyond the horizon is refused
with a status and a reason. Library calls outside the loop (`propagate`, `FlightEKF.predict`,
the settings) raise InputError naming the value. Every case asserts the result's reason or the
error's message.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wambat.errors import InputError
from wambat.estimation import (
    EKFSettings,
    FlightEKF,
    FrameStatus,
    HybridEstimator,
    HybridSettings,
    PredictionStatus,
    propagate,
)
from wambat.sim.synthetic import synthetic_flight

E_D, E_M = 0.0738, 0.0016  # Table 2 dumbbell
FLIGHT = synthetic_flight(np.random.default_rng(3), E_D, E_M, n_frames=45)
GOOD = 30  # frames of the clean run the cases are compared with


def estimator() -> HybridEstimator:
    return HybridEstimator(HybridSettings(ekf=EKFSettings(e_d=E_D, e_m=E_M)))


def feed(est: HybridEstimator, frames: range):
    e = None
    for k in frames:
        e = est.update(FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k])
    return e


def clean(frames: int = GOOD):
    est = estimator()
    return est, feed(est, range(frames))


def same_state(a, b) -> bool:
    return (np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
            and np.array_equal(a.covariance, b.covariance) and a.omega == b.omega)


def test_a_stamp_in_milliseconds_is_refused_and_the_next_frames_go_on():
    """Issue 12's case: after 20 good frames a frame stamped 140.8 (ms) is refused at once
    (no propagation over 140 s), the reason names it and the gap limit, and the following
    correct frames are corrected as if it had never come (bit for bit)."""
    ref_est, ref = clean()
    est = estimator()
    feed(est, range(20))
    bad = est.update(140.8, FLIGHT.z[20], FLIGHT.angle[20])
    assert bad.status is FrameStatus.REJECTED_TIME
    assert "t = 140.8 s" in bad.reason and "max_frame_gap = 0.5 s" in bad.reason
    assert bad.t == FLIGHT.t[19] and bad.counters.rejected_time == 1
    later = feed(est, range(20, GOOD))
    assert later.status is FrameStatus.UPDATED and later.reason == ""
    assert same_state(later, ref) and later.counters.updates == ref.counters.updates
    assert ref_est.predict(FLIGHT.t[40]).position.tolist() == \
        est.predict(FLIGHT.t[40]).position.tolist()


@pytest.mark.parametrize(("t_bad", "words"), [
    (-1.0, "is not after the last accepted frame"),
    (None, "is not after the last accepted frame"),        # a repeated time stamp
    (math.nan, "is not finite"),
    (math.inf, "is not finite"),
    (-math.inf, "is not finite"),
    (1e6, "more than max_frame_gap"),
    (1e300, "more than max_frame_gap"),
])
def test_bad_frame_times_are_refused_with_their_reason(t_bad, words):
    """Out of order, repeated, non-finite and far-ahead times after 25 frames: REJECTED_TIME,
    the reason names the time, the state is unchanged, and the next frames go on."""
    _, ref = clean()
    est = estimator()
    before = feed(est, range(25))
    t = FLIGHT.t[24] if t_bad is None else t_bad
    bad = est.update(t, FLIGHT.z[25], FLIGHT.angle[25])
    assert bad.status is FrameStatus.REJECTED_TIME and words in bad.reason
    assert repr(float(t)) in bad.reason
    assert same_state(bad, before)
    assert same_state(feed(est, range(25, GOOD)), ref)


def test_a_bad_time_during_initialisation_is_refused():
    """A ms stamp among the first five frames is refused; initialisation goes on with the
    good frames and the estimate equals the clean run's."""
    _, ref = clean()
    est = estimator()
    feed(est, range(2))
    bad = est.update(1e3 * FLIGHT.t[2], FLIGHT.z[2], FLIGHT.angle[2])
    assert bad.status is FrameStatus.REJECTED_TIME and "max_frame_gap" in bad.reason
    assert not bad.initialized
    assert same_state(feed(est, range(2, GOOD)), ref)


@pytest.mark.parametrize("shift", [5.0, -10.0])
def test_a_clock_that_really_jumps_restarts_the_filter(shift):
    """A clock jump (+5 s, or back to before the start) is not a stuck filter: two frames are
    refused, the third consistent one restarts the filter (RESET, reason says so), which then
    initialises on the new clock and tracks the flight again."""
    est = estimator()
    feed(est, range(20))
    statuses = []
    for k in range(20, 40):
        statuses.append(est.update(FLIGHT.t[k] + shift, FLIGHT.z[k], FLIGHT.angle[k]))
    assert [s.status for s in statuses[:2]] == [FrameStatus.REJECTED_TIME] * 2
    assert statuses[2].status is FrameStatus.RESET and "restarts" in statuses[2].reason
    last = statuses[-1]
    assert last.status is FrameStatus.UPDATED and last.initialized
    assert np.linalg.norm(last.position - FLIGHT.p[39]) < 5e-3
    assert last.counters.resets == 1 and last.counters.rejected_time == 3


def test_stamps_that_stay_in_milliseconds_are_each_refused():
    """Frames that all arrive in ms (5.6 'seconds' apart) never form a plausible clock: each is
    refused with its reason, none restarts the filter, and the estimate stays where it was."""
    est = estimator()
    before = feed(est, range(20))
    for k in range(20, 30):
        e = est.update(1e3 * FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k])
        assert e.status is FrameStatus.REJECTED_TIME and "max_frame_gap" in e.reason
        assert same_state(e, before)
    assert e.counters.resets == 0 and e.counters.rejected_time == 10


bad_times = st.one_of(
    st.floats(-1e9, -1e-9), st.floats(0.6, 1e12),
    st.sampled_from([math.nan, math.inf, -math.inf]))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.integers(6, GOOD - 1), bad_times, max_size=6))
def test_isolated_bad_times_anywhere_never_change_the_estimate(inserted):
    """Property: bad times inserted before any good frame (offset from the previous frame's
    time by -∞..-1 ns or 0.6 s..1e12 s, or non-finite) are each refused with a reason naming
    the time, counted, and the final estimate equals the clean run's bit for bit."""
    _, ref = clean()
    est = estimator()
    for k in range(GOOD):
        if k in inserted:
            t = inserted[k] if not math.isfinite(inserted[k]) else FLIGHT.t[k - 1] + inserted[k]
            if t > FLIGHT.t[k - 1] and t - FLIGHT.t[k - 1] <= 0.5:
                continue  # rounding put it inside the gap: not a bad time
            e = est.update(t, FLIGHT.z[k], FLIGHT.angle[k])
            assert e.status is FrameStatus.REJECTED_TIME and repr(float(t)) in e.reason
        e = est.update(FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k])
    assert same_state(e, ref)
    assert e.counters.frames - e.counters.rejected_time == GOOD


# ----------------------------------------------------------------------------- predict(t*)


@pytest.mark.parametrize(("dt", "status", "words"), [
    (-0.134, PredictionStatus.REFUSED_PAST, "is before the estimate's time"),
    (-1e-9, PredictionStatus.REFUSED_PAST, "is before the estimate's time"),
    (1.0 + 1e-9, PredictionStatus.REFUSED_HORIZON, "beyond max_horizon = 1.0 s"),
    (1e6, PredictionStatus.REFUSED_HORIZON, "beyond max_horizon = 1.0 s"),
    (math.inf, PredictionStatus.REFUSED_HORIZON, "beyond max_horizon"),
    (math.nan, PredictionStatus.REFUSED_HORIZON, "beyond max_horizon"),
])
def test_predictions_into_the_past_or_beyond_the_horizon_are_refused(dt, status, words):
    """Issue 12: predict(0.0) after frames up to 0.134 s no longer returns the 0.134 s state
    labelled 0.0, and predict(1e6) does not integrate for hours: both are refused, with NaN
    numbers, a status and a reason naming t*."""
    est, last = clean()
    t_star = last.t + dt
    pr = est.predict(t_star)
    assert pr.status is status and not pr.ok and words in pr.reason
    assert repr(float(t_star)) in pr.reason
    assert np.all(np.isnan(pr.position)) and np.all(np.isnan(pr.covariance))
    assert est.predict(last.t + 0.3).ok  # the estimator is unchanged by a refusal


@settings(max_examples=40, deadline=None)
@given(st.floats(-2.0, 3.0))
def test_predict_is_ok_exactly_inside_the_horizon(dt):
    """Property: predict(t + dt) is ok with finite numbers for 0 ≤ dt ≤ max_horizon and
    refused with the matching status otherwise."""
    est, last = clean(20)
    pr = est.predict(last.t + dt)
    t_star = last.t + dt
    if t_star < last.t:
        assert pr.status is PredictionStatus.REFUSED_PAST and "before" in pr.reason
    elif t_star - last.t <= 1.0:
        assert pr.ok and pr.reason == "" and np.all(np.isfinite(pr.position))
    else:
        assert pr.status is PredictionStatus.REFUSED_HORIZON and "max_horizon" in pr.reason


# ----------------------------------------------------------------------------- library calls


@pytest.mark.parametrize(("dt", "words"), [
    (1e6, r"dt = 1000000.0 s must lie in \[0, 2.0\]"),
    (-0.01, r"dt = -0.01 s must lie in"),
    (math.nan, r"dt = nan s must lie in"),
    (math.inf, r"dt = inf s must lie in"),
])
def test_propagate_refuses_intervals_no_flight_has(dt, words):
    with pytest.raises(InputError, match=words):
        propagate(np.zeros(4), np.eye(4), dt, 0.0, E_D, E_M)


@pytest.mark.parametrize(("t", "words"), [
    (-1.0, r"t = -1.0 s is before the estimate's time"),
    (1e6, r"dt = .* s must lie in \[0, 2.0\]"),
    (math.nan, r"t = nan"),
])
def test_flight_ekf_predict_refuses_bad_times(t, words):
    ekf = FlightEKF(EKFSettings(e_d=E_D, e_m=E_M))
    for k in range(10):
        ekf.step(FLIGHT.t[k], FLIGHT.z[k])
    with pytest.raises(InputError, match=words):
        ekf.predict(t)


@pytest.mark.parametrize(("make", "words"), [
    (lambda: EKFSettings(max_frame_gap=math.nan), "max_frame_gap = nan"),
    (lambda: EKFSettings(max_frame_gap=-0.1), "max_frame_gap = -0.1"),
    (lambda: EKFSettings(resync_frames=0), "resync_frames = 0 must be >= 1"),
    (lambda: HybridSettings(max_horizon=5.0), "max_horizon = 5.0"),
    (lambda: HybridSettings(max_horizon=math.nan), "max_horizon = nan"),
])
def test_time_settings_are_checked(make, words):
    with pytest.raises(InputError, match=words):
        make()


@pytest.mark.parametrize("variance", [0.0, -1e-6, math.nan, math.inf])
def test_a_bad_measurement_variance_is_refused_by_name(variance):
    est = estimator()
    with pytest.raises(InputError, match="variance = "):
        est.update(FLIGHT.t[0], FLIGHT.z[0], FLIGHT.angle[0], variance)


def test_a_per_frame_variance_is_the_measurement_noise_of_that_frame():
    """update(..., variance=R) equals the default run when R is the settings' R, and a
    variance 10 × larger on every frame gives a posterior covariance about 10 × larger (q = 0,
    diffuse P₀: P ∝ R; measured 10.0 ×)."""
    _, ref = clean()
    same, large = estimator(), estimator()
    for k in range(GOOD):
        a = same.update(FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k], 1.11e-5)
        b = large.update(FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k], 1.11e-4)
    assert same_state(a, ref)
    ratio = np.diag(b.covariance) / np.diag(ref.covariance)
    assert np.all((ratio > 9.0) & (ratio < 11.0))


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"t": 1j}, "t = 1j must be real, not complex"),
    ({"t": "0.1"}, "t = '0.1' must be"),
    ({"t": True}, "t = True must be"),
    ({"measurement": np.array([1.0 + 1.0j, 0.5])}, r"measurement .* must be real, not complex"),
    ({"measurement": ["1.0", "0.5"]}, r"measurement .* must be an array of numbers"),
    ({"measurement": np.array([True, False])}, r"measurement .* must be an array of numbers"),
    ({"measurement": np.zeros(3)}, r"measurement .* has shape \(3,\)"),
    ({"angle": "0.3"}, "angle = '0.3' must be"),
    ({"angle": 0.3j}, "angle = 0.3j must be real, not complex"),
    ({"angle": True}, "angle = True must be"),
])
def test_a_frame_of_the_wrong_type_is_a_callers_error_and_changes_nothing(kwargs, words):
    """Strings, bools and complex numbers are not silently read as numbers (float("0.1"),
    True as 1, a complex's real part): InputError naming the argument, and the estimator's
    state and counters are those of the clean run (nothing was half-applied)."""
    _, ref = clean()
    est = estimator()
    for k in range(GOOD):
        if k == 8:
            frame = {"t": FLIGHT.t[k], "measurement": FLIGHT.z[k], "angle": FLIGHT.angle[k]}
            frame.update(kwargs)
            with pytest.raises(InputError, match=words):
                est.update(frame["t"], frame["measurement"], frame["angle"])
        last = est.update(FLIGHT.t[k], FLIGHT.z[k], FLIGHT.angle[k])
    assert same_state(last, ref)
