"""The chain's variants on the measured flights, side by side (issue 17; docs/estimation.md).

`python -m wambat.studies.chain_variants [--json] [--limit N] [--variants a,b]` runs every
flight class of `tests/data/real-ball-flights` through `wambat.prediction.real_flights` once
and then each variant below on the same flights (leave-one-out throughout), printing per class
and plan time the median / worst error at the last pre-bounce sample, the ideal-state figure,
the mean NIS (or whitened χ² per sample), the 4-D NEES with its 95 % band and the lost tracks.

Variants: the EKF chain as built (`default`: AR(1) noise), with white noise (the chain before
it), R(t) per coordinate, Huber weights, the coefficient prior's σ scaled, random-walk
coefficients (density c σ² per s), with process noise, with tighter NIS gates,
with the joint launch prior (×1, ×4, ×8 the other flights' covariance) and the launch state's
prior alone (×1), with each flight's own coefficients (hindsight: the floor's state part);
the batch MAP fit
(`wambat.studies.chain_batch`) with the chain's noise, split per coordinate, with AR(1)
correlated noise, and with the launch prior; the batch MAP estimator of
`wambat.estimation.real_batch` with the chain's AR(1) noise (`batch_map`) and with the
predictive Student's t prior (`batch_map_student`), with e_d, k drifting along the flight at
the other flights' split-fit rate, with and without the residual template
(`batch_map_drift`, `batch_map_drift_no_template`, `batch_map_no_template`), with Student's
t measurements of ν from the other flights' residuals (`batch_map_student_noise`); the EKF chain
with the predictive prior spread (`predictive_prior`) and with random-walk coefficients at
the rate derived from the other flights' split fits (`coefficient_walk_loo`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path

from wambat.estimation.real_batch import batch_chain as batch_chain_map
from wambat.estimation.real_chain import ChainFlight, ChainSettings, ChainSummary, run_chain
from wambat.prediction.flight_data import DEFAULT_FLIGHT_DIR, load_flight_classes
from wambat.prediction.real_flights import validate_class
from wambat.studies.chain_batch import BatchSettings, batch_chain

__all__ = ["VARIANTS", "run_variants"]

Variant = Callable[[list[ChainFlight]], tuple[ChainSummary, ...]]


def _ekf(**changes) -> Variant:
    return lambda flights: run_chain(flights, ChainSettings(**changes))[0]


def _known(flights: list[ChainFlight]) -> tuple[ChainSummary, ...]:
    """The own-coefficient errors in the error fields; the rest (NIS, NEES) is not theirs."""
    nan = float("nan")
    return tuple(replace(c, median_error_m=c.median_error_known_coefficients_m,
                         worst_error_m=c.worst_error_known_coefficients_m, mean_nis=nan,
                         mean_nees=nan, mean_prediction_nees=nan)
                 for c in run_chain(flights, ChainSettings())[0])


def _map(student: bool = False, drift: bool = False, student_noise: bool = False,
         **changes) -> Variant:
    return lambda flights: batch_chain_map(flights, ChainSettings(**changes), student,
                                           drift, student_noise).summaries


def _batch(**changes) -> Variant:
    return lambda flights: batch_chain(flights, ChainSettings(), BatchSettings(**changes))


VARIANTS: dict[str, Variant] = {
    "default": _ekf(),
    "white_noise": _ekf(noise_correlation=False),   # the chain until the AR(1) noise
    "per_coordinate_noise": _ekf(noise_per_coordinate=True),
    "per_coordinate_white": _ekf(noise_per_coordinate=True, noise_correlation=False),
    "huber_2": _ekf(huber_k=2.0),
    "huber_3": _ekf(huber_k=3.0),
    "coefficient_prior_x0.7": _ekf(coefficient_prior_scale=0.7),
    "coefficient_prior_x1.5": _ekf(coefficient_prior_scale=1.5),
    "coefficient_prior_x2": _ekf(coefficient_prior_scale=2.0),
    "coefficient_walk_1": _ekf(coefficient_random_walk=1.0),
    "coefficient_walk_2": _ekf(coefficient_random_walk=2.0),
    "coefficient_walk_4": _ekf(coefficient_random_walk=4.0),
    "process_noise_0.001": _ekf(process_noise=0.001),
    "process_noise_0.01": _ekf(process_noise=0.01),
    "launch_prior_1": _ekf(launch_prior=1.0),
    "launch_prior_4": _ekf(launch_prior=4.0),
    "launch_prior_8": _ekf(launch_prior=8.0),
    "launch_state_prior_1": _ekf(launch_prior=1.0, launch_prior_coupled=False),
    "gate_13.82": _ekf(gate_chi2=13.82),   # χ²₂ at 1 − 10⁻³
    "gate_9.21": _ekf(gate_chi2=9.21),     # χ²₂ at 1 − 10⁻²
    "own_coefficients_hindsight": _known,
    "batch": _batch(),
    "batch_per_coordinate": _batch(noise="per_coordinate"),
    "batch_ar1": _batch(noise="per_coordinate", ar1=True),
    "batch_launch_prior_1": _batch(launch_prior=1.0),
    # the fourth pass (docs/estimation.md): the estimator the floor bounds, priors and walk
    # rates derived from the other flights
    "batch_map": _map(),                           # wambat.estimation.real_batch, AR(1)
    "batch_map_student": _map(student=True),       # its prior the predictive Student's t
    "batch_map_drift": _map(drift=True),           # coefficients drifting at the others' rate
    "batch_map_drift_no_template": _map(drift=True, residual_template=False),
    "batch_map_no_template": _map(residual_template=False),
    "batch_map_student_noise": _map(student_noise=True),   # t measurements, ν from the others
    "predictive_prior": _ekf(predictive_prior=True),
    "coefficient_walk_loo": _ekf(coefficient_walk_from_flights=True),
}


def _row(c: ChainSummary) -> dict:
    """A summary as JSON: the per-flight floor bounds as their rms figures [m]."""
    row = asdict(c)
    row["crb_floor_flights"] = [{"flight": fp.name, "crb_rms_m": fp.crb_rms_m, "rms_m": fp.rms_m}
                                for fp in c.crb_floor_flights]
    return row


def run_variants(names: list[str], directory: Path = DEFAULT_FLIGHT_DIR,
                 limit: int | None = None) -> dict[str, dict[str, list[dict]]]:
    """{variant: {class: [summary per plan time as a dict]}}."""
    out: dict[str, dict[str, list[dict]]] = {n: {} for n in names}
    for cls in load_flight_classes(directory, limit=limit):
        flights = list(validate_class(cls, predictors=("rk4",)).chain_input)
        for n in names:
            out[n][cls.name] = [_row(c) for c in VARIANTS[n](flights)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m wambat.studies.chain_variants")
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help=f"comma-separated, of {list(VARIANTS)}")
    ap.add_argument("--limit", type=int, default=None, help="first N flights per class")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    names = [n for n in args.variants.split(",") if n]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        print(f"unknown variants {unknown}: valid are {list(VARIANTS)}", file=sys.stderr)
        return 2
    result = run_variants(names, limit=args.limit)
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    for n, classes in result.items():
        print(n)
        for cls, rows in classes.items():
            for c in rows:
                print(f"  {cls:22s} {c['t_plan']:.2f} s  {1e3 * c['median_error_m']:5.1f} / "
                      f"{1e3 * c['worst_error_m']:5.1f} mm (ideal "
                      f"{1e3 * c['median_error_ideal_m']:4.1f} / "
                      f"{1e3 * c['worst_error_ideal_m']:4.1f})  NIS {c['mean_nis']:5.2f}  NEES "
                      f"{c['mean_nees']:5.2f} [{c['nees_band'][0]:.1f}, {c['nees_band'][1]:.1f}]"
                      f"  lost {c['lost_tracks']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
