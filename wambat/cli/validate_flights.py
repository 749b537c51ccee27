"""`wambat validate-flights [DIR]`: fit and check the flight predictors on measured flights.

The logic is in `wambat.prediction.real_flights`; this module reads the files, prints the table and
optionally plots the per-flight errors.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wambat.cli._args import count, plot_file, real
from wambat.errors import InputError
from wambat.estimation.real_chain import ChainSettings
from wambat.output import Progress, save_figure
from wambat.prediction import PREDICTORS
from wambat.prediction.flight_data import DEFAULT_FLIGHT_DIR, load_flight_classes
from wambat.prediction.real_flights import (
    CLOCKS,
    DEFAULT_OUTLIER_GATE,
    DEFAULT_START,
    validate_class,
)

# its line in `wambat --help`, which reads it from this file without importing it
HELP = ("fit e_d, e_m·ω per flight class of measured flights and report the leave-one-out "
        "prediction errors of each predictor")


def register(subparsers, common) -> None:
    p = subparsers.add_parser("validate-flights", parents=[common], help=HELP)
    p.add_argument("directory", nargs="?", default=str(DEFAULT_FLIGHT_DIR), metavar="DIR",
                   help="folder of *.hdf5 flight files (default: tests/data/real-ball-flights)")
    p.add_argument("--start", type=real(0.0, 10.0, unit="s"), default=DEFAULT_START,
                   help="time after the first sample where predictions start [s] (0.1)")
    p.add_argument("--limit", type=count(2, 1_000_000), default=None,
                   help="use only the first N flights of each file (fast checks)")
    p.add_argument("--clock", choices=CLOCKS, default="frame",
                   help="time base: the camera frame clock inferred from the stamps (default) "
                        "or the recorded stamps (they jitter by about 0.3 ms)")
    p.add_argument("--outlier-gate", type=real(0.0, 1.0, unit="m"), default=DEFAULT_OUTLIER_GATE,
                   metavar="M",
                   help="drop samples further than M from their flight's own fit (0.01 m); "
                        "0 keeps every sample")
    p.add_argument("--per-flight", action="store_true", help="also list every flight")
    p.add_argument("--plot", metavar="PNG", type=plot_file, default=None,
                   help="plot the errors to this file")
    p.set_defaults(func=run, formatter=_print_table)


def run(args: argparse.Namespace) -> dict:
    if args.limit is not None and args.limit < 2:
        raise InputError(f"--limit = {args.limit} must be >= 2 (leave-one-out)")
    classes = load_flight_classes(Path(args.directory), limit=args.limit)
    total = sum(2 * len(c.flights) + 1 for c in classes)
    bar = Progress("validate-flights (fits)", total, enabled=not args.quiet)
    gate = args.outlier_gate if args.outlier_gate > 0 else None
    reports = [validate_class(c, t_start=args.start, progress=bar.update, outlier_gate=gate,
                              clock=args.clock, chain=ChainSettings()) for c in classes]
    bar.close()
    out = {
        "directory": str(args.directory),
        "t_start_s": args.start,
        "clock": args.clock,
        "outlier_gate_m": gate,
        "predictors": list(PREDICTORS),
        "error": "distance in the flight's vertical plane between the prediction from the "
                 "state at t_start (own whole-flight fit) and the last pre-bounce sample, "
                 "with leave-one-out class coefficients [m]",
        "chain": "per class and plan time t_plan [s after the first sample]: the flight's samples "
                 "up to t_plan fed to the HybridEstimator (leave-one-out coefficients, the other "
                 "flights' early residual template subtracted, R calibrated on the other "
                 "flights' NIS, "
                 "e_d and e_m*omega estimated online from the class prior), its estimate "
                 "predicted by RK4 to the same last sample; "
                 "median_error_ideal_m from the whole-flight fit's state at the same time; "
                 "velocity bias along the track against the whole-flight fit [m/s]; "
                 "chain_baseline: fixed coefficients, no template, R = 1.11e-5 m^2 (the issue's "
                 "first measurement); *_known_coefficients_m: the chain's filter, samples and R "
                 "with each flight's own whole-flight coefficients fixed (hindsight, a diagnostic "
                 "of the floor: the error left by the state known from the samples alone); "
                 "*_floor_m: per flight the root sum of squares of that and the ideal-state "
                 "error (the floor if the two parts were independent); *_crb_floor_m: the "
                 "Cramer-Rao floor (wambat.estimation.floor): per flight the bound of the "
                 "model's prediction at the target from the samples up to t_plan with the "
                 "chain's R(t) and class prior (crb_rms_m = sqrt(trace)), plus the hindsight "
                 "fit's miss at the target (model_error_m); the class median and worst "
                 "expected over seeded draws, crb_floor_target_fraction = the fraction of "
                 "draws with median <= 6 mm and worst <= 15 mm",
        "classes": [_class_row(r) for r in reports],
    }
    if args.per_flight:
        out["flights"] = [{**vars(fp)} for r in reports for fp in r.per_flight]
    if args.plot:
        _plot(reports, Path(args.plot))
        out["plot"] = str(args.plot)
    return out


def _class_row(r) -> dict:
    return {
        "class": r.name, "flights": r.flights,
        "e_d": r.e_d, "e_m_omega": r.k, "sigma_e_d": r.sigma_e_d, "sigma_e_m_omega": r.sigma_k,
        "e_d_eq105": r.e_d_linear, "e_m_omega_eq105": r.k_linear,
        "median_error_m": r.median_error, "worst_error_m": r.worst_error,
        "median_fit_rms_m": float(np.median([fp.fit_rms for fp in r.per_flight])),
        "own_e_d_std": r.own_e_d_std, "own_e_m_omega_std": r.own_k_std,
        "median_error_own_coefficients_m": r.median_own_coefficients_error,
        "median_error_own_e_d_m": r.median_own_e_d_error,
        "median_error_own_e_m_omega_m": r.median_own_k_error,
        "median_error_rk4_bootstrap_se_m": r.median_error_bootstrap_se,
        "median_error_reference_integration_m": r.median_reference_error,
        "max_rk4_to_reference_integration_m": r.max_rk4_to_reference,
        "dropped_samples": int(sum(fp.dropped for fp in r.per_flight)),
        "frame_clock_flights": int(sum(fp.regular_clock for fp in r.per_flight)),
        "chain": [_chain_row(c) for c in r.chain],
        "chain_baseline": [_chain_row(c) for c in r.chain_baseline],
        "chain_note": r.chain_note,
    }


def _chain_row(c) -> dict:
    return {"t_plan": c.t_plan, "median_error_m": c.median_error_m,
            "worst_error_m": c.worst_error_m, "median_error_ideal_m": c.median_error_ideal_m,
            "worst_error_ideal_m": c.worst_error_ideal_m, "mean_nis": c.mean_nis,
            "nis_band_95": list(c.nis_band), "mean_nees": c.mean_nees,
            "nees_band_95": list(c.nees_band), "velocity_bias_m_s": c.velocity_bias_m_s,
            "velocity_sigma_m_s": c.velocity_sigma_m_s,
            "median_prediction_rms_m": c.median_prediction_rms_m,
            "mean_prediction_nees": c.mean_prediction_nees,
            "prediction_nees_band_95": list(c.prediction_nees_band), "converged": c.converged,
            "gated_frames": c.gated_frames, "lost_tracks": c.lost_tracks,
            "flights": c.flights, "measurement_noise_m2": c.measurement_noise_m2,
            "median_error_known_coefficients_m": c.median_error_known_coefficients_m,
            "worst_error_known_coefficients_m": c.worst_error_known_coefficients_m,
            "median_prediction_rms_known_coefficients_m":
                c.median_prediction_rms_known_coefficients_m,
            "median_error_floor_m": c.median_error_floor_m,
            "worst_error_floor_m": c.worst_error_floor_m,
            "median_error_crb_floor_m": c.median_error_crb_floor_m,
            "worst_error_crb_floor_m": c.worst_error_crb_floor_m,
            "crb_floor_target_fraction": c.crb_floor_target_fraction,
            "median_crb_rms_m": c.median_crb_rms_m,
            "median_model_error_m": c.median_model_error_m,
            "crb_floor_per_flight": [
                {"flight": fp.name, "samples": fp.samples, "crb_rms_m": fp.crb_rms_m,
                 "model_error_m": float(np.linalg.norm(fp.model_error)), "rms_m": fp.rms_m}
                for fp in c.crb_floor_flights]}


def _print_table(result: dict) -> None:
    names = result["predictors"]
    head = f"{'class':24s} {'n':>3s} {'e_d':>7s} {'e_m·ω':>7s}  " + "  ".join(
        f"{n + ' med/max [mm]':>24s}" for n in names)
    print(head)
    for row in result["classes"]:
        med, worst = row["median_error_m"], row["worst_error_m"]
        cells = "  ".join(f"{1e3 * med[n]:11.1f} / {1e3 * worst[n]:8.1f}" for n in names)
        print(f"{row['class']:24s} {row['flights']:3d} {row['e_d']:7.4f} {row['e_m_omega']:7.3f}  "
              f"{cells}")
    print("chain (estimator at t_plan -> last sample), median / worst [mm], ideal-state and "
          "own-coefficient medians in brackets:")
    for row in result["classes"]:
        cells = "  ".join(
            f"{c['t_plan']:.2f}s {1e3 * c['median_error_m']:5.1f} / {1e3 * c['worst_error_m']:5.1f}"
            f" ({1e3 * c['median_error_ideal_m']:4.1f}; own coefficients"
            f" {1e3 * c['median_error_known_coefficients_m']:4.1f}) NIS {c['mean_nis']:4.2f}"
            f" lost {c['lost_tracks']}" for c in row["chain"])
        print(f"{row['class']:24s} {cells or row['chain_note']}")
    if "plot" in result:
        print(f"plot: {result['plot']}")


def _plot(reports, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(reports), figsize=(4 * len(reports), 4), sharey=True,
                             squeeze=False)
    for ax, r in zip(axes[0], reports, strict=True):
        names = list(r.median_error)
        data = [[1e3 * fp.errors[n] for fp in r.per_flight] for n in names]
        ax.boxplot(data, tick_labels=names)
        ax.set_yscale("log")
        ax.set_title(f"{r.name} ({r.flights})", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("error at last pre-bounce sample [mm]")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)  # through a temporary name: nothing half-written
    plt.close(fig)
