"""The impulse tables a planner keeps between cycles (`space_memo.SpaceMemo`): reused only for
equal inputs, and a planner with them plans exactly what one without them plans."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.helpers import READY, SCENARIOS, planner, true_state
from wambat.planning import Plan, Replanner
from wambat.planning.impulse_table import build_impulse_table
from wambat.planning.space_memo import KEPT, SpaceMemo

FRAME = 1.0 / 142.0   # [s] camera period (the paper's 142 fps)


def _plans(pl, name, point, omega, frames=5):
    """Each frame's plan (t*, φ, ω, area as floats) over consecutive frames from t0 = 0.2 s,
    the arm following its last plan."""
    loop = Replanner(pl, READY)
    out = []
    for k in range(frames):
        t0 = 0.2 + k * FRAME
        result = loop.cycle(true_state(name, t0, omega=omega, batting_point=point), t0)
        out.append((float(result.t_star), *result.phi.tolist(), *result.omega.tolist(),
                    float(result.region_area)) if isinstance(result, Plan)
                   else str(result.reason))
    return out


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[s[0] for s in SCENARIOS])
def test_a_planner_with_kept_impulse_tables_plans_bit_for_bit_as_one_without(arm, scenario):
    """Five consecutive frames in paper mode: the same plans (t*, φ, ω, area, bit for bit)
    with the memo and with it switched off, and the memo served some frames."""
    name, target, x, point, omega = scenario
    with_memo = planner(arm, name, target, x, mode="paper")
    without = planner(arm, name, target, x, mode="paper")
    without.memo = None                                  # every space builds its own table
    assert _plans(with_memo, name, point, omega) == _plans(without, name, point, omega)
    assert with_memo.memo.lookups >= 5 and with_memo.memo.hits >= 1


def test_the_memo_returns_a_kept_table_only_for_equal_inputs():
    """A kept table comes back for equal W, n̂, μ, e (equal to a new build); W one ulp off,
    another μ or e, or another number of poses build anew; at most `KEPT` are kept."""
    rng = np.random.default_rng(42)
    m = 12
    angle = rng.uniform(-1.0, 1.0, m)
    n = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    r = rng.uniform(-0.02, 0.02, (m, 2))
    W = np.empty((m, 2, 2))
    W[:, 0, 0] = 1 / 0.0027 + r[:, 1] ** 2 / 7e-7
    W[:, 1, 1] = 1 / 0.0027 + r[:, 0] ** 2 / 7e-7
    W[:, 0, 1] = W[:, 1, 0] = -r[:, 0] * r[:, 1] / 7e-7
    memo = SpaceMemo()
    first = memo.impulse_table(W, n, 0.25, 0.8)
    fresh = build_impulse_table(W, n, 0.25, 0.8)
    assert np.array_equal(first.unit_impulse, fresh.unit_impulse, equal_nan=True)
    assert memo.impulse_table(W.copy(), n.copy(), 0.25, 0.8) is first
    assert (memo.hits, memo.lookups) == (1, 2)
    W2 = W.copy()
    W2[3, 0, 0] = np.nextafter(W2[3, 0, 0], np.inf)
    for args in ((W2, n, 0.25, 0.8), (W, n, 0.3, 0.8), (W, n, 0.25, 0.7),
                 (W[:-1], n[:-1], 0.25, 0.8)):
        assert memo.impulse_table(*args) is not first
    assert memo.hits == 1 and len(memo.entries) == KEPT
    assert memo.impulse_table(W, n, 0.25, 0.8) is not first    # pushed out: built again


def test_kept_contact_samples_equal_new_ones_bit_for_bit():
    """Kept samples (same boundary, count, θ_o, window) at another centre equal
    `contact_samples` there bit for bit; another θ_o (also −0.0 for 0.0) or window is new."""
    from wambat.config import load_object
    from wambat.planning.boundary import boundary_of, contact_samples

    rng = np.random.default_rng(42)
    for name in ("pingpong", "dumbbell", "square"):
        obj = load_object(name)
        b = boundary_of(obj.shape, obj.geometry)
        memo = SpaceMemo()
        window = (float(rng.uniform(0.0, 6.0)), float(rng.uniform(0.5, 3.0)))
        theta = float(rng.uniform(-3.0, 3.0))
        memo.contact_samples(b, obj.geometry, 50, np.array([0.3, 0.4]), theta, window=window)
        for _ in range(20):
            centre = rng.uniform([0.1, 0.2], [0.7, 0.9])
            kept = memo.contact_samples(b, obj.geometry, 50, centre, theta, window=window)
            new = contact_samples(b, obj.geometry, 50, centre, theta, window=window)
            for field in ("angle", "c", "n", "r_o"):
                assert getattr(kept, field).tobytes() == getattr(new, field).tobytes()
        assert memo.contact_hits == 20
        memo.contact_samples(b, obj.geometry, 50, centre, np.nextafter(theta, 9.0),
                             window=window)
        memo.contact_samples(b, obj.geometry, 50, centre, theta, window=(window[0], 1.0))
        memo.contact_samples(b, obj.geometry, 50, centre, 0.0, window=window)
        memo.contact_samples(b, obj.geometry, 50, centre, -0.0, window=window)
        assert memo.contact_hits == 20
