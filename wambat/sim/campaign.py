"""Campaigns: N simulated throws of one object at one target, in parallel local processes
or on a Dask cluster (`dask.distributed`).

Throw k gets the k-th generator of `numpy.random.SeedSequence(seed).spawn(N)`, so a campaign's
numbers depend on its seed alone, not on the number of workers or their order. Each worker
process loads the arm itself (a Pinocchio geometry does not pickle) and runs
`closed_loop.run_episode`; results come back as `Episode`s, sorted by throw. The summary holds
the success rate with its 95 % Wilson interval, the failures by cause, the noise model and the
wall time; with an output folder, `episodes.jsonl` (one record per line), each throw's time
series under `series/`, and a plot like Fig. 15 (outcome against the target's position).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode
from wambat.sim.episode import Episode, Failure
from wambat.sim.throws import throw_generators
from wambat.validate import positive_int

__all__ = ["CampaignResult", "CampaignSettings", "run_campaign", "wilson_interval"]

Z_95 = 1.959963984540054   # two-sided 95 % normal quantile
PLOT_RANGE = 0.5           # [m] misses drawn up to this size; larger ones at the edge
_ARM: dict[str, Any] = {}  # per worker process: the arm, loaded once (not shared state)


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (successes of n); (0, 1) for n = 0."""
    if n <= 0:
        return 0.0, 1.0
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class CampaignSettings:
    """One campaign: the episodes' settings, how many throws, the seed, the workers."""

    episode: EpisodeSettings = field(default_factory=EpisodeSettings)
    throws: int = 20
    seed: int = 0
    workers: int = 0           # 0: one per core
    planner: dict = field(default_factory=dict)   # PlannerSettings fields

    def __post_init__(self) -> None:
        positive_int("throws", self.throws)
        if not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"seed = {self.seed!r} must be an integer >= 0")
        if not isinstance(self.workers, int) or self.workers < 0:
            raise InputError(f"workers = {self.workers!r} must be an integer >= 0 (0: all cores)")
        targets = load_experiments().targets
        e = self.episode
        if e.target_name not in targets:
            raise InputError(f"target = {e.target_name!r} must be one of {sorted(targets)}")
        if targets[e.target_name].object != e.object_name:
            raise InputError(f"target {e.target_name!r} is batted with "
                             f"{targets[e.target_name].object!r}, not {e.object_name!r}")


@dataclass(frozen=True)
class CampaignResult:
    settings: CampaignSettings
    episodes: tuple[Episode, ...]
    wall_time: float            # [s]
    workers: int

    def summary(self) -> dict:
        n = len(self.episodes)
        hits = sum(e.success for e in self.episodes)
        lo, hi = wilson_interval(hits, n)
        causes = Counter(e.failure.value for e in self.episodes if e.failure is not None)
        e = self.settings.episode
        return {"object": e.object_name, "target": e.target_name, "camera": e.camera_mode,
                "throws": n, "seed": self.settings.seed, "successes": hits,
                "success_rate": hits / n, "wilson_95": [lo, hi],
                "failures": {c.value: causes.get(c.value, 0) for c in Failure},
                "redraws": sum(x.redraws for x in self.episodes),
                "noise": e.noise.record(), "planner": dict(self.settings.planner),
                "rest": e.rest, "arm": e.arm, "online_coefficients": e.online_coefficients,
                "aim_fraction": e.aim_fraction,
                "workers": self.workers, "wall_time_s": self.wall_time,
                "throws_per_second_per_core": n / self.wall_time / max(1, self.workers)}


def _worker_arm():
    if "arm" not in _ARM:
        from wambat.model.arm import load_arm

        _ARM["arm"] = load_arm()
    return _ARM["arm"]


def _one(job: tuple) -> Episode:
    episode, seed, index, rng, factory, planner = job
    if factory is None:
        import functools

        factory = functools.partial(default_planner, **planner)
    return run_episode(episode, seed, index, rng, _worker_arm(), factory)


def _on_dask(jobs: list, scheduler, bar) -> tuple[list[Episode], int]:
    """Run the jobs on a Dask cluster: `scheduler` is an address or a `distributed.Client`."""
    from distributed import Client, as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        futures = client.map(_one, jobs, pure=False)  # each throw once, never cached
        episodes = []
        for future in as_completed(futures):
            episodes.append(future.result())
            bar.update()
        return episodes, workers
    finally:
        if client is not scheduler:
            client.close()


def run_campaign(settings: CampaignSettings, out: Path | None = None, progress: bool = True,
                 planner_factory: Callable | None = None, scheduler=None) -> CampaignResult:
    """Run the campaign (see the module docstring); `planner_factory` must pickle by name.

    scheduler: None for local processes, else a Dask scheduler address ("tcp://...") or a
    `distributed.Client`; the episodes are the same either way (per-throw seeds).
    """
    from wambat.output import Progress

    n = settings.throws
    gens = throw_generators(settings.seed, n)
    episode = settings.episode if out is not None else replace(settings.episode,
                                                               record_series=False)
    jobs = [(episode, settings.seed, k, gens[k], planner_factory, settings.planner)
            for k in range(n)]
    workers = settings.workers or (os.cpu_count() or 1)
    workers = min(workers, n)
    bar = Progress(f"campaign {episode.object_name} -> {episode.target_name}", total=n,
                   enabled=progress)
    t0 = time.perf_counter()
    episodes: list[Episode] = []
    if workers > 1 or scheduler is not None:
        # the first throw here, before any worker starts: this process then holds (or has
        # cached on disk) every numba kernel a throw compiles, so that forked workers inherit
        # them and local Dask workers load them, instead of several processes compiling and
        # writing numba's cache at once (which can crash it; docs/simulator.md)
        episodes.append(_one(jobs[0]))
        bar.update()
        jobs = jobs[1:]
    if scheduler is not None:
        rest, workers = _on_dask(jobs, scheduler, bar)
        episodes.extend(rest)
    elif workers == 1:
        for job in jobs:
            episodes.append(_one(job))
            bar.update()
    else:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            for ep in pool.map(_one, jobs):
                episodes.append(ep)
                bar.update()
    bar.close()
    result = CampaignResult(settings, tuple(sorted(episodes, key=lambda e: e.index)),
                            time.perf_counter() - t0, workers)
    if out is not None:
        write_outputs(result, Path(out))
    return result


def write_outputs(result: CampaignResult, out: Path) -> dict:
    """episodes.jsonl, series/NNNN.json, summary.json and outcome.png under `out`."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "series").mkdir(exist_ok=True)
    paths = {"episodes": str(out / "episodes.jsonl"), "summary": str(out / "summary.json"),
             "plot": str(out / "outcome.png")}
    with open(out / "episodes.jsonl", "w") as fh:
        for ep in result.episodes:
            name = None
            if ep.series is not None:
                name = f"series/{ep.index:04d}.json"
                (out / name).write_text(json.dumps(ep.series.to_dict()))
            fh.write(json.dumps(ep.record(series_file=name)) + "\n")
    (out / "summary.json").write_text(json.dumps(result.summary(), indent=1))
    _plot(result, out / "outcome.png")
    return paths


def _plot(result: CampaignResult, path: Path) -> None:
    """Fig. 15-like: miss at the target against the target's x, hits and misses marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for ep in result.episodes:
        x = ep.target["position"][0]
        miss = ep.judgement.miss if ep.judgement is not None else math.nan
        if not math.isfinite(miss):  # never reached the target: faint cross on the axis
            ax.plot(x, 0.0, "x", color="tab:red", alpha=0.3)
            continue
        y = min(max(miss, -PLOT_RANGE), PLOT_RANGE)  # beyond the range: a triangle at its edge
        marker = "o" if ep.success else ("x" if y == miss else ("v" if y < 0 else "^"))
        ax.plot(x, y, marker, color="tab:green" if ep.success else "tab:red")
    ax.set_ylim(-1.05 * PLOT_RANGE, 1.05 * PLOT_RANGE)
    ax.axhline(0.0, color="k", lw=0.5)
    keys = [("o", "tab:green", 1.0, "hit"), ("x", "tab:red", 1.0, "miss"),
            ("v", "tab:red", 1.0, f"miss beyond ±{PLOT_RANGE:g} m"),
            ("x", "tab:red", 0.3, "never reached the target")]
    for marker, color, alpha, label in keys:           # legend entries only (no data)
        ax.plot([], [], marker, color=color, alpha=alpha, label=label)
    ax.legend(fontsize=7, loc="upper left", ncol=2, framealpha=0.8)
    ax.set_xlabel("target x [m]")
    ax.set_ylabel("miss at the target [m]")
    if result.episodes and result.episodes[0].target["kind"] == "rings":
        _rings(ax, result)
    s = result.summary()
    ax.set_title(f"{s['object']} -> {s['target']}: {s['successes']}/{s['throws']} hits")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _rings(ax, result: CampaignResult) -> None:
    """Fig. 16-like: landing points along the floor line relative to the rings' centre, one
    row per throw, coloured by the smallest ring reached (red: outside them all); landings
    beyond ±`PLOT_RANGE` drawn as triangles at the edge."""
    ax.cla()
    from wambat.config import load_experiments

    radii = load_experiments().targets[result.settings.episode.target_name].size["radii"]
    for r in radii:
        ax.axvspan(-r, r, color="tab:blue", alpha=0.08)
    colours = ("darkgreen", "tab:green", "yellowgreen")
    counts = [0] * (len(radii) + 1)
    for row, e in enumerate(result.episodes):
        j = e.judgement
        if j is None or not math.isfinite(j.miss):
            continue
        ring = j.ring if e.success else None
        counts[len(radii) if ring is None else ring] += 1
        x = min(max(j.miss, -PLOT_RANGE), PLOT_RANGE)
        marker = "o" if x == j.miss else ("<" if x < 0 else ">")
        ax.plot(x, row, marker, ms=3, color="tab:red" if ring is None else colours[ring % 3])
    inside = [sum(counts[:k + 1]) for k in range(len(radii))]
    ax.set_xlim(-1.05 * PLOT_RANGE, 1.05 * PLOT_RANGE)
    ax.set_xlabel("landing point − ring centre [m]; inside r = " + ", ".join(
        f"{r:g}: {k}" for r, k in zip(radii, inside, strict=True)))
    ax.set_ylabel("throw")
