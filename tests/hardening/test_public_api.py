"""Bad input at the public boundary (issue 12, "types and shapes"): one rule for numbers.

Every public number is a real, finite float of the documented shape: complex values raise
(not a ComplexWarning with the imaginary part dropped), strings and bools raise (not read as
0.5 or 1.0), arrays of another trailing shape raise (not their first components used), NaN
tolerances and limits raise (a NaN tolerance passed any trajectory), and batches beyond
`wambat.validate.MAX_BATCH` raise before memory is spent. Each case asserts the error type
(`InputError`, a `ValueError`) and that the message names the offending parameter.

Sub-families (the test ids say which): impact, arm, ik, flight, quartic, mpc, trajectory
(the other generators and checks), validate (the shared validators themselves).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.model.flight import closed_form, gravity_only, rk4, rk4_trajectory
from wambat.model.impact import solve, solve_batch
from wambat.trajectory import make_generator
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.dense_check import dense_check
from wambat.trajectory.mpc import ArmMpc, MpcGenerator, SwingQPSettings
from wambat.trajectory.quartic import QuarticGenerator, reachable_velocities
from wambat.trajectory.ready import ReadySettings
from wambat.trajectory.ruckig_generator import RuckigGenerator
from wambat.trajectory.torque import check_torque
from wambat.validate import MAX_BATCH, finite, finite_array, integer, limit_range, real_array

W = np.diag([1.0, 2.0])
N = np.array([0.0, 1.0])
V = np.array([0.3, -2.0])
LIMITS = JointLimits(angle=(-2.0, 2.0), velocity=(-5.0, 5.0), acceleration=(-50.0, 50.0),
                     jerk=(-2000.0, 2000.0), torque=(-80.0, 80.0))
START = StartState(0.1, 0.0, 0.0)
TERMINAL = Terminal(0.5, 1.0)
ARM_START = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
ARM_TERMINAL = np.array([[0.6, 1.0], [2.2, 4.0]])
HUGE = MAX_BATCH + 1
P0, V0 = np.array([0.0, 1.0]), np.array([2.0, 3.0])


def _huge(tail: tuple[int, ...], value: np.ndarray) -> np.ndarray:
    """A read-only view of HUGE copies of `value` (no memory spent)."""
    return np.broadcast_to(value, (HUGE,) + tail)


def _limits(**change: tuple[float, float]) -> JointLimits:
    fields = dict(angle=LIMITS.angle, velocity=LIMITS.velocity,
                  acceleration=LIMITS.acceleration, jerk=LIMITS.jerk, torque=LIMITS.torque)
    fields.update(change)
    return JointLimits(**fields)


class _Line:
    """A one-joint trajectory θ = 0.1 s for the dense check."""

    duration = 0.2

    def sample(self, s):
        s = np.asarray(s, dtype=float)
        return 0.1 * s, np.full_like(s, 0.1), np.zeros_like(s)

    def jerk(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))


# (id, call, pattern the message must match: it names the parameter and, where it has one,
# the value)
CASES: list[tuple[str, Callable[..., object], str]] = [
    # ---------------------------------------------------------------- impact
    ("impact-solve-mu-string", lambda arm: solve(W, N, V, "0.5", 0.5), r"mu = '0\.5'"),
    ("impact-solve-e-bool", lambda arm: solve(W, N, V, 0.3, True), r"e = True"),
    ("impact-solve-mu-complex", lambda arm: solve(W, N, V, 0.3 + 1j, 0.5), r"mu = .*complex"),
    ("impact-solve-e-nan", lambda arm: solve(W, N, V, 0.3, math.nan), r"e = nan must be finite"),
    ("impact-solve-W-complex", lambda arm: solve(W + 1j, N, V, 0.3, 0.5), r"W = .*complex"),
    ("impact-solve-n-complex", lambda arm: solve(W, N + 0.5j, V, 0.3, 0.5), r"n = .*complex"),
    ("impact-solve-v-strings", lambda arm: solve(W, N, ["0.3", "-2"], 0.3, 0.5), r"v = "),
    ("impact-solve-n-shape3", lambda arm: solve(W, [0.0, 1.0, 0.0], V, 0.3, 0.5),
     r"n has shape \(3,\)"),
    ("impact-batch-n-shape3", lambda arm: solve_batch(W, [0.0, 1.0, 0.0], V, 0.3, 0.5),
     r"n has shape \(3,\), expected trailing shape \(2\)"),
    ("impact-batch-W-3x3", lambda arm: solve_batch(np.eye(3), N, V, 0.3, 0.5),
     r"W has shape \(3, 3\), expected trailing shape \(2, 2\)"),
    ("impact-batch-v-shape1", lambda arm: solve_batch(W, N, [1.0], 0.3, 0.5),
     r"v has shape \(1,\)"),
    ("impact-batch-mu-string", lambda arm: solve_batch(W, N, V, "0.5", 0.5), r"mu = '0\.5'"),
    ("impact-batch-e-bool", lambda arm: solve_batch(W, N, V, 0.3, np.array([True])),
     r"e = array\(\[ True\]\)"),
    ("impact-batch-v-complex", lambda arm: solve_batch(W, N, V * 1j, 0.3, 0.5),
     r"v = .*complex"),
    ("impact-batch-no-broadcast", lambda arm: solve_batch(W, np.tile(N, (3, 1)),
                                                          np.tile(V, (4, 1)), 0.3, 0.5),
     r"n \(3, 2\), v \(4, 2\).*do not broadcast"),
    ("impact-batch-too-large", lambda arm: solve_batch(W, _huge((2,), N), V, 0.3, 0.5),
     rf"the impact batch has {HUGE} elements, more than the limit of {MAX_BATCH}"),
    # ---------------------------------------------------------------- arm
    ("arm-mass-matrix-nan", lambda arm: arm.mass_matrix([0.0, math.nan]), r"phi = .*finite"),
    ("arm-mass-matrix-complex", lambda arm: arm.mass_matrix([0.1j, 0.2]), r"phi = .*complex"),
    ("arm-mass-matrix-shape3", lambda arm: arm.mass_matrix([0.1, 0.2, 0.3]),
     r"phi has shape \(3,\)"),
    ("arm-inverse-dynamics-alpha-string", lambda arm: arm.inverse_dynamics(
        [0.1, 0.2], [0.0, 0.0], ["1", "2"]), r"alpha = "),
    ("arm-inverse-dynamics-omega-bool", lambda arm: arm.inverse_dynamics(
        [0.1, 0.2], [True, False], [0.0, 0.0]), r"omega = "),
    ("arm-forward-dynamics-tau-inf", lambda arm: arm.forward_dynamics(
        [0.1, 0.2], [0.0, 0.0], [math.inf, 0.0]), r"tau = .*finite"),
    ("arm-coriolis-omega-shape1", lambda arm: arm.coriolis([0.1, 0.2], [1.0]),
     r"omega has shape \(1,\)"),
    ("arm-contact-point-a-complex", lambda arm: arm.contact_point([0.1, 0.2], 0.1j, 1),
     r"a = .*complex"),
    ("arm-contact-velocity-offset-nan", lambda arm: arm.contact_velocity(
        [0.1, 0.2], [1.0, 1.0], 0.1, 1, offset=math.nan), r"offset = nan"),
    ("arm-normal-side-bool", lambda arm: arm.normal([0.1, 0.2], True), r"side = True"),
    ("arm-normal-side-string", lambda arm: arm.normal([0.1, 0.2], "1"), r"side = '1'"),
    ("arm-normal-side-complex", lambda arm: arm.normal([0.1, 0.2], 1 + 0j), r"side = \(1\+0j\)"),
    ("arm-on-bat-a-nan", lambda arm: arm.on_bat(math.nan, -1), r"a = nan must be finite"),
    ("arm-rnea-derivatives-shape", lambda arm: arm.reference.rnea_derivatives(
        np.zeros(2), np.zeros(2), np.zeros(2)), r"phi has shape \(2,\), expected shape"),
    # ---------------------------------------------------------------- ik
    ("ik-c-complex", lambda arm: arm.inverse_kinematics([0.5j, 0.3], 0.2), r"c = .*complex"),
    ("ik-phi-string", lambda arm: arm.inverse_kinematics([0.5, 0.3], "0.2"), r"phi = '0\.2'"),
    ("ik-c-shape3", lambda arm: arm.inverse_kinematics([0.5, 0.3, 0.0], 0.2),
     r"c has shape \(3,\)"),
    ("ik-offset-nan", lambda arm: arm.inverse_kinematics([0.5, 0.3], 0.2, offset=math.nan),
     r"offset = nan"),
    ("ik-side-bool", lambda arm: arm.inverse_kinematics([0.5, 0.3], 0.2, side=True),
     r"side = True"),
    ("ik-no-broadcast", lambda arm: arm.inverse_kinematics(np.zeros((3, 2)), np.zeros(4)),
     r"c \(3, 2\) and phi \(4,\) do not broadcast"),
    ("ik-batch-too-large", lambda arm: arm.inverse_kinematics(
        _huge((2,), np.array([0.5, 0.3])), 0.2),
     rf"the contact batch has {4 * HUGE} elements, more than the limit"),
    # ---------------------------------------------------------------- flight
    ("flight-p0-complex", lambda arm: closed_form(P0 * 1j, V0, 10.0, 0.01, 0.001, [0.1]),
     r"p0 = .*complex"),
    ("flight-v0-shape3", lambda arm: rk4(P0, [1.0, 2.0, 3.0], 10.0, 0.01, 0.001, [0.1]),
     r"v0 has shape \(3,\)"),
    ("flight-omega-string", lambda arm: gravity_only(P0, V0, "10", 0.01, 0.001, [0.1]),
     r"omega = '10'"),
    ("flight-e_d-bool", lambda arm: rk4(P0, V0, 10.0, True, 0.001, [0.1]), r"e_d = True"),
    ("flight-t-complex", lambda arm: rk4(P0, V0, 10.0, 0.01, 0.001, [0.1 + 0.1j]),
     r"t = .*complex"),
    ("flight-t-nan", lambda arm: closed_form(P0, V0, 10.0, 0.01, 0.001, [math.nan]),
     r"t = .*finite"),
    ("flight-t_end-complex", lambda arm: rk4_trajectory(P0, V0, 10.0, 0.01, 0.001, 0.5j),
     r"t_end = .*complex"),
    ("flight-max-step-nan", lambda arm: rk4(P0, V0, 10.0, 0.01, 0.001, [0.1],
                                            max_step=math.nan), r"max_step = nan"),
    ("flight-rk4-horizon-too-long", lambda arm: rk4(P0, V0, 10.0, 0.01, 0.001, [1e6]),
     r"the RK4 flight \(batch \(\) x 20000001 nodes to t_end = 1000000\.0 s\) has 20000001 "
     r"elements, more than the limit"),
    ("flight-rk4-trajectory-batch-too-large", lambda arm: rk4_trajectory(
        _huge((2,), P0), V0, 10.0, 0.01, 0.001, 0.01), r"the RK4 flight \(batch \(10000001,\)"),
    ("flight-closed-form-batch-too-large", lambda arm: closed_form(
        _huge((2,), P0), V0, 10.0, 0.01, 0.001, [0.1, 0.2]),
     rf"the flight's batch x times has {2 * HUGE} elements"),
    # ---------------------------------------------------------------- quartic
    ("quartic-tol-nan", lambda arm: QuarticGenerator(tol=math.nan), r"tol = nan must be finite"),
    ("quartic-tol-negative", lambda arm: QuarticGenerator(tol=-1.0), r"tol = -1\.0 must be >= 0"),
    ("quartic-tol-string", lambda arm: QuarticGenerator(tol="0.1"), r"tol = '0\.1'"),
    ("quartic-start-string", lambda arm: QuarticGenerator().check(
        StartState("1.0"), TERMINAL, 0.3, LIMITS), r"start\.angle = '1\.0'"),
    ("quartic-start-bool", lambda arm: QuarticGenerator().check(
        StartState(0.1, True), TERMINAL, 0.3, LIMITS), r"start\.velocity = True"),
    ("quartic-start-complex", lambda arm: QuarticGenerator().check(
        StartState(0.1 + 1j), TERMINAL, 0.3, LIMITS), r"start\.angle = .*complex"),
    ("quartic-terminal-complex", lambda arm: QuarticGenerator().check(
        START, Terminal(0.5, 1.0 + 2j), 0.3, LIMITS), r"terminal\.velocity = .*complex"),
    ("quartic-terminal-string", lambda arm: QuarticGenerator().plan(
        START, Terminal("0.5", 1.0), 0.3, LIMITS), r"terminal\.angle = '0\.5'"),
    ("quartic-tau-bool", lambda arm: QuarticGenerator().check(START, TERMINAL, True, LIMITS),
     r"tau = True must be a number"),
    ("quartic-tau-complex", lambda arm: QuarticGenerator().check(START, TERMINAL, 0.3j, LIMITS),
     r"tau = 0\.3j must be a real number"),
    ("quartic-jerk-nan", lambda arm: QuarticGenerator().check(
        START, TERMINAL, 0.3, _limits(jerk=(math.nan, 100.0))), r"limits\.jerk = \[nan"),
    ("quartic-torque-reversed", lambda arm: QuarticGenerator().check(
        START, TERMINAL, 0.3, _limits(torque=(5.0, -5.0))), r"limits\.torque = \[5\.0, -5\.0\]"),
    ("quartic-angle-strings", lambda arm: QuarticGenerator().check(
        START, TERMINAL, 0.3, _limits(angle=("-2", "2"))), r"limits\.angle = \('-2', '2'\)"),
    ("quartic-no-broadcast", lambda arm: QuarticGenerator().check(
        StartState(np.zeros(3)), Terminal(np.zeros(4), 0.0), 0.3, LIMITS),
     r"shapes \[\(3,\), \(\), \(\), \(4,\), \(\)\] do not broadcast"),
    ("quartic-batch-too-large", lambda arm: QuarticGenerator().check(
        START, Terminal(_huge((), np.array(0.5)), 1.0), 0.3, LIMITS),
     rf"the start and terminal batch has {HUGE} elements"),
    ("quartic-reachable-phi-complex", lambda arm: reachable_velocities(
        START, 0.3, LIMITS, np.array([0.5j])), r"phi = .*complex"),
    ("quartic-reachable-batch-too-large", lambda arm: reachable_velocities(
        StartState(np.zeros((HUGE // 2 + 1, 1))), 0.3, LIMITS, np.zeros(2)),
     r"the start and phi batch has \d+ elements, more than the limit"),
    # ---------------------------------------------------------------- mpc
    ("mpc-start-complex", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        ARM_START + 0.1j, ARM_TERMINAL, 0.45), r"start = .*complex"),
    ("mpc-start-shape", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        np.zeros((3, 3)), ARM_TERMINAL, 0.45), r"start has shape \(3, 3\), expected shape"),
    ("mpc-terminal-nan", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        ARM_START, ARM_TERMINAL * math.nan, 0.45), r"terminal = .*finite"),
    ("mpc-start-jerk-strings", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        ARM_START, ARM_TERMINAL, 0.45, start_jerk=["0", "0"]), r"start_jerk = "),
    ("mpc-tau-nan", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        ARM_START, ARM_TERMINAL, math.nan), r"tau = nan must be finite"),
    ("mpc-elapsed-complex", lambda arm: ArmMpc(arm, torque_limits=False).plan(
        ARM_START, ARM_TERMINAL, 0.45, elapsed=1j), r"elapsed = 1j"),
    ("mpc-torque-tolerance-nan", lambda arm: ArmMpc(arm, torque_tolerance=math.nan),
     r"torque_tolerance = nan"),
    ("mpc-check-step-string", lambda arm: ArmMpc(arm, check_step="0.001"), r"check_step = "),
    ("mpc-sqp-iterations-bool", lambda arm: ArmMpc(arm, sqp_iterations=True),
     r"sqp_iterations = True must be an integer >= 1"),
    ("mpc-torque-stride-fraction", lambda arm: ArmMpc(arm, torque_stride=2.5),
     r"torque_stride = 2\.5 must be an integer >= 1"),
    ("mpc-torque-limits-string", lambda arm: ArmMpc(arm, torque_limits="no"),
     r"torque_limits = 'no' must be True or False"),
    ("mpc-torque-method", lambda arm: ArmMpc(arm, torque_method="aba"),
     r"torque_method = 'aba' is unknown; valid: closed_form, rnea"),
    ("mpc-limits-jerk-nan", lambda arm: ArmMpc(arm, limits=[_limits(jerk=(-1.0, math.nan))] * 2),
     r"limits\[0\]\.jerk = \[-1\.0, nan\]"),
    ("mpc-settings-acceleration-weight-nan", lambda arm: SwingQPSettings(
        acceleration_weight=math.nan), r"acceleration_weight = nan"),
    ("mpc-settings-max-iter-fraction", lambda arm: SwingQPSettings(max_iter=10.5),
     r"max_iter = 10\.5 must be an integer"),
    ("mpc-settings-time-limit-nan", lambda arm: SwingQPSettings(time_limit=math.nan),
     r"time_limit = nan"),
    ("mpc-settings-eps-complex", lambda arm: SwingQPSettings(eps=1e-3j), r"eps = "),
    ("mpc-generator-bisection-tol-nan", lambda arm: MpcGenerator(bisection_tol=math.nan),
     r"bisection_tol = nan"),
    # ---------------------------------------------------------------- trajectory (others)
    ("trajectory-dense-check-tol-nan", lambda arm: dense_check(_Line(), LIMITS, tol=math.nan),
     r"tol = nan must be finite"),
    ("trajectory-check-torque-tol-nan", lambda arm: check_torque(
        arm, [_Line(), _Line()], tol=math.nan), r"tol = nan must be finite"),
    ("trajectory-check-torque-method", lambda arm: check_torque(
        arm, [_Line(), _Line()], method="aba"), r"method = 'aba' is unknown"),
    ("trajectory-ready-gridpoints-fraction", lambda arm: ReadySettings(gridpoints=50.5),
     r"gridpoints = 50\.5 must be an integer >= 3"),
    ("trajectory-ready-margin-nan", lambda arm: ReadySettings(margin=math.nan),
     r"margin = nan"),
    ("trajectory-ruckig-n-grid-fraction", lambda arm: RuckigGenerator(n_grid=2.5),
     r"n_grid = 2\.5 must be an integer >= 2"),
    ("trajectory-ruckig-jerk-nan", lambda arm: RuckigGenerator(jerk=math.nan),
     r"jerk = nan must be finite"),
    ("trajectory-unknown-generator", lambda arm: make_generator("toppra"),
     r"trajectory generator 'toppra' is unknown; valid: "),
]


@pytest.mark.parametrize("call, pattern", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_raises_naming_the_value(arm, call, pattern):
    with warnings.catch_warnings():
        warnings.simplefilter("error")     # a ComplexWarning is a silent cast: it fails
        with pytest.raises(InputError, match="(?s)" + pattern):   # arrays print on lines
            call(arm)


def test_case_ids_are_unique_and_in_a_family():
    ids = [c[0] for c in CASES]
    assert len(set(ids)) == len(ids)
    families = {"impact", "arm", "ik", "flight", "quartic", "mpc", "trajectory"}
    assert {i.split("-")[0] for i in ids} == families


def test_nan_tolerance_no_longer_passes_an_infeasible_swing():
    """The issue's case: 100 rad/s against a 5 rad/s limit is refused with tol = 0 and the
    NaN tolerance is an error (it passed the swing before)."""
    limits = _limits(velocity=(-5.0, 5.0))
    assert not QuarticGenerator().check(StartState(1.0), Terminal(3.0, 100.0), 0.3,
                                        limits).ok
    with pytest.raises(InputError, match="tol = nan"):
        QuarticGenerator(tol=float("nan"))


# ---------------------------------------------------------------------- property-based

_complex = st.complex_numbers(allow_nan=False, allow_infinity=False, max_magnitude=1e6).filter(
    lambda z: z.imag != 0.0)
_text = st.text(alphabet="0123456789.-e", min_size=1, max_size=6)


@settings(max_examples=40, deadline=None)
@given(z=_complex, where=st.sampled_from(["W", "n", "v", "mu", "e"]))
def test_validate_complex_anywhere_in_an_impact_raises(z, where):
    """A complex entry in any argument of `solve` and `solve_batch` raises naming it."""
    args = {"W": W.astype(complex), "n": N.astype(complex), "v": V.astype(complex),
            "mu": 0.3, "e": 0.5}
    args = {k: (v.real if isinstance(v, np.ndarray) else v) for k, v in args.items()}
    if where in ("mu", "e"):
        args[where] = z
    else:
        bad = args[where].astype(complex)
        bad.flat[0] = z
        args[where] = bad
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for fn in (solve, solve_batch):
            with pytest.raises(InputError, match=rf"{where} = "):
                fn(args["W"], args["n"], args["v"], args["mu"], args["e"])


@settings(max_examples=40, deadline=None)
@given(s=_text)
def test_validate_strings_are_never_numbers(s):
    """A string, even one float() reads, is refused by every scalar and array validator."""
    for check in (lambda: finite("x", s), lambda: finite_array("x", [s, s]),
                  lambda: real_array("x", s), lambda: integer("x", s),
                  lambda: limit_range("x", (s, s))):
        with pytest.raises(InputError, match=r"x = "):
            check()


@settings(max_examples=40, deadline=None)
@given(tol=st.one_of(st.just(math.nan), st.floats(max_value=-1e-300),
                     st.booleans(), _complex))
def test_validate_bad_tolerances_raise_everywhere(tol):
    """NaN, negative, bool or complex tolerances raise in every generator and check."""
    for make in (lambda: QuarticGenerator(tol=tol),
                 lambda: dense_check(_Line(), LIMITS, tol=tol)):
        with pytest.raises(InputError, match=r"tol = "):
            make()


@settings(max_examples=30, deadline=None)
@given(value=st.one_of(st.just(math.nan), st.booleans(), _complex, _text),
       field=st.sampled_from(["angle", "velocity", "acceleration", "jerk", "torque"]),
       end=st.integers(0, 1))
def test_validate_any_bad_limit_end_raises_naming_the_range(value, field, end):
    rng = list(getattr(LIMITS, field))
    rng[end] = value
    with pytest.raises(InputError, match=rf"limits\.{field} = "):
        QuarticGenerator().check(START, TERMINAL, 0.3, _limits(**{field: tuple(rng)}))
