"""`wambat info`: the planar arm derived from the WAM model, and the installed libraries."""

from __future__ import annotations

import argparse
from importlib import metadata

import numpy as np

from wambat import __version__
from wambat.arm import load_arm
from wambat.config import load_arm as load_arm_config
from wambat.validate import finite_array

REFERENCE_POSE = (-0.1563, 1.9659)  # eq. (66): the arm's pose at the dumbbell strike [rad]
LIBRARIES = ("pin", "ruckig", "toppra", "osqp", "numpy", "scipy", "opencv-python-headless",
             "filterpy", "meshcat")  # distribution names


def register(subparsers, common) -> None:
    p = subparsers.add_parser("info", parents=[common],
                              help="the derived planar arm model and the installed libraries")
    p.add_argument("--pose", nargs=2, type=float, default=list(REFERENCE_POSE),
                   metavar=("PHI1", "PHI2"), help="reference pose [rad] (default: eq. (66))")
    p.set_defaults(func=run)


def library_versions() -> dict[str, str | None]:
    """Installed version of each key library (None if it is not installed)."""
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def run(args: argparse.Namespace) -> dict:
    arm = load_arm(load_arm_config(overrides=args.config))
    pose = finite_array("--pose", args.pose, shape=(2,))
    side_point = {name: arm.reference.frame_position(pose, frame)
                  for name, frame in arm.frame_names.items()}
    return {
        "wambat": __version__,
        "arm": arm.summary(),
        "reference_pose": {
            "phi": pose,
            "wam_q": arm.wam_from_planar(pose),
            "mass_matrix": arm.mass_matrix(pose),
            "mass_matrix_pinocchio_crba": arm.reference.mass_matrix(pose),
            "mass_matrix_eigenvalues": np.linalg.eigvalsh(arm.mass_matrix(pose)),
            "gravity_torque": arm.gravity_torque(pose),
            "bat_frames": side_point,
        },
        "libraries": library_versions(),
    }
