"""`make demo`'s main job: a short closed-loop campaign for each object (issue 14).

For the ball (→ the board), the dumbbell (→ the pins) and the square (→ the net): N throws of
`wambat.sim.campaign.run_campaign` under the default noise model, each object's campaign in
`out/<object>/` (`episodes.jsonl`, `series/`, `summary.json`, `outcome.png`), and one table of
successes, 95 % Wilson intervals, failures by cause and wall times, printed and written to
`out/summary.json`. A miss is a result, not an error: only bad settings raise (`InputError`,
before the first throw).

The paper's real robot for comparison (Section 8): ball 50.0 % of 46, dumbbell 14.8 % of 182,
square 20.3 % of 59.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from wambat.config import load_experiments
from wambat.errors import InputError

__all__ = ["DEMO_OBJECTS", "PAPER_ROBOT", "DemoCampaigns", "format_table", "run_demo_campaigns"]

DEMO_OBJECTS = ("pingpong", "dumbbell", "square")
# Section 8's real-robot results: (successes, throws)
PAPER_ROBOT = {"pingpong": (23, 46), "dumbbell": (27, 182), "square": (12, 59)}


@dataclass(frozen=True)
class DemoCampaigns:
    """What `wambat demo` runs: `throws` per object, one seed, the planner's settings."""

    throws: int = 20
    seed: int = 0
    workers: int = 0                                     # 0: one per core
    objects: tuple[str, ...] = DEMO_OBJECTS
    planner: dict = field(default_factory=dict)          # PlannerSettings fields
    configuration: str = "default"                       # the planner's name in the table
    online_coefficients: bool = False                    # e_d, e_m estimated online (Sec. 9.1)

    def __post_init__(self) -> None:
        bad = [o for o in self.objects if o not in DEMO_OBJECTS]
        if bad or not self.objects:
            raise InputError(f"objects = {list(self.objects)!r} must be among "
                             f"{', '.join(DEMO_OBJECTS)}")


def _target(obj: str) -> str:
    """The object's experiment of Section 8 (the first target batted with it)."""
    return next(n for n, t in load_experiments().targets.items() if t.object == obj)


def run_demo_campaigns(settings: DemoCampaigns, out: Path, progress: bool = True,
                       planner_factory: Callable | None = None) -> dict:
    """Run the campaigns (see the module docstring); returns the table as a dict.

    planner_factory: None for `wambat.planning.Planner` with `settings.planner`, else as
    `run_campaign`'s (a stand-in for tests).
    """
    from wambat.planning.settings import PlannerSettings
    from wambat.sim.campaign import CampaignSettings, run_campaign
    from wambat.sim.closed_loop import EpisodeSettings

    PlannerSettings(**settings.planner)  # a bad field is refused before the first throw
    campaigns = [CampaignSettings(
        episode=EpisodeSettings(object_name=obj, target_name=_target(obj),
                                online_coefficients=settings.online_coefficients),
        throws=settings.throws, seed=settings.seed, workers=settings.workers,
        planner=dict(settings.planner)) for obj in settings.objects]
    out = Path(out)
    start = time.perf_counter()
    rows = []
    for campaign in campaigns:
        name = campaign.episode.object_name
        summary = run_campaign(campaign, out=out / name, progress=progress,
                               planner_factory=planner_factory).summary()
        hits, n = PAPER_ROBOT[name]
        rows.append({
            "object": name, "target": summary["target"], "throws": summary["throws"],
            "successes": summary["successes"], "success_rate": summary["success_rate"],
            "wilson_95": summary["wilson_95"],
            "failures": {k: v for k, v in summary["failures"].items() if v},
            "wall_time_s": summary["wall_time_s"], "workers": summary["workers"],
            "paper_robot": {"successes": hits, "throws": n, "rate": hits / n},
            "outputs": {"episodes": str(out / name / "episodes.jsonl"),
                        "summary": str(out / name / "summary.json"),
                        "plot": str(out / name / "outcome.png")}})
    table = {"seed": settings.seed, "configuration": settings.configuration,
             "planner": dict(settings.planner), "noise": "default (docs/simulator.md)",
             "online_coefficients": settings.online_coefficients,
             "campaigns": rows, "wall_time_s": time.perf_counter() - start}
    (out / "summary.json").write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")
    table["table"] = format_table(table)
    return table


def format_table(table: dict) -> str:
    """The campaigns as a plain-text table (one row per object)."""
    head = (f"{'object':<9} {'target':<6} {'hits':>7} {'rate':>6} {'Wilson 95 %':>15} "
            f"{'paper robot':>12} {'wall':>7}  failures")
    coefficients = "online" if table.get("online_coefficients") else "Table 2's"
    lines = [f"closed-loop campaigns, seed {table['seed']}, planner {table['configuration']} "
             f"({coefficients} e_d, e_m), default noise model", head, "-" * len(head)]
    for r in table["campaigns"]:
        lo, hi = r["wilson_95"]
        paper = r["paper_robot"]
        causes = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in r["failures"].items())
        lines.append(f"{r['object']:<9} {r['target']:<6} {r['successes']:>3}/{r['throws']:<3} "
                     f"{100 * r['success_rate']:>5.1f}% {f'[{lo:.2f}, {hi:.2f}]':>15} "
                     f"{100 * paper['rate']:>5.1f}% of {paper['throws']:<3} "
                     f"{r['wall_time_s']:>6.0f}s  {causes or 'none'}")
    lines.append(f"total wall time {table['wall_time_s']:.0f} s; episodes, plots and JSON "
                 f"under {Path(table['campaigns'][0]['outputs']['episodes']).parent.parent}")
    return "\n".join(lines)
