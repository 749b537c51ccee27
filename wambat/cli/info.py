"""`wambat info`: the planar arm derived from the WAM model, and the installed libraries."""

from __future__ import annotations

import argparse
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from wambat import __version__
from wambat.cli._args import plot_file, real
from wambat.config import load_arm as load_arm_config
from wambat.model.arm import load_arm
from wambat.output import save_figure
from wambat.validate import finite_array

REFERENCE_POSE = (-0.1563, 1.9659)  # eq. (66): the arm's pose at the dumbbell strike [rad]
OBJECT_AT_66 = (0.4764, 0.4693)    # Section 8: the dumbbell's predicted position at that strike [m]
LIBRARIES = ("pin", "ruckig", "toppra", "osqp", "numpy", "scipy", "opencv-python-headless",
             "filterpy", "meshcat")  # distribution names


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "the derived planar arm model and the installed libraries"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("info", parents=[common], help=HELP)
    p.add_argument("--pose", nargs=2, type=real(unit="rad"), default=list(REFERENCE_POSE),
                   metavar=("PHI1", "PHI2"), help="reference pose [rad] (default: eq. (66))")
    p.add_argument("--plot", metavar="PNG", type=plot_file,
                   help="also draw the arm at the WAM's zero and at the reference pose into "
                        "this PNG file")
    p.set_defaults(func=run)


def library_versions() -> dict[str, str | None]:
    """Installed version of each key library (None if it is not installed)."""
    out: dict[str, str | None] = {}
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
    result = {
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
    if args.plot:
        result["plot"] = draw(arm, pose, Path(args.plot))
    return result


def _polyline(arm, phi, frames_and_points) -> np.ndarray:
    """Planar points (n, 2) of (frame, local point) pairs placed by Pinocchio at pose phi."""
    model, data = arm.model, arm.model.createData()
    pin.framesForwardKinematics(model, data, arm.wam_from_planar(phi))
    pts = [data.oMf[model.getFrameId(f)].act(np.asarray(p, dtype=float))
           for f, p in frames_and_points]
    return arm.derived.to_planar(np.array(pts))


def draw(arm, pose: np.ndarray, path: Path) -> str:
    """Two panels: the arm at the WAM's zero (q = 0) and at `pose`, in Π. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zero = arm.planar_from_wam(np.zeros(2))
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.6))
    for ax, phi, title in ((axes[0], zero, "WAM zero, q = (0, 0)"),
                           (axes[1], pose, f"pose φ = ({pose[0]:.4f}, {pose[1]:.4f})")):
        body = _polyline(arm, phi, [("wam_link2", (0, 0, 0)), ("wam_link2", (0, 0, 0.55)),
                                    ("wam_link3", (0, 0, 0)), ("wam_link4", (0, 0, 0)),
                                    ("wam_link4", (0, 0, 0.36)), ("bat_mount", (0, 0, 0))])
        ax.plot(body[:, 0], body[:, 1], "-", color="0.55", lw=7, solid_capstyle="round",
                label="WAM links (upper arm, elbow offsets, forearm)")
        end = arm.link2_end(phi)
        elbow = arm.l1 * np.array([np.cos(phi[0]), np.sin(phi[0])])
        ax.plot([0, elbow[0], end[0]], [0, elbow[1], end[1]], "k--o", lw=1.5, ms=5,
                label=f"planar links l1 = {arm.l1:.4f}, l2 = {arm.l2:.4f} m")
        h = arm.face_offset
        corners = np.array([arm.contact_point(phi, -s * t, 1, offset=o)
                            for s, t, o in ((1, 0, h), (1, arm.l_b, h), (1, arm.l_b, -h),
                                            (1, 0, -h), (1, 0, h))])
        ax.fill(corners[:, 0], corners[:, 1], color="#c8964f",
                label=f"bat, l_b = {arm.l_b:.2f} m, {2 * h:.3f} m thick")
        mid = arm.contact_point(phi, -arm.l_b / 2, 1)
        for side, col, name in ((1, "tab:red", "front n̂"), (-1, "tab:blue", "back n̂")):
            p = mid + side * h * arm.normal(phi, 1)
            n = 0.12 * arm.normal(phi, side)
            ax.annotate("", p + n, p, arrowprops=dict(arrowstyle="->", color=col, lw=2))
            ax.text(*(p + 1.15 * n), name, color=col, ha="center", va="center")
        ax.set_title(title)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [m] (Π, right)")
        ax.set_ylabel("y [m] (up)")
        ax.set_xlim(-0.6, 0.8)
        ax.set_ylim(-0.35, 1.3)
    axes[1].plot(*OBJECT_AT_66, "o", color="tab:orange", ms=10,
                 label="dumbbell centre predicted at the strike (Section 8)")
    axes[0].legend(loc="lower left", fontsize=8)
    axes[1].legend(loc="upper left", fontsize=8)
    fig.suptitle(f"Planar arm from robots/wam4_bat.urdf: φ_b = {arm.phi_b:.4f} rad, "
                 "offsets φ − q = ({:.4f}, {:.4f}) rad".format(*arm.derived.offsets))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return str(path)
