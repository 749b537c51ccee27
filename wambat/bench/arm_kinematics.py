"""Cost of the arm's kinematics and dynamics: closed forms (NumPy) vs Pinocchio.

Per call, for one state and for a batch of states: forward kinematics (the contact point
of eq. 42; Pinocchio: framesForwardKinematics + the bat frame placement), the contact
Jacobian (Pinocchio: computeFrameJacobian, LOCAL_WORLD_ALIGNED), the mass matrix
(Pinocchio: crba), inverse and forward dynamics (Pinocchio: rnea, aba) and the closed-form inverse
kinematics (45)-(49), which has no Pinocchio counterpart. Pinocchio batches are Python
loops over its per-state calls on the reduced 2-DOF model.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import pinocchio as pin

from wambat.bench import timeit_per_call
from wambat.config import load_arm as load_arm_config
from wambat.model.arm import load_arm
from wambat.model.arm import planar as K
from wambat.model.arm.ik import solve
from wambat.output import Progress

NAME = "kinematics"
HELP = "arm FK, Jacobian, mass matrix, dynamics and IK: closed form vs Pinocchio"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--batch", type=int, default=10_000, help="states per batched call")
    parser.add_argument("--pin-batch", type=int, default=1_000,
                        help="states per Pinocchio loop (per-state cost is reported)")
    parser.add_argument("--min-time", type=float, default=0.2, help="seconds per measurement")


def _entry(t: dict, n: int) -> dict:
    return {"n": n, "best_s": t["best_s"], "median_s": t["median_s"],
            "per_state_s": t["best_s"] / n}


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    from wambat.errors import InputError

    if args.batch < 1 or args.pin_batch < 1:
        raise InputError(f"--batch = {args.batch}, --pin-batch = {args.pin_batch} must be >= 1")
    arm = load_arm(load_arm_config(overrides=getattr(args, "config", [])))
    P, model, data = arm.planar, arm.model, arm.model.createData()
    rng = np.random.default_rng(42)
    (lo1, hi1), (lo2, hi2) = (j.angle for j in arm.limits)
    n, m = args.batch, args.pin_batch
    phi = np.stack([rng.uniform(lo1, hi1, n), rng.uniform(lo2, hi2, n)], -1)
    omega, alpha = rng.uniform(-5, 5, (n, 2)), rng.uniform(-60, 60, (n, 2))
    a, side = rng.uniform(-arm.l_b, 0.0, n), np.ones(n, dtype=int)
    c = K.contact_point(P, phi, a, side)
    nrm = K.normal(P, phi, side)
    ang = np.arctan2(nrm[:, 1], nrm[:, 0])
    q = arm.wam_from_planar(phi)
    qd, qdd = arm.derived.signs * omega, arm.derived.signs * alpha
    fid = arm.frame_ids["mount"]
    ranges = (arm.limits[0].angle, arm.limits[1].angle)
    q0, v0, a0 = q[0], qd[0], qdd[0]
    tau = K.inverse_dynamics(P, phi, omega, alpha)
    tau_q = arm.derived.signs * tau

    def pin_fk(qi):
        pin.framesForwardKinematics(model, data, qi)
        return data.oMf[fid].translation

    def pin_jac(qi):
        return pin.computeFrameJacobian(model, data, qi, fid,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    cases = {
        "forward_kinematics": (
            lambda: K.contact_point(P, phi[0], a[0], 1),
            lambda: K.contact_point(P, phi, a, side),
            lambda: pin_fk(q0),
            lambda: [pin_fk(qi) for qi in q[:m]]),
        "jacobian": (
            lambda: K.contact_jacobian(P, phi[0], a[0], 1),
            lambda: K.contact_jacobian(P, phi, a, side),
            lambda: pin_jac(q0),
            lambda: [pin_jac(qi) for qi in q[:m]]),
        "mass_matrix": (
            lambda: K.mass_matrix(P, phi[0]),
            lambda: K.mass_matrix(P, phi),
            lambda: pin.crba(model, data, q0),
            lambda: [pin.crba(model, data, qi) for qi in q[:m]]),
        "inverse_dynamics": (
            lambda: K.inverse_dynamics(P, phi[0], omega[0], alpha[0]),
            lambda: K.inverse_dynamics(P, phi, omega, alpha),
            lambda: pin.rnea(model, data, q0, v0, a0),
            lambda: [pin.rnea(model, data, qi, vi, ai)
                     for qi, vi, ai in zip(q[:m], qd[:m], qdd[:m], strict=True)]),
        "forward_dynamics": (
            lambda: K.forward_dynamics(P, phi[0], omega[0], tau[0]),
            lambda: K.forward_dynamics(P, phi, omega, tau),
            lambda: pin.aba(model, data, q0, v0, tau_q[0]),
            lambda: [pin.aba(model, data, qi, vi, ti)
                     for qi, vi, ti in zip(q[:m], qd[:m], tau_q[:m], strict=True)]),
        "inverse_kinematics": (
            lambda: solve(P, c[0], ang[0], side=1, ranges=ranges),
            lambda: solve(P, c, ang, side=1, ranges=ranges),
            None, None),
    }
    progress = Progress("bench kinematics", total=sum(2 + 2 * (v[2] is not None)
                                                      for v in cases.values()),
                        enabled=progress_enabled)
    out = {}
    for name, (cf1, cfn, pin1, pinm) in cases.items():
        entry: dict[str, Any] = {"closed_form": {}}
        entry["closed_form"]["scalar"] = _entry(timeit_per_call(cf1, args.min_time), 1)
        progress.update()
        entry["closed_form"]["batch"] = _entry(timeit_per_call(cfn, args.min_time), n)
        progress.update()
        if pin1 is not None and pinm is not None:
            entry["pinocchio"] = {"scalar": _entry(timeit_per_call(pin1, args.min_time), 1)}
            progress.update()
            entry["pinocchio"]["batch_loop"] = _entry(timeit_per_call(pinm, args.min_time), m)
            progress.update()
            entry["batch_speedup_closed_form_vs_pinocchio"] = (
                entry["pinocchio"]["batch_loop"]["per_state_s"]
                / entry["closed_form"]["batch"]["per_state_s"])
        out[name] = entry
    progress.close()
    return {"batch": n, "pinocchio_batch": m, "pinocchio": pin.__version__, "results": out}
