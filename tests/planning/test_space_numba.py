"""The state space's per-pose terms compiled (`space_numba.pose_terms`) against the NumPy
build (`StateSpace.build(..., compiled=False)`: `Arm.contact_jacobian`, eq. (54), (2), (57))."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from wambat.planning.states import StateSpace

TAU_P = 0.02   # [s] switch delay used below (any positive value serves)


@pytest.mark.parametrize("name, target, x, point, omega, inertia", [
    ("pingpong", "board", 2.5, (0.30, 0.40), 0.0, "infinite"),
    ("dumbbell", "pins", 2.6, (0.40, 0.60), 0.0, "infinite"),
    ("square", "net", 2.7, (0.40, 0.60), -2.0, "infinite"),
    ("pingpong", "board", 2.5, (0.30, 0.40), 0.0, "arm")])
def test_compiled_terms_equal_the_numpy_build(arm, name, target, x, point, omega, inertia):
    """J, k1, k2, u_o, n̂ᵀu_o and W of every pose equal the NumPy build's to 1e-14, with the
    object spinning (the square) and with the arm-inclusive W (J feeds eq. (56))."""
    pl = planner(arm, name, target, x, contact_samples=50, inertia=inertia)
    t0 = 0.2
    state = true_state(name, t0, omega=omega, batting_point=point)
    start = pl._start(at_rest(t0), t0 + TAU_P)
    pred = pl.predict(state, pl.initial_t_star(state, at_rest(t0), t0 + TAU_P))
    space = pl.space_at(pred, start, t0 + TAU_P)
    c = pl.config
    ref = StateSpace.build(c.arm, c.obj, c.settings, pl.generator, c.target, pred,
                           space.poses, start, space.tau, pl.limits, compiled=False)
    assert space.poses.count > 10
    for field in ("J", "k1", "k2", "u_o", "u_on", "W"):
        assert np.allclose(getattr(space, field), getattr(ref, field), rtol=0, atol=1e-14), field
    assert space.J.shape == ref.J.shape and space.W.shape == ref.W.shape
