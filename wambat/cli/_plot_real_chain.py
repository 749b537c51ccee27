"""`wambat plot real-chain`: the estimator's chain on the measured flights (issue 17).

Per flight class: the error at the last pre-bounce sample against the plan time, for the ideal
state (the whole-flight fit, hindsight), the chain as built (the estimator on the samples up
to the plan time, with the other flights' residual template, calibrated R and online
coefficients) and the uncorrected chain the
issue first measured, and the same filter with each flight's own (hindsight) coefficients, the
state part of the floor; the Cramér–Rao floor (`wambat.estimation.floor`, black: the best any
estimator of the model can do from those samples, with the hindsight fit's miss at the target);
medians (lines) and worst flights (dashed), and below, the mean velocity
bias along the track against the whole-flight fit with the filter's mean σ. The numbers are
`wambat validate-flights`' `chain` (same run, `wambat.prediction.real_flights`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wambat.cli._args import count, plot_file, real

MAX_FLIGHTS_PER_CLASS = 1000


def register_plot(sub, common) -> None:
    p = sub.add_parser("real-chain", parents=[common],
                       help="estimator chain vs ideal state on the measured flights, per class")
    p.add_argument("--out", type=plot_file, default="chain.png")
    p.add_argument("--directory", default=None, metavar="DIR",
                   help="folder of *.hdf5 flight files (default: tests/data/real-ball-flights)")
    p.add_argument("--limit", type=count(2, MAX_FLIGHTS_PER_CLASS), default=None,
                   help="use only the first N flights of each file (fast checks)")
    p.add_argument("--plan-times", type=real(0.02, 0.5, unit="s"), nargs="+", default=None,
                   metavar="T",
                   help="plan times [s after the first sample] (default 0.10 0.125 ... 0.25)")
    p.set_defaults(func=_real_chain)


def _real_chain(args: argparse.Namespace) -> dict:
    from wambat.estimation.real_chain import ChainSettings
    from wambat.output import Progress
    from wambat.prediction.flight_data import DEFAULT_FLIGHT_DIR, load_flight_classes
    from wambat.prediction.real_flights import validate_class

    times = tuple(args.plan_times or np.round(np.arange(0.10, 0.2501, 0.025), 3))
    settings = ChainSettings(plan_times=tuple(float(t) for t in times))
    classes = load_flight_classes(Path(args.directory or DEFAULT_FLIGHT_DIR), limit=args.limit)
    bar = Progress("plot real-chain (fits)", sum(2 * len(c.flights) + 1 for c in classes),
                   enabled=not args.quiet)
    reports = [validate_class(c, predictors=("rk4",), progress=bar.update, chain=settings)
               for c in classes]
    bar.close()
    _draw(reports, Path(args.out))
    return {"out": str(args.out), "plan_times_s": list(times),
            "classes": {r.name: {"chain_median_mm": [1e3 * c.median_error_m for c in r.chain],
                                 "chain_worst_mm": [1e3 * c.worst_error_m for c in r.chain],
                                 "ideal_median_mm": [1e3 * c.median_error_ideal_m
                                                     for c in r.chain],
                                 "baseline_median_mm": [1e3 * c.median_error_m
                                                        for c in r.chain_baseline],
                                 "known_coefficients_median_mm": [
                                     1e3 * c.median_error_known_coefficients_m
                                     for c in r.chain],
                                 "crb_floor_median_mm": [1e3 * c.median_error_crb_floor_m
                                                         for c in r.chain],
                                 "crb_floor_worst_mm": [1e3 * c.worst_error_crb_floor_m
                                                        for c in r.chain],
                                 "velocity_bias_cm_s": [1e2 * c.velocity_bias_m_s
                                                        for c in r.chain],
                                 "baseline_velocity_bias_cm_s": [1e2 * c.velocity_bias_m_s
                                                                 for c in r.chain_baseline]}
                        for r in reports}}


def _draw(reports, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wambat.output import save_figure

    fig, axes = plt.subplots(2, len(reports), figsize=(3.6 * len(reports), 6.2), sharex=True,
                             squeeze=False, gridspec_kw={"height_ratios": [2, 1]})
    for j, r in enumerate(reports):
        t = [c.t_plan for c in r.chain]
        ax = axes[0][j]
        series = (("ideal state", "tab:green", [c.median_error_ideal_m for c in r.chain],
                   [c.worst_error_ideal_m for c in r.chain]),
                  ("chain", "tab:blue", [c.median_error_m for c in r.chain],
                   [c.worst_error_m for c in r.chain]),
                  ("chain, uncorrected", "tab:red", [c.median_error_m for c in r.chain_baseline],
                   [c.worst_error_m for c in r.chain_baseline]),
                  ("chain, own coefficients (hindsight)", "tab:purple",
                   [c.median_error_known_coefficients_m for c in r.chain],
                   [c.worst_error_known_coefficients_m for c in r.chain]))
        ax.plot(t, 1e3 * np.array([c.median_error_floor_m for c in r.chain]), "s:",
                color="0.45", ms=3, label="√(own² + ideal²) median")
        ax.plot(t, 1e3 * np.array([c.median_error_crb_floor_m for c in r.chain]), "-",
                color="k", lw=2, label="Cramér–Rao floor median")
        ax.plot(t, 1e3 * np.array([c.worst_error_crb_floor_m for c in r.chain]), "--",
                color="k", lw=1.2, label="worst")
        for label, color, med, worst in series:
            ax.plot(t, 1e3 * np.array(med), "o-", color=color, label=f"{label} median")
            ax.plot(t, 1e3 * np.array(worst), "--", color=color, alpha=0.6, label="worst")
        ax.axhline(6.0, color="0.5", lw=0.8, ls=":")
        ax.axhline(15.0, color="0.5", lw=0.8, ls=":")
        ax.set_title(f"{r.name} ({r.flights})", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.set_ylim(bottom=0)
        bx = axes[1][j]
        for label, color, rows in (("chain", "tab:blue", r.chain),
                                   ("uncorrected", "tab:red", r.chain_baseline)):
            bias = 1e2 * np.array([c.velocity_bias_m_s for c in rows])
            sig = 1e2 * np.array([c.velocity_sigma_m_s for c in rows])
            bx.plot(t, bias, "o-", color=color, label=f"{label} bias")
            bx.fill_between(t, bias - sig, bias + sig, color=color, alpha=0.15)
        bx.axhline(0.0, color="0.3", lw=0.8)
        bx.set_xlabel("plan time [s after first sample]")
        bx.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("error at last pre-bounce sample [mm]")
    axes[1][0].set_ylabel("velocity bias along track\n± filter σ [cm/s]")
    axes[0][0].legend(fontsize=6, ncol=1)
    axes[1][0].legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
