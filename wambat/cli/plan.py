"""`wambat plan`: one planning cycle (Algorithm 1, lines 7-18) from a given object state.

    wambat plan --object pingpong --target board --target-x 2.5 \\
        --state 0.37,0.40,-3.9,-3.4 --t0 0.2 --mode region --json

The state x, y, vx, vy[, theta, omega] is the object's at --t0 (world frame: joint 1 at the
origin, x right, y up; m, m/s, rad, rad/s). --arm-state gives φ1, φ2, ω1, ω2, ψ1, ψ2 at t0
(default: the ready pose at rest).
"""

from __future__ import annotations

import numpy as np

from wambat.cli._args import count, numbers, real
from wambat.config import OBJECT_NAMES, TARGET_KINDS
from wambat.planning import ArmState, ObjectState, Planner, PlannerConfig, PlannerSettings
from wambat.planning.report import result_summary
from wambat.planning.settings import GENERATOR_NAMES, INERTIA, LIMITS, MODES, PREDICTOR_NAMES

READY_POSE = (0.0, 1.6)   # [rad] the ready pose of the demo


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "one planning cycle from a given object state (Algorithm 1)"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("plan", parents=[common], help=HELP)
    p.add_argument("--object", choices=OBJECT_NAMES, default="pingpong")
    p.add_argument("--target", choices=TARGET_KINDS, default=None,
                   help="experiment target (default: the object's own)")
    p.add_argument("--target-x", type=real(unit="m"), default=None,
                   help="x of the target [m] (default: the middle of its range)")
    p.add_argument("--state", type=numbers((4, 6)), required=True,
                   metavar="x,y,vx,vy[,theta,omega]")
    p.add_argument("--t0", type=real(0.0, 100.0, unit="s"), default=0.0)
    p.add_argument("--arm-state", type=numbers((2, 4, 6)), default=None,
                   metavar="phi1,phi2[,w1,w2[,psi1,psi2]]")
    d = PlannerSettings.from_file()
    p.add_argument("--mode", choices=MODES, default=d.mode)
    p.add_argument("--predictor", choices=PREDICTOR_NAMES, default=d.predictor,
                   help="post-impact task test (53)")
    p.add_argument("--incoming-predictor", choices=PREDICTOR_NAMES, default=d.incoming_predictor)
    p.add_argument("--generator", choices=GENERATOR_NAMES, default=d.generator)
    p.add_argument("--inertia", choices=INERTIA, default=d.inertia)
    p.add_argument("--limits", choices=LIMITS, default=d.limits)
    p.add_argument("--contact-samples", type=count(2, 2000), default=d.contact_samples)
    p.add_argument("--omega2-samples", type=count(2, 2000), default=d.omega2_samples)
    p.set_defaults(func=run)


def run(args) -> dict:
    settings = PlannerSettings(mode=args.mode, predictor=args.predictor,
                               incoming_predictor=args.incoming_predictor,
                               generator=args.generator, inertia=args.inertia,
                               limits=args.limits, contact_samples=args.contact_samples,
                               omega2_samples=args.omega2_samples)
    config = PlannerConfig.load(args.object, args.target, args.target_x, settings=settings)
    x = args.state
    state = ObjectState(t=args.t0, position=np.array(x[:2]), velocity=np.array(x[2:4]),
                        theta=x[4] if len(x) == 6 else 0.0, omega=x[5] if len(x) == 6 else 0.0)
    a = list(args.arm_state or READY_POSE) + [0.0] * 6
    arm_state = ArmState(t=args.t0, angle=np.array(a[0:2]), velocity=np.array(a[2:4]),
                         acceleration=np.array(a[4:6]))
    result = Planner(config).plan(state, arm_state, args.t0)
    return result_summary(result, config)
