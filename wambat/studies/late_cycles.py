"""Why the closed loop's later cycles find no state (docs/results.md, "Session 9: why later
cycles fail"): `python -m wambat.studies.late_cycles OBJECT TARGET K,K,... [--seed S]
[--throws N] [--jerk]` (one JSON line per throw).

`replay` re-runs throws of a campaign (the same per-throw seeds, the best configuration, the
link's arm side) with a recording planner: every cycle's estimate, arm state and result.
`diagnose` takes one cycle that returned `NoPlan` and walks the batting times the planner
tried (Algorithm 1 lines 7-15: t*, t* + δt, t* − δt, …, those within `min_swing` of t_a and
beyond the reach skipped as the planner does) and, at each, counts the cells of Ξ (every pose ×
`omega2_samples` values of ω2, the region search's grid) found by the task test (53) with

- `swing`: the reachable sets the planner searched — joint k's ω_k reachable by the quartic
  (59) from the running swing's state at t_a within (58), (61)-(64), joint 2's cut to the
  band it can stop from (`stopping.stoppable_space`);
- `unstopped`: the same reachable sets without the stop band;
- `box`: the whole velocity box Ω1 × Ω2 instead (any start state, no stop): zero cells means
  no state within the arm's velocity limits sends the predicted object to d at that t*;
- `jerk_limited` (with jerk=True): of the box's cells, those a jerk-limited motion of each
  joint reaches from the running state at exactly τ ending with zero acceleration (so that
  the stop stays within Ω): what the arm could still do that the quartic (59) cannot.

It also gives `best_dy`, the q_y − d_y [m] closest to 0 over the `swing` cells that reach the
impact condition (55) but have no sign change of (53) (reason 3: short when negative), and
`verdict`: "beyond_velocity_limits" when `box` is empty at every t* tried, "swing" when a
state within Ω exists but not in the reachable sets, "stop_band" when the reachable sets
hold states that the stop band removes, "found" when the swing's region is not
empty (the cycle failed after the search: the chosen state's checks, the 1 mm crossing check),
"no_pose" when no t* had a feasible pose.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

__all__ = ["SEARCH_REASONS", "Cycle", "CycleDiagnosis", "TStarCells", "diagnose", "jerk_limited",
           "nearest_found", "replay", "scan", "summarize"]

BEST = {"predictor": "rk4", "generator": "quartic", "inertia": "arm", "mode": "region"}
DY_SAMPLES = 9      # ω1 values per reason-3 cell where q_y − d_y is sampled for `best_dy`


@dataclass(frozen=True)
class Cycle:
    """One planning cycle as the closed loop ran it."""

    t0: float               # [s] the frame's exposure time
    estimate: Any           # what the estimator returned (an `ObjectState` is built from it)
    arm: Any                # `planning.ArmState` given to the planner
    result: Any             # `Plan` | `NoPlan`


@dataclass(frozen=True)
class TStarCells:
    """Ξ's cells at one batting time tried."""

    t_star: float           # [s]
    tau: float              # t* − t_a [s]
    stage: str              # "cells", "no_pose", "out_of_reach"
    cells: int              # poses × ω2 values
    swing: int              # cells found with the running swing's reachable sets
    unstopped: int          # the same without joint 2's stop band
    box: int                # cells found with Ω1 × Ω2
    jerk_limited: int       # of the box's cells, those a jerk-limited swing reaches (-1: not
                            # computed; `jerk_limited`)
    reasons: dict           # `Extension.reason` code -> cells, swing sets
    best_dy: float          # [m] q_y − d_y closest to 0 over the swing's reason-3 cells (NaN: none)


@dataclass(frozen=True)
class CycleDiagnosis:
    """A NoPlan cycle walked through its batting times."""

    t0: float
    reason: str             # the planner's `Reason` name
    detail: str
    after_plan: bool        # a plan was running (a later cycle)
    tries: tuple[TStarCells, ...]
    t_init: float = math.nan   # [s] the first t* tried (the running plan's in a later cycle)

    @property
    def verdict(self) -> str:
        """See the module docstring."""
        cells = [t for t in self.tries if t.stage == "cells"]
        if not cells:
            return "no_pose"
        if any(t.swing for t in cells):
            return "found"
        if any(t.unstopped for t in cells):
            return "stop_band"
        if not any(t.box for t in cells):
            return "beyond_velocity_limits"
        return "swing"


def replay(object_name: str, target: str, seed: int, throws: int, index: int,
           planner: dict | None = None) -> tuple[Any, list[Cycle], Any]:
    """Re-run throw `index` of the campaign (seed, throws); (episode, cycles, the planner)."""
    from wambat.model.arm import load_arm
    from wambat.sim.campaign import throw_generators
    from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode

    cycles: list[Cycle] = []
    made: list = []

    class Recording:
        def __init__(self, inner):
            self.inner, self.config = inner, inner.config

        def plan(self, estimate, arm_state, t0):
            result = self.inner.plan(estimate, arm_state, t0)
            cycles.append(Cycle(float(t0), estimate, arm_state, result))
            return result

    def factory(a, o, d):
        made.append(Recording(default_planner(a, o, d, **{**BEST, **(planner or {})})))
        return made[-1]

    gens = throw_generators(seed, throws)
    ep = run_episode(EpisodeSettings(object_name=object_name, target_name=target, arm="link"),
                     seed, index, gens[index], load_arm(), factory)
    # the first planner made is the loop's (the ready start, when used, makes a second)
    return ep, cycles, made[0].inner


def _box(space):
    """The space with joint k's reachable ω_k = Ω_k for every pose."""
    from wambat.trajectory import IntervalUnion

    m = space.poses.count
    unions = [IntervalUnion.from_bounds(np.full(m, space.limits[k].velocity[0]),
                                        np.full(m, space.limits[k].velocity[1]))
              for k in range(2)]
    return replace(space, reach1=unions[0], reach2=unions[1], reuse=None)


def _cells(space) -> tuple[np.ndarray, np.ndarray]:
    """(pose, ω2) of region mode's grid: every pose × `omega2_samples` values over Ω2."""
    lo, hi = space.limits[1].velocity
    grid = np.linspace(float(lo), float(hi), space.settings.omega2_samples)
    m = space.poses.count
    return np.repeat(np.arange(m), grid.size), np.tile(grid, m)


def _best_dy(space, ext) -> float:
    sel = np.flatnonzero(ext.reason == 3)
    if not sel.size:
        return math.nan
    lo, hi = space.omega1_range(ext.pose[sel], ext.omega2[sel])
    frac = np.linspace(0.0, 1.0, DY_SAMPLES)
    w1 = (lo[:, None] + (hi - lo)[:, None] * frac).ravel()
    om = np.stack([w1, np.repeat(ext.omega2[sel], DY_SAMPLES)], axis=-1)
    dy = space.objective(np.repeat(ext.pose[sel], DY_SAMPLES), om)
    dy = dy[np.isfinite(dy)]
    return float(dy[np.argmin(np.abs(dy))]) if dy.size else math.nan


def jerk_limited(space, limits, pose: np.ndarray, omega2: np.ndarray,
                 omega1: np.ndarray) -> int:
    """How many states (pose, ω1, ω2) (K,) each joint reaches from its state at t_a at exactly
    τ with zero acceleration at t* by a jerk-limited motion within its angle, velocity,
    acceleration and jerk limits (`ruckig_generator.solve`, time-optimal profiles stretched to
    τ: a lower bound of what the arm can do). From α(t*) = 0 the stop's velocity never passes
    ω_k, so each such state can also be stopped within Ω_k (the joint stops' travel aside)."""
    from wambat.trajectory import Terminal
    from wambat.trajectory.ruckig_generator import solve

    count = 0
    for p, w1, w2 in zip(pose, omega1, omega2, strict=True):
        phi = space.poses.phi[int(p)]
        if all(solve(space.start[k], Terminal(float(phi[k]), float(w)), space.tau, limits[k],
                     target_acceleration=0.0).ok for k, w in ((1, w2), (0, w1))):
            count += 1
    return count


def _at(planner, state, start, t_star: float, t_a: float, jerk: bool = False) -> TStarCells:
    from wambat.planning.stopping import stoppable_space
    from wambat.planning.types import NoPlan

    pred = planner.predict(state, t_star)
    space = planner.space_at(pred, start, t_a)
    if isinstance(space, NoPlan):
        return TStarCells(t_star, t_star - t_a, "no_pose", 0, 0, 0, 0, -1, {}, math.nan)
    cut, _ = stoppable_space(space, planner.stop_limits)
    pose, omega2 = _cells(space)
    ext = cut.extend(pose, omega2, tabulate=False, solve=False)
    unstopped = space.extend(pose, omega2, tabulate=False, solve=False)
    box = _box(space).extend(pose, omega2, tabulate=False, solve=False)
    f = np.flatnonzero(box.found)
    reached = jerk_limited(space, planner.limits, pose[f], omega2[f], box.omega1[f]) \
        if jerk else -1
    reasons = {int(r): int(c) for r, c in zip(*np.unique(ext.reason, return_counts=True),
                                              strict=True)}
    return TStarCells(t_star, t_star - t_a, "cells", int(pose.size), int(ext.found.sum()),
                      int(unstopped.found.sum()), int(box.found.sum()), reached, reasons,
                      _best_dy(cut, ext))


def diagnose(planner, cycle: Cycle, jerk: bool = False) -> CycleDiagnosis:
    """Walk a cycle's batting times (module docstring) with the loop's `planner` (a cycle that
    planned has reason "PLAN"); jerk: also count the box's cells a jerk-limited swing reaches
    (`jerk_limited`, ~0.5 ms per cell)."""
    from wambat.planning.types import ObjectState

    state = ObjectState.from_estimate(cycle.estimate)
    s = planner.config.settings
    t_a = cycle.t0 + planner.config.tau_p
    start = planner._start(cycle.arm, t_a)
    t_init = planner.initial_t_star(state, cycle.arm, t_a) if start is not None else None
    tries: list[TStarCells] = []
    if t_init is not None and math.isfinite(t_init) and t_init >= t_a:
        away = 0
        for i in range(s.max_tries):
            k = (i + 1) // 2
            t_star = t_init + (k if i % 2 else -k) * s.delta_t
            if t_star - t_a < s.min_swing:
                continue
            if float(np.hypot(*planner.predict(state, t_star).position)) > planner.reach:
                tries.append(TStarCells(t_star, t_star - t_a, "out_of_reach", 0, 0, 0, 0,
                                        -1, {}, math.nan))
                away += 1
                if away >= 2:
                    break
                continue
            away = 0
            tries.append(_at(planner, state, start, t_star, t_a, jerk))
    r = cycle.result
    reason, detail = ("PLAN", "") if getattr(r, "found", False) else (r.reason.name, r.detail)
    return CycleDiagnosis(cycle.t0, reason, detail, cycle.arm.running is not None, tuple(tries),
                          math.nan if t_init is None else float(t_init))


def scan(planner, cycle: Cycle, span: float, jerk: bool = False) -> tuple[TStarCells, ...]:
    """Ξ's cells at every t* = t_init + k δt within ±`span` [s] of the cycle's first t*
    (the running plan's t* in a later cycle), those within `min_swing` of t_a and beyond the
    reach left out: where, beyond the batting times the planner tried, states exist."""
    from wambat.planning.types import ObjectState

    state = ObjectState.from_estimate(cycle.estimate)
    s = planner.config.settings
    t_a = cycle.t0 + planner.config.tau_p
    start = planner._start(cycle.arm, t_a)
    t_init = planner.initial_t_star(state, cycle.arm, t_a) if start is not None else None
    if t_init is None or not math.isfinite(t_init):
        return ()
    n = int(round(span / s.delta_t))
    out = []
    for k in range(-n, n + 1):
        t_star = t_init + k * s.delta_t
        if t_star - t_a < s.min_swing or float(np.hypot(
                *planner.predict(state, t_star).position)) > planner.reach:
            continue
        out.append(_at(planner, state, start, t_star, t_a, jerk))
    return tuple(out)


def nearest_found(cells: Sequence[TStarCells], t_init: float) -> float:
    """|t* − t_init| [s] of the nearest t* with a swing-reachable state (inf: none)."""
    found = [abs(c.t_star - t_init) for c in cells if c.swing]
    return min(found) if found else math.inf


def summarize(diagnoses: Sequence[CycleDiagnosis]) -> dict:
    """Counts of verdicts over the later cycles' NO_TASK / NO_OMEGA* NoPlans."""
    later = [d for d in diagnoses if d.after_plan]
    return {"cycles": len(diagnoses), "later": len(later),
            "verdicts_later": dict(Counter(d.verdict for d in later)),
            "verdicts_first": dict(Counter(d.verdict for d in diagnoses if not d.after_plan))}


SEARCH_REASONS = ("NO_OMEGA2", "NO_OMEGA1", "NO_TASK")


def _main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("object")
    p.add_argument("target")
    p.add_argument("indices", type=lambda v: [int(x) for x in v.split(",")])
    p.add_argument("--seed", type=int, default=14)
    p.add_argument("--throws", type=int, default=50)
    p.add_argument("--jerk", action="store_true", help="count the jerk-limited cells too")
    a = p.parse_args(argv)
    for k in a.indices:
        ep, cycles, planner = replay(a.object, a.target, a.seed, a.throws, k)
        failed = [c for c in cycles
                  if not c.result.found and c.result.reason.name in SEARCH_REASONS]
        diags = [diagnose(planner, c) for c in failed]
        if a.jerk:     # the jerk-limited cells where the swing or the stop band emptied Ξ
            diags = [diagnose(planner, c, True) if d.verdict in ("swing", "stop_band") else d
                     for c, d in zip(failed, diags, strict=True)]
        row = {"index": k, "cause": None if ep.failure is None else ep.failure.value,
               "plans": ep.plans, **summarize(diags),
               "cycles": [{"t0": d.t0, "t_init": d.t_init, "after_plan": d.after_plan,
                           "reason": d.reason, "verdict": d.verdict,
                           "tries": [t.__dict__ for t in d.tries]} for d in diags]}
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    _main()
