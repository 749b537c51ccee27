"""Paper mode's compiled tracking (`tracking_numba`) against its NumPy reference (`tracking`)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, scenario_spaces
from wambat.planning import tracking, tracking_numba


@pytest.fixture(scope="module", params=SCENARIOS)
def space(request, arm):
    (space,) = scenario_spaces(arm, request.param, contact_samples=50, omega2_samples=50,
                               mode="paper")
    return space


def test_compiled_tracking_matches_the_reference(space):
    w2lo, w2hi = space.omega2_range()
    lo, hi = space.limits[1].velocity
    step = space.settings.tracking_step_fraction * (hi - lo)
    table = space.coarse_table()
    runs = 0
    for seg in space.poses.segments:
        ref, tried_ref = tracking.track_segment(space, seg, w2lo, w2hi, step, table)
        jit, tried_jit = tracking_numba.track_segment(space, seg, w2lo, w2hi, step, table)
        assert np.array_equal(tried_ref[0], tried_jit[0])      # poses tried
        assert np.allclose(tried_ref[1], tried_jit[1], rtol=0, atol=1e-12)
        for k in (2, 4):                                         # found, reason
            assert np.array_equal(tried_ref[k], tried_jit[k])
        f = tried_ref[2]
        assert np.allclose(tried_ref[3][f], tried_jit[3][f], rtol=0, atol=1e-9)
        assert (ref is None) == (jit is None)
        if ref is not None:
            runs += 1
            assert np.array_equal(ref[0], jit[0])
            # the bounds agree to rounding (the ω2 grids are built in two ways)
            assert np.allclose(ref[1], jit[1], rtol=0, atol=1e-9)
            assert np.allclose(ref[2], jit[2], rtol=0, atol=1e-9)
            assert np.all(ref[1] <= ref[2])
    assert runs >= 1
