"""Throws and campaigns with the arm behind the link (`wambat.sim.link_backend`).

`run_linked_throw` runs one throw of a campaign with each plan streamed to an arm server on
the simulated clock (`RemoteArm`, through an `ArmClient`) or to the arm side in process
(`LocalArm`, what `EpisodeSettings(arm="link")` runs); `run_linked_campaign` runs a
campaign's throws one after another over one link (one client holds it). The in-process and
the streamed runs give the same episodes for a seed (tests/sim/test_link_default.py).
"""

from __future__ import annotations

from wambat.link.client import ArmClient
from wambat.sim.link_backend import LocalArm, RemoteArm

__all__ = ["run_linked_campaign", "run_linked_throw"]


def run_linked_throw(settings, seed: int, index: int, arm, planner_factory,
                     client: ArmClient | None = None):
    """Throw `index` of campaign `seed` (its `throw_generators` generator) with each plan
    through the link: to the server behind `client` (`RemoteArm`), else in process
    (`LocalArm`). Returns the `Episode`."""
    from wambat.sim.closed_loop import run_episode
    from wambat.sim.throws import throw_generators

    rng = throw_generators(seed, index + 1)[index]
    link = LocalArm if client is None else (
        lambda a, truth, rest: RemoteArm(client, a, truth, rest))
    return run_episode(settings, seed, index, rng, arm, planner_factory, arm_link=link)


def run_linked_campaign(settings, client: ArmClient | None, out=None, progress: bool = True):
    """A campaign (`wambat.sim.campaign.CampaignSettings`) whose throws, one after another,
    stream their plans to the server behind `client` (one link holder at a time; None: the
    arm side in process, `LocalArm`): the same
    throws and seeds as `run_campaign`, the arm behind the link. Returns the
    `CampaignResult` (written under `out` as `run_campaign` writes it)."""
    import functools
    import time
    from dataclasses import replace
    from pathlib import Path

    from wambat.model.arm import load_arm
    from wambat.output import Progress
    from wambat.sim.campaign import CampaignResult, write_outputs
    from wambat.sim.closed_loop import default_planner

    arm = load_arm()
    factory = functools.partial(default_planner, **settings.planner)
    episode = settings.episode if out is not None else replace(settings.episode,
                                                               record_series=False)
    bar = Progress(f"campaign {episode.object_name} -> {episode.target_name} over the link",
                   total=settings.throws, enabled=progress)
    t0 = time.perf_counter()
    episodes = []
    for k in range(settings.throws):
        episodes.append(run_linked_throw(episode, settings.seed, k, arm, factory, client))
        bar.update()
    bar.close()
    result = CampaignResult(settings, tuple(episodes), time.perf_counter() - t0, 1)
    if out is not None:
        write_outputs(result, Path(out))
    return result
