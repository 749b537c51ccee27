"""The incoming flight's velocity bias at t* from Table 2's e_d against the world's drawn one
(docs/results.md, "Session 9: online coefficients in the loop").

`velocity_bias` replays the campaign's throws (`closed_loop.run_episode`'s draws: throw k of
`SeedSequence(seed).spawn(N)`, its world, target and launch) through the measurement camera
and the hybrid estimator alone (no planner, no arm), with Table 2's e_d, e_m or with them
estimated online (Section 9.1, prior Table 2's × (1 ± belief)). At the first converged frame
and at the last frame before t* − `lead`, the estimate is predicted to t* (when the TRUE
flight crosses x = `batting_x`) by the compiled RK4 of eq. (35) with the estimate's
coefficients, and compared with the true velocity there. `adoptions` counts the frames at
which the planner's rule (`Planner._adopt`, a move of more than `step` × Table 2's e_d) would
take new coefficients. `pair` compares two campaign folders throw by throw.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wambat.config import load_camera, load_experiments, load_object
from wambat.errors import InputError
from wambat.estimation import HybridEstimator, HybridSettings
from wambat.planning import flight_kernel
from wambat.sim.camera import SimCamera, frame_times
from wambat.sim.noise import NoiseModel
from wambat.sim.throws import LaunchRanges, draw_throw, throw_generators

__all__ = ["BiasRow", "PairSummary", "pair", "velocity_bias"]

TARGETS = {"pingpong": "board", "dumbbell": "pins", "square": "net"}


@dataclass(frozen=True)
class BiasRow:
    """One throw: drawn u of e_d [-], the velocity errors at t* [m/s] (2,) from the first
    converged frame and from the last frame before t* − lead (NaN when none), the estimate's
    e_d / the drawn one at that frame, and the planner's adoptions over the converged frames."""

    index: int
    u_e_d: float
    first_error: np.ndarray
    last_error: np.ndarray
    e_d_ratio: float
    converged_frames: int
    adoptions: int


def velocity_bias(object_name: str = "pingpong", seed: int = 14, throws: int = 30,
                  online: bool = False, belief: float = 0.05, step: float = 0.005,
                  lead: float = 0.1, batting_x: float = 0.30,
                  flight_time: float = 1.4) -> list[BiasRow]:
    """The rows of the first `throws` throws of campaign `seed` (see the module docstring)."""
    if object_name not in TARGETS:
        raise InputError(f"object_name = {object_name!r} must be one of {sorted(TARGETS)}")
    if not (belief > 0.0 and step >= 0.0 and lead >= 0.0):
        raise InputError(f"belief = {belief!r} must be > 0, step = {step!r} and lead = {lead!r}"
                         " >= 0")
    obj, cam = load_object(object_name), load_camera()
    target = load_experiments().targets[TARGETS[object_name]]
    rows = []
    for index, rng in enumerate(throw_generators(seed, throws)):
        world_rng, throw_rng, camera_rng = (np.random.default_rng(s) for s in
                                            np.random.SeedSequence(rng.integers(2**63)).spawn(3))
        world = NoiseModel().draw(world_rng, obj.e_d, obj.e_m, obj.restitution, obj.friction)
        throw_rng.uniform(*target.x_range)          # the target's x, drawn first by the loop
        flight = draw_throw(throw_rng, index, world.e_d, world.e_m, world.spin_decay_time,
                            LaunchRanges.for_object(obj.name)).flight
        t = np.arange(flight.start.t, flight.t_end, 1e-3)
        reached = np.flatnonzero([flight.state(x).position[0] <= batting_x for x in t])
        if not reached.size:
            continue
        t_star = float(t[reached[0]])
        truth = flight.state(t_star).velocity
        changes = {} if not online else {"estimate_coefficients": True, "coefficient_prior": (
            obj.e_d, belief * obj.e_d, obj.e_m, belief * abs(obj.e_m))}
        est = HybridEstimator(HybridSettings.from_config(obj.name, **changes))
        camera = SimCamera("measurement", obj, camera_rng,
                           position_variance=world.position_variance,
                           angle_sigma=world.angle_sigma, latency=world.latency,
                           camera_scale=world.camera_scale)
        first = last = np.full(2, math.nan)
        ratio, used, adoptions, converged = math.nan, obj.e_d, 0, 0
        for tk in list(frame_times(camera_rng, cam.fps, world.jitter, flight_time)):
            if tk > t_star - lead:
                break
            obs = camera.observe(flight.state(tk))
            e = est.update(tk, obs.position, obs.angle)
            if not e.converged:
                continue
            converged += 1
            if abs(e.e_d - used) > step * obj.e_d:
                used, adoptions = e.e_d, adoptions + 1
            omega = e.omega if math.isfinite(e.omega) else 0.0
            _, v = flight_kernel.predict_one(e.position, e.velocity, omega, e.e_d, e.e_m,
                                             t_star - tk)
            last = np.asarray(v) - truth
            first = last if converged == 1 else first
            ratio = e.e_d / world.e_d
        rows.append(BiasRow(index, world.e_d / obj.e_d - 1.0, first, last, ratio, converged,
                            adoptions if online else 0))
    return rows


@dataclass(frozen=True)
class PairSummary:
    """Two campaigns on the same throws: hits, McNemar's discordant throws and exact two-sided
    p, the miss's least-squares slope on the drawn e_d [m per %] (|miss| < 0.5 m), causes."""

    hits: tuple[int, int]
    throws: int
    gained: int
    lost: int
    p_value: float
    miss_slope: tuple[float, float]
    causes: tuple[dict, dict]


def pair(off: Path, on: Path) -> PairSummary:
    """Compare `off/episodes.jsonl` with `on/episodes.jsonl` throw by throw."""
    from scipy.stats import binomtest

    runs = [[json.loads(x) for x in (Path(d) / "episodes.jsonl").read_text().splitlines()]
            for d in (off, on)]
    if [e["index"] for e in runs[0]] != [e["index"] for e in runs[1]] or any(
            a["true_coefficients"] != b["true_coefficients"] for a, b in zip(*runs, strict=True)):
        raise InputError(f"{off} and {on} do not hold the same throws")
    nominal = load_object(runs[0][0]["object"]["name"]).e_d
    hits, slopes, causes = [], [], []
    for eps in runs:
        hits.append(sum(e["outcome"]["success"] for e in eps))
        u = np.array([100 * (e["true_coefficients"]["e_d"] / nominal - 1) for e in eps])
        miss = np.array([np.nan if e["outcome"].get("miss") is None else e["outcome"]["miss"]
                         for e in eps], float)
        ok = np.isfinite(miss) & (np.abs(miss) < 0.5)
        # the slope needs misses at more than one drawn e_d (not with the coefficients' noise off)
        fits = ok.sum() > 2 and np.ptp(u[ok]) > 0.0
        slopes.append(float(np.polyfit(u[ok], miss[ok], 1)[0]) if fits else math.nan)
        causes.append(dict(Counter(e["outcome"]["failure_cause"] for e in eps
                                   if not e["outcome"]["success"])))
    s0 = [e["outcome"]["success"] for e in runs[0]]
    s1 = [e["outcome"]["success"] for e in runs[1]]
    gained = sum(b and not a for a, b in zip(s0, s1, strict=True))
    lost = sum(a and not b for a, b in zip(s0, s1, strict=True))
    p = float(binomtest(gained, gained + lost).pvalue) if gained + lost else 1.0
    return PairSummary((hits[0], hits[1]), len(s0), gained, lost, p,
                       (slopes[0], slopes[1]), (causes[0], causes[1]))
