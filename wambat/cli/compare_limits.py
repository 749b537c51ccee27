"""`wambat compare-limits`: terminal states reachable at t* by the quartic and by ruckig.

    wambat compare-limits --joint 2 --tau 0.3 [--start ANGLE VEL ACC] --json --plot out.png
"""

from __future__ import annotations

import argparse

from wambat.cli._args import count, plot_file, real
from wambat.config import load_arm
from wambat.errors import InputError
from wambat.trajectory.base import StartState, validate_problem
from wambat.trajectory.compare import compare, plot_regions
from wambat.validate import positive

MAX_TAU = 10.0  # [s] longer than any swing of the paper's flights (t* − t_a below 1 s)
MAX_SAMPLES = 1001  # --n-phi, --n-grid: 1001² ruckig problems already take minutes
MAX_ACCELERATIONS = 101


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "area of terminal states reachable at t* by the quartic vs ruckig (PNG + JSON)"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("compare-limits", parents=[common], help=HELP)
    p.add_argument("--joint", type=int, choices=(1, 2), required=True,
                   help="the paper's joint J1 (WAM j2) or J2 (WAM j4)")
    p.add_argument("--tau", type=real(0.0, MAX_TAU, lo_open=True, unit="s"), required=True,
                   help=f"duration t* − t_a [s], at most {MAX_TAU:g}")
    p.add_argument("--start", type=real(), nargs=3, metavar=("ANGLE", "VEL", "ACC"),
                   help="state at t_a [rad, rad/s, rad/s²] (default: mid-range at rest)")
    p.add_argument("--plot", metavar="PNG", type=plot_file,
                   help="write the plot to this file (PNG, or another format matplotlib writes)")
    p.add_argument("--n-phi", type=count(3, MAX_SAMPLES), default=81,
                   help="φ samples for ruckig (default 81)")
    p.add_argument("--n-grid", type=count(3, MAX_SAMPLES), default=41,
                   help="ω samples per φ for ruckig before bisection (default 41)")
    p.add_argument("--n-acceleration", type=count(1, MAX_ACCELERATIONS), default=5,
                   help="terminal accelerations tried over Ψ for ruckig (default 5)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> dict:
    tau = positive("--tau", args.tau)
    if args.n_phi < 3 or args.n_grid < 3 or args.n_acceleration < 1:
        raise InputError(f"--n-phi = {args.n_phi}, --n-grid = {args.n_grid} must be >= 3 and "
                         f"--n-acceleration = {args.n_acceleration} >= 1")
    arm = load_arm(overrides=args.config) if args.config else load_arm()
    limits = arm.joints[args.joint - 1]
    if args.start is None:
        start = StartState(0.5 * (limits.angle[0] + limits.angle[1]), 0.0, 0.0)
    else:
        start = StartState(*args.start)
    validate_problem(start, tau, limits)
    quartic, ruckig, ratio = compare(
        start, tau, limits, n_phi_ruckig=args.n_phi,
        ruckig_options={"n_grid": args.n_grid, "n_acceleration": args.n_acceleration})
    result = {
        "joint": args.joint, "tau": tau,
        "start": {"angle": float(start.angle), "velocity": float(start.velocity),
                  "acceleration": float(start.acceleration)},
        "limits": {"angle": limits.angle, "velocity": limits.velocity,
                   "acceleration": limits.acceleration, "jerk": limits.jerk},
        "quartic": quartic.summary(),
        "ruckig": ruckig.summary() | {"jerk_limit": max(-limits.jerk[0], limits.jerk[1]),
                                      "n_grid": args.n_grid,
                                      "n_acceleration": args.n_acceleration,
                                      "method": "sampled search + bisection (not closed form)"},
        "area_ratio": ratio,
    }
    if args.plot:
        title = (f"Joint J{args.joint}: terminal states reachable at t* = t_a + {tau:g} s from "
                 f"(φ, ω, ψ) = ({float(start.angle):.3g}, {float(start.velocity):.3g}, "
                 f"{float(start.acceleration):.3g})\nruckig/quartic area ratio "
                 f"{ratio:.2f}; ruckig jerk limit {result['ruckig']['jerk_limit']:g} rad/s³")
        result["plot"] = str(plot_regions([quartic, ruckig], args.plot, title, limits, start))
    return result
