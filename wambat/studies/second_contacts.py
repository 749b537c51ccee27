"""Second contacts traced (docs/results.md, "Second contacts"): `python -m
wambat.studies.second_contacts EPISODES.jsonl [--replay OBJECT TARGET SEED N K,K,...]`.

- `strike_errors`: per struck throw of a campaign's `episodes.jsonl`, how the strike differed
  from the last plan: the object's angle at the contact against the plan's θ_o at t*
  (wrapped to ±180°), its centre [mm], the contact time after t* [ms], the post-impact speed
  and spin (true against planned); `by_cause` summarizes them per outcome;
- `replay`: re-runs throws of a campaign (the same seeds, the best configuration, the link's
  arm side) recording each switched-in plan, and asks for each struck one which pairing of
  the bodies after the strike touches again: the planner's own model (the plan's bat and
  follow-through against its predicted post-impact object: `planning.second_contact`), the
  planned bat against the true post-impact object, the simulated bat against the true
  object, and the simulated bat against the planned object — each by the simulator's
  distance sampled every 0.2 ms after the bodies first separate by 2 mm.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["by_cause", "replay", "strike_errors"]

BEST = {"predictor": "rk4", "generator": "quartic", "inertia": "arm", "mode": "region"}
WATCH, STEP, SEPARATION, TOUCH = 0.3, 2e-4, 2e-3, 1e-5   # [s], [s], [m], [m]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def strike_errors(episodes: Sequence[dict]) -> list[dict]:
    """One row per throw with a strike and a plan (see the module docstring)."""
    rows = []
    for e in episodes:
        im, lp = e.get("impact"), e.get("last_plan")
        if im is None or lp is None:
            continue
        ob, pl = im["object_before"], lp["object_at_t_star"]
        rows.append({
            "index": e["index"], "cause": e["outcome"]["failure_cause"] or "hit",
            "plans": e["plans"], "contact_after_t_star_ms": 1e3 * (im["time"] - lp["t_star"]),
            "angle_error_deg": math.degrees(_wrap(ob["angle"] - pl["angle"])),
            "centre_error_mm": 1e3 * float(np.hypot(*np.subtract(ob["position"],
                                                                  pl["position"]))),
            "speed_after": [float(np.hypot(*lp["velocity_after"])),
                            float(np.hypot(*im["object_after"]["velocity"]))],
            "spin_after": [float(lp["spin_after"]), float(im["object_after"]["spin"])]})
    return rows


def by_cause(rows: Sequence[dict]) -> dict:
    """Per outcome: count, median and largest |angle error| [deg], how many exceed 10°, and
    the median and smallest ratio of the true to the planned post-impact speed."""
    out: dict = {}
    for cause in sorted({r["cause"] for r in rows}):
        sel = [r for r in rows if r["cause"] == cause]
        ang = np.abs([r["angle_error_deg"] for r in sel])
        ratio = np.array([r["speed_after"][1] / r["speed_after"][0] for r in sel])
        out[cause] = {"n": len(sel), "angle_error_median_deg": float(np.median(ang)),
                      "angle_error_max_deg": float(ang.max()),
                      "angle_error_over_10deg": int(np.sum(ang > 10.0)),
                      "speed_ratio_median": float(np.median(ratio)),
                      "speed_ratio_min": float(ratio.min())}
    return out


def _second_touch(gap_at, t0: float) -> float | None:
    """The first time after t0 + the first separation (gap > 2 mm) at which the gap is at most
    1e-5 m, sampled every 0.2 ms over 0.3 s [s after t0]; None: none."""
    s = np.arange(0.0, WATCH, STEP)
    g = np.array([gap_at(t0 + x) for x in s])
    apart = np.flatnonzero(g > SEPARATION)
    if not apart.size:
        return None
    hit = np.flatnonzero(g[apart[0]:] <= TOUCH)
    return None if not hit.size else float(s[apart[0] + hit[0]])


def replay(object_name: str, target: str, seed: int, throws: int,
           indices: Sequence[int]) -> list[dict]:
    """Re-run throws `indices` of the campaign (seed, throws) and trace their strikes (module
    docstring). Times in ms after the strike (after t* for the planned object)."""
    from wambat.config import load_object
    from wambat.model.arm import load_arm
    from wambat.planning import second_contact as sc
    from wambat.prediction import get_predictor
    from wambat.sim.campaign import throw_generators
    from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode
    from wambat.sim.contact import bat_shape
    from wambat.sim.flight import fly
    from wambat.sim.shapes import distance, object_shape, place

    arm, obj = load_arm(), load_object(object_name)
    shape, pieces = object_shape(obj), sc.object_pieces(obj.shape, obj.geometry)
    plans: list = []

    class Recording:
        def __init__(self, inner):
            self.inner, self.config = inner, inner.config

        def plan(self, *args, **kwargs):
            result = self.inner.plan(*args, **kwargs)
            if getattr(result, "found", False):
                plans.append(result)
            return result

    def factory(a, o, d):
        return Recording(default_planner(a, o, d, **BEST))

    gens, rows = throw_generators(seed, throws), []
    for k in indices:
        plans.clear()
        ep = run_episode(EpisodeSettings(object_name=object_name, target_name=target,
                                         arm="link"), seed, k, gens[k], arm, factory)
        row: dict = {"index": k, "cause": None if ep.failure is None else ep.failure.value,
                     "plans": ep.plans}
        rows.append(row)
        if ep.strike is None or ep.last_plan is None:
            continue
        plan = [p for p in plans if abs(p.t0 - ep.last_plan["t0"]) < 1e-12][-1]
        motions = sc.motions_of(plan, arm, obj, get_predictor(BEST["predictor"]), WATCH)
        model = sc.check(arm, pieces, motions, WATCH, 1e-3, SEPARATION, 0.0)
        st, tc, ser = ep.strike, ep.true_coefficients, ep.series
        post = fly(st.object_after, WATCH + 0.05, tc["e_d"], tc["e_m"], tc["spin_decay_time"])

        def planned_bat(t, plan=plan, motions=motions):
            if t <= plan.t_star:
                return np.asarray(plan.trajectory.sample(np.array(t))[0])
            return np.array([float(j.sample(np.array(t - plan.t_star))[0])
                             for j in motions.joints])

        def actual_bat(t, ser=ser):
            return np.array([np.interp(t, ser.tick_t, ser.arm_angle[:, i]) for i in range(2)])

        def planned_obj(t, plan=plan, motions=motions):
            s = max(t - plan.t_star, 0.0)
            p, _ = motions.flight(np.array([s]))
            return p[0], motions.theta + motions.spin * s

        def true_obj(t, st=st, post=post):
            o = post.state(min(max(t, st.time), post.t_end))
            return o.position, o.angle

        def pairing(bat, body, t0):
            def gap_at(t):
                p, a = body(t)
                return distance(bat_shape(arm, bat(t)), place(shape, p, a)).gap
            touch = _second_touch(gap_at, t0)
            return None if touch is None else 1e3 * touch

        row.update({
            "second_contact_ms": None if ep.second_contact is None
            else 1e3 * (ep.second_contact - st.time),
            "model": None if model.clear else 1e3 * model.touch,
            "planned_bat_true_object": pairing(planned_bat, true_obj, st.time),
            "simulated_bat_true_object": pairing(actual_bat, true_obj, st.time),
            "simulated_bat_planned_object": pairing(actual_bat, planned_obj, plan.t_star)})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m wambat.studies.second_contacts")
    ap.add_argument("episodes", type=Path, help="a campaign's episodes.jsonl")
    ap.add_argument("--replay", nargs=5, default=None,
                    metavar=("OBJECT", "TARGET", "SEED", "N", "K,K"),
                    help="re-run these throws of the campaign and trace their strikes")
    args = ap.parse_args(argv)
    episodes = [json.loads(line) for line in args.episodes.read_text().splitlines() if line]
    rows = strike_errors(episodes)
    out: dict = {"by_cause": by_cause(rows), "throws": rows}
    if args.replay:
        name, target, seed, n, ks = args.replay
        out["replay"] = replay(name, target, int(seed), int(n),
                               [int(k) for k in ks.split(",")])
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
