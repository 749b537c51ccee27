"""Impact timings for `wambat bench physics` (merged there under the key "impact").

Measures the real code path: `solve_batch` on a batch of 1e5 random valid impacts
(`wambat.model.impact.examples.random_impacts`, seed 42) under both hypotheses, and the
scalar `solve` on the Fig. 3(c) instance, with `timeit_per_call`.
"""

from __future__ import annotations

import functools

import numpy as np

from wambat.bench import timeit_per_call
from wambat.model.impact import object_after_impact, solve, solve_batch
from wambat.model.impact.examples import fig3_instance, random_impacts
from wambat.output import Progress

__all__ = ["BATCH", "measure"]

BATCH = 100_000  # rows per solve_batch call


def measure(progress_enabled: bool = True, batch: int = BATCH) -> dict:
    """Batched impact solves per second (both hypotheses), batched `object_after_impact`
    per second (ping-pong ball, eq. 57) and the scalar `solve` time [us]."""
    W, n, v, mu, e = random_impacts(np.random.default_rng(42), batch)
    out: dict = {"batch_size": batch}
    progress = Progress("impact", total=4, enabled=progress_enabled)
    for hypothesis in ("stronge", "poisson"):
        t = timeit_per_call(functools.partial(solve_batch, W, n, v, mu, e, hypothesis),
                            min_time=1.0)
        out[f"batch_solves_per_s_{hypothesis}"] = batch / t["best_s"]
        out[f"batch_solves_per_s_{hypothesis}_median"] = batch / t["median_s"]
        progress.update()
    # the planner's call: object motion after the strike, W of eq. (57), from object state
    m_o, sigma_o = np.full(batch, 0.0027), np.full(batch, 7.2e-7)  # a ping-pong ball
    r_o = -0.02 * n  # contact on the ball's surface
    v_o = np.random.default_rng(7).normal(scale=3.0, size=(batch, 2))
    omega_o = np.zeros(batch)
    u_b = v_o - v  # so that the contact velocities are those of the batch above
    t = timeit_per_call(lambda: object_after_impact(v_o, omega_o, m_o, sigma_o, r_o, n, u_b,
                                                    mu, e), min_time=1.0)
    out["object_after_impact_per_s"] = batch / t["best_s"]
    progress.update()
    f = fig3_instance("c")
    t = timeit_per_call(lambda: solve(f.W, f.n, f.v, f.mu, f.e))
    out["scalar_solve_us"] = t["best_s"] * 1e6
    out["scalar_solve_us_median"] = t["median_s"] * 1e6
    progress.update()
    progress.close()
    return out
