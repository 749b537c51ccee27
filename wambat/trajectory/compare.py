"""Reachable terminal states (φ_k, ω_k) at t* of two generators, their areas and a plot.

For a start state at t_a and a duration τ, a generator's reachable set is
{(φ_k, ω_k) : its trajectory to (φ_k, ω_k) passes every limit}. Its area in the φ–ω plane
[rad²/s] is ∫ |reachable ω_k(φ_k)| dφ_k (trapezoid rule over a φ grid spanning the set's
support, found by a coarse pass over Φ; a set narrower than one coarse step can be missed). The
quartic's set is convex (an intersection of half-planes, see `quartic`), computed exactly per
φ on a fine grid; ruckig's (free terminal acceleration in Ψ, the jerk limit) by its sampled
search on a coarser grid. Used by `wambat compare-limits` and `wambat bench trajectory`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wambat.output import save_figure
from wambat.trajectory import make_generator
from wambat.trajectory.base import JointLimits, StartState
from wambat.trajectory.intervals import IntervalUnion

__all__ = ["Region", "compare", "plot_regions", "reachable_region"]

MAX_WIDENING = 10   # extra passes widening the φ grid by one coarse step at a reachable end


@dataclass(frozen=True)
class Region:
    """One generator's reachable set sampled on a φ grid.

    phi: (n,) [rad]; sets: IntervalUnion of shape (n,) of ω_k [rad/s]; area [rad²/s];
    seconds: time taken to compute it.
    """

    generator: str
    phi: np.ndarray
    sets: IntervalUnion
    area: float
    seconds: float

    def summary(self) -> dict:
        widths = self.sets.measure()
        reach = self.phi[widths > 0]
        return {"generator": self.generator, "area": self.area, "n_phi": int(len(self.phi)),
                "phi_range": [float(reach.min()), float(reach.max())] if len(reach) else None,
                "max_width": float(widths.max()), "seconds": self.seconds}


def reachable_region(generator: str, start: StartState, tau: float, limits: JointLimits,
                     n_phi: int, **options) -> Region:
    """The reachable set of `generator` ("quartic", "ruckig", "mpc") on n_phi angles.

    Two passes: n_phi angles over Φ find where the set is non-empty; then n_phi angles over
    that support widened by one coarse step on each side (so small regions get resolved),
    widened again while an end of the grid is still reachable.
    """
    gen = make_generator(generator, **options)
    t0 = time.perf_counter()
    coarse = np.linspace(limits.angle[0], limits.angle[1], n_phi)
    sets = gen.reachable_velocities(start, tau, limits, coarse)
    support = np.nonzero(sets.measure() > 0)[0]
    if len(support):
        step = coarse[1] - coarse[0]
        lo = max(limits.angle[0], coarse[support[0]] - step)
        hi = min(limits.angle[1], coarse[support[-1]] + step)
        for _ in range(MAX_WIDENING):   # widen while an end of the grid is still reachable
            phi = np.linspace(lo, hi, n_phi)
            sets = gen.reachable_velocities(start, tau, limits, phi)
            width = sets.measure()
            grow_lo = width[0] > 0 and lo > limits.angle[0]
            grow_hi = width[-1] > 0 and hi < limits.angle[1]
            if not (grow_lo or grow_hi):
                break
            lo = max(limits.angle[0], lo - step) if grow_lo else lo
            hi = min(limits.angle[1], hi + step) if grow_hi else hi
    else:
        phi = coarse
    seconds = time.perf_counter() - t0
    area = float(np.trapezoid(sets.measure(), phi))
    return Region(generator, phi, sets, area, seconds)


def compare(start: StartState, tau: float, limits: JointLimits, n_phi_quartic: int = 2001,
            n_phi_ruckig: int = 81, ruckig_options: dict | None = None
            ) -> tuple[Region, Region, float]:
    """Quartic and ruckig regions and area_ratio = ruckig area / quartic area (NaN if 0)."""
    quartic = reachable_region("quartic", start, tau, limits, n_phi_quartic)
    ruckig = reachable_region("ruckig", start, tau, limits, n_phi_ruckig,
                              **(ruckig_options or {}))
    ratio = ruckig.area / quartic.area if quartic.area > 0 else float("nan")
    return quartic, ruckig, ratio


def plot_regions(regions: list[Region], path: Path, title: str,
                 limits: JointLimits, start: StartState) -> Path:
    """Draw the regions in the φ–ω plane (filled, one colour each) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"quartic": "#1f77b4", "ruckig": "#ff7f0e", "mpc": "#2ca02c"}
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=120)
    for region in sorted(regions, key=lambda r: -r.area):
        c = colours.get(region.generator, "grey")
        lo, hi = region.sets.lo, region.sets.hi
        for k in range(lo.shape[-1]):
            has = np.isfinite(lo[:, k])
            ax.fill_between(region.phi, np.where(has, lo[:, k], 0), np.where(has, hi[:, k], 0),
                            where=has, color=c, alpha=0.35, linewidth=0,
                            label=f"{region.generator}: area {region.area:.3f} rad²/s"
                            if k == 0 else None)
            # NaN where an interval is absent breaks the outline there, so that a second
            # interval present at a few separate angles is not joined across the plot
            ax.plot(region.phi, np.where(has, lo[:, k], np.nan), color=c, lw=1.2)
            ax.plot(region.phi, np.where(has, hi[:, k], np.nan), color=c, lw=1.2)
    ax.axhline(limits.velocity[0], color="k", ls=":", lw=0.8)
    ax.axhline(limits.velocity[1], color="k", ls=":", lw=0.8, label="Ω limits")
    ax.plot([float(start.angle)], [float(start.velocity)], "k*", ms=10, label="start state")
    ax.set_xlabel("terminal angle φ_k at t* [rad]")
    ax.set_ylabel("terminal velocity ω_k at t* [rad/s]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    fig.tight_layout()
    path = save_figure(fig, path)  # through a temporary name: nothing half-written
    plt.close(fig)
    return path
