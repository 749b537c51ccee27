"""The closed loop over one throw, with a small planner that is a TEST DOUBLE (not the project's).

`StillBatPlanner` plans once, from the first converged estimate: it predicts the object at
x = 0.3 m (rk4, Table 2 coefficients), puts the bat's front face across the incoming path
(normal against the incoming velocity), moves there by a cosine blend, settles and holds still, and
predicts the outcome with the arm-inclusive impact (nominal M + armature) and rk4. With every
noise source off, the simulated crossing must agree with that prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.model.arm.drives import DRIVE_ARMATURE
from wambat.model.impact import object_after_impact
from wambat.prediction import get_predictor
from wambat.sim.camera import SimCamera
from wambat.sim.closed_loop import EpisodeSettings, run_episode
from wambat.sim.contact import point_jacobian
from wambat.sim.noise import NoiseModel
from wambat.sim.throws import LaunchRanges, draw_throw, throw_generators

BATTING_X = 0.3
SETTLE = 0.15  # [s] the double's bat is still this long before t* (plus its blend's 0.05 s)


@dataclass(frozen=True)
class _Blend:
    """Both joints from a to b by a cosine blend on [t_start, t_end - 0.05], then held."""

    t_start: float
    t_end: float
    a: np.ndarray
    b: np.ndarray

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        T = self.t_end - 0.05 - self.t_start
        s = np.clip((t - self.t_start) / T, 0.0, 1.0)[..., None]
        q = self.a + (self.b - self.a) * 0.5 * (1 - np.cos(np.pi * s))
        qd = (self.b - self.a) * 0.5 * np.pi / T * np.sin(np.pi * s)
        qdd = (self.b - self.a) * 0.5 * (np.pi / T) ** 2 * np.cos(np.pi * s) * (s < 1)
        return q, qd, qdd


@dataclass(frozen=True)
class _Plan:
    trajectory: _Blend
    predicted_crossing: np.ndarray
    found: bool = True


@dataclass(frozen=True)
class _NoPlan:
    reason: str = "WAITING"
    found: bool = False


class StillBatPlanner:
    """Test double: one plan, a bat held still across the incoming path (see the docstring)."""

    def __init__(self, arm, obj, target):
        self.arm, self.obj, self.target = arm, obj, np.asarray(target)
        self.done = False
        self.rk4 = get_predictor("rk4")

    def _pose(self, c, v_in):
        """A grid pose whose front face passes through c, facing the incoming velocity."""
        arm = self.arm
        g1, g2 = np.meshgrid(np.linspace(-0.4, 3.5, 300), np.linspace(-0.9, 3.1, 300))
        phi = np.stack([g1.ravel(), g2.ravel()], axis=-1)
        n = arm.normal(phi, 1)
        gap = np.sum(n * (c - arm.link2_end(phi)), axis=-1) - arm.face_offset
        u = -arm.contact_offset(phi, c, 1)
        facing = n @ (v_in / np.linalg.norm(v_in))
        ok = (u > 0.05) & (u < arm.l_b - 0.05) & (facing < -0.8)
        if not ok.any():
            return None
        k = int(np.argmin(np.where(ok, np.abs(gap), np.inf)))
        return phi[k], n[k]

    def plan(self, estimate, arm_state, t0):
        if self.done or not estimate.converged:
            return _NoPlan()
        o, arm = self.obj, self.arm
        t = np.linspace(0.0, 1.0, 4001)
        p, v = self.rk4.predict(estimate.position, estimate.velocity, 0.0, o.e_d, o.e_m, t)
        k = int(np.argmax(p[:, 0] < BATTING_X))
        r = o.geometry["diameter"] / 2
        found = self._pose(p[k], v[k])
        if found is None:
            return _NoPlan("NO_POSE")
        phi, n = found
        # where the predicted ball first touches the still face (the ball's point on it)
        gap = (p - arm.link2_end(phi)) @ n - arm.face_offset - r
        touch = np.flatnonzero(gap <= 0.0)
        if not touch.size:
            return _NoPlan("NO_TOUCH")
        j = int(touch[0])
        f = gap[j - 1] / (gap[j - 1] - gap[j])
        pc, vc = p[j - 1] + f * (p[j] - p[j - 1]), v[j - 1] + f * (v[j] - v[j - 1])
        c = pc - r * n
        J = point_jacobian(arm, phi, c)
        M = arm.mass_matrix(phi) + np.diag(DRIVE_ARMATURE)
        after = object_after_impact(vc, 0.0, o.mass, o.moment_of_inertia, c - pc, n,
                                    np.zeros(2), o.friction, o.restitution, J=J, M=M)
        if not bool(after.valid) or after.v[0] <= 0.0:
            return _NoPlan("NO_IMPACT")
        tt = np.linspace(0.0, 2.0, 4001)
        q, _ = self.rk4.predict(pc, after.v, float(after.omega), o.e_d, o.e_m, tt)
        i = int(np.argmax(q[:, 0] >= self.target[0]))
        if i == 0:
            return _NoPlan("NO_CROSSING")
        f = (self.target[0] - q[i - 1, 0]) / (q[i, 0] - q[i - 1, 0])
        crossing = q[i - 1] + f * (q[i] - q[i - 1])
        self.done = True
        t_star = estimate.t + t[j - 1] + f * (t[1] - t[0])
        return _Plan(_Blend(t0 + 3.25e-3, t_star - SETTLE, np.asarray(arm_state.angle), phi),
                     crossing)


def test_noise_off_prediction_and_simulation_agree(arm):
    """All noise off, exact coefficients: the double's predicted crossing = the simulated one."""
    settings = EpisodeSettings("pingpong", "board", noise=NoiseModel.off())
    agreed = 0
    for i in range(3):
        ep = run_episode(settings, 0, i, np.random.default_rng(100 + i), arm, StillBatPlanner)
        if ep.strike is None:
            continue
        assert ep.strike.approaching
        assert ep.strike.kinetic_after <= ep.strike.kinetic_before
        err = np.linalg.norm(np.subtract(ep.planned_crossing, ep.simulated_crossing))
        # measured 0.3-1.5 mm over 2.2 m of post-impact flight (the estimate at the first
        # converged frame, the settled bat's residual tracking error)
        assert err < 0.005, (i, ep.planned_crossing, ep.simulated_crossing)
        rec = ep.record()
        assert rec["impact"]["W"] and rec["object"]["name"] == "pingpong"
        assert rec["true_coefficients"]["e"] == 0.70
        agreed += 1
    assert agreed >= 2


def test_default_noise_episode_records_a_cause(arm):
    """Under the default noise model an episode ends with a success or a named cause."""
    ep = run_episode(EpisodeSettings("pingpong", "board"), 1, 0, np.random.default_rng(7), arm,
                     StillBatPlanner)
    rec = ep.record()
    assert rec["outcome"]["success"] or rec["outcome"]["failure_cause"]
    assert rec["true_coefficients"]["e"] != 0.70
    assert ep.series is not None and ep.series.arm_angle.shape[1] == 2


def _final_errors(mode: str, n: int, frames: int = 40) -> np.ndarray:
    from wambat.config import load_object
    from wambat.estimation import HybridEstimator, HybridSettings

    obj = load_object("pingpong")
    errs = []
    for i, g in enumerate(throw_generators(11, n)):
        th = draw_throw(g, i, obj.e_d, obj.e_m, math.inf, LaunchRanges.for_object("pingpong"))
        cam = SimCamera(mode, obj, g, position_variance=1.11e-5, angle_sigma=0.0, latency=0.0)
        est = HybridEstimator(HybridSettings.from_config("pingpong"))
        for k in range(frames):
            s = th.flight.state(k / 142.0)
            ob = cam.observe(s)
            e = est.update(s.t, ob.position, ob.angle)
        errs.append(np.concatenate([e.position - s.position, e.velocity - s.velocity]))
    return np.array(errs)


def test_measurement_and_rendered_modes_give_consistent_estimation_errors():
    """Same throws, both camera modes: the estimator's RMS errors agree within sampling spread."""
    n = 8
    meas, rend = _final_errors("measurement", n), _final_errors("rendered", n)
    rms_m = np.sqrt(np.mean(meas**2, axis=0))
    rms_r = np.sqrt(np.mean(rend**2, axis=0))
    # 2n samples of a χ² with n degrees of freedom: a ratio of RMS outside [0.45, 2.2] is
    # a real difference (p < 0.02 per component for equal variances)
    assert np.all(rms_r / rms_m < 2.2) and np.all(rms_r / rms_m > 0.45), (rms_m, rms_r)


def test_a_strike_by_the_arm_at_rest_is_never_a_success():
    """No plan was taken: a lucky strike by the resting bat counts as no feasible state,
    even when the object lands on the target."""
    from types import SimpleNamespace

    from wambat.sim.closed_loop import _failure
    from wambat.sim.episode import Failure

    landed = SimpleNamespace(success=True)
    assert _failure(0, {"NO_TASK": 3}, object(), None, landed, 0, 0.0) \
        is Failure.NO_FEASIBLE_STATE
    assert _failure(2, {}, object(), None, landed, 0, 0.0) is None


def test_an_object_that_flies_into_the_resting_bat_is_no_feasible_state():
    """Never planned for, the object touches the resting bat twice: the cause is that no
    state was found, not a second contact after a planned strike; with a plan it is one."""
    from types import SimpleNamespace

    from wambat.sim.closed_loop import _failure
    from wambat.sim.episode import Failure

    missed = SimpleNamespace(success=False)
    assert _failure(0, {"NO_TASK": 3}, object(), object(), missed, 0, 0.0) \
        is Failure.NO_FEASIBLE_STATE
    assert _failure(3, {}, object(), object(), missed, 0, 0.0) is Failure.SECOND_CONTACT
