"""Loading the WAM's URDF into Pinocchio and measuring the planar arm from it.

Section 4.2 and Fig. 7 of Jia, Gardner and Mu (IJRR 2019): the WAM's joints 1 and 3 are
locked at `config.locked`; joints 2 and 4 are the paper's J1 and J2. `derive` measures,
at the reduced model's zero, the plane Π (normal = the J1 axis, so positive joint motion
is counterclockwise; y = up against gravity; origin on the J1 axis), l1, l2, φ_b, l_b,
the angle map φ = sign · q + offset, the bat's face offset and the inertial parameters
of the two moving bodies, and checks them against the configuration. Nothing planar is
typed in.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from wambat.config import GRAVITY, ArmConfig
from wambat.errors import ConfigError
from wambat.model.arm.planar import PlanarModel

__all__ = ["BAT_FRAMES", "PLANAR_JOINTS", "Derived", "derive", "load_models"]

PLANAR_JOINTS = ("wam_j2", "wam_j4")  # the paper's J1, J2 (Section 4.2)
BAT_FRAMES = {"mount": "bat_mount", "tip": "bat_tip", "front": "bat_front", "back": "bat_back"}
FOREARM_FRAME = "wam_link4"   # DH frame 4: z along the forearm, x the lateral direction in Π
BAT_BOARD_LINK = "bat_board"  # URDF link holding the bat's mass and box
TOL = 1e-9                    # [m], [rad], [-]: geometric agreement demanded of the URDF


@dataclass(frozen=True)
class Derived:
    """Everything measured from the model; arrays are read-only."""

    planar: PlanarModel
    signs: np.ndarray            # (2,) φ_i = signs_i · q_i + offsets_i
    offsets: np.ndarray          # (2,) [rad]
    origin: np.ndarray           # (3,) world position of the planar origin (on the J1 axis) [m]
    x_axis: np.ndarray           # (3,) world direction of the paper's x
    y_axis: np.ndarray           # (3,) world direction of the paper's y (up)
    normal_axis: np.ndarray      # (3,) Π's normal = the J1 axis
    face_offset: float           # [m] faces' distance from the bat's centre line
    face_frames: Mapping[str, str]  # paper side ("front"/"back") -> URDF frame name
    wam_ranges: tuple[tuple[float, float], tuple[float, float]]  # URDF ranges as φ ranges
    q_locked: np.ndarray         # (full nq,) full configuration at the planar zero
    planar_q_index: tuple[int, int]  # indices of J1, J2 in the full configuration
    notes: tuple[str, ...]       # facts worth reporting (ranges, locks outside limits)

    def to_planar(self, p: np.ndarray) -> np.ndarray:
        """World points (..., 3) -> planar coordinates (..., 2) [m]; the depth is dropped."""
        d = np.asarray(p, dtype=float) - self.origin
        return np.stack([d @ self.x_axis, d @ self.y_axis], axis=-1)

    def direction_to_planar(self, v: np.ndarray) -> np.ndarray:
        """World directions (..., 3) -> planar components (..., 2)."""
        v = np.asarray(v, dtype=float)
        return np.stack([v @ self.x_axis, v @ self.y_axis], axis=-1)


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _wrap(x: float) -> float:
    """Angle in (-π, π]."""
    y = math.remainder(x, 2.0 * math.pi)
    return math.pi if y == -math.pi else y


def load_models(config: ArmConfig) -> tuple[pin.Model, pin.Model]:
    """The full 4-DOF model and the reduced 2-DOF model with `config.locked` joints locked."""
    path = config.urdf
    if not path.is_file():
        raise ConfigError(config.source, "urdf", f"= {str(path)!r}: no such URDF file")
    try:
        full = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as err:
        raise ConfigError(config.source, "urdf",
                          f"= {str(path)!r} is not a valid URDF: {err}") from err
    full.gravity.linear = np.array([0.0, 0.0, -GRAVITY])  # URDF convention: z up
    names = [full.names[i] for i in range(1, full.njoints)]
    for name in (*PLANAR_JOINTS, *config.locked):
        if name not in names:
            raise ConfigError(config.source, "locked" if name in config.locked else "urdf",
                              f"joint {name!r} not in {path} (joints: {', '.join(names)})")
    free = [n for n in names if n not in config.locked]
    if tuple(free) != PLANAR_JOINTS:
        raise ConfigError(config.source, "locked",
                          f"= {dict(config.locked)} leaves joints {free} free; "
                          f"lock all but {', '.join(PLANAR_JOINTS)}")
    for frame in (*BAT_FRAMES.values(), FOREARM_FRAME):
        if not full.existFrame(frame):
            raise ConfigError(config.source, "urdf", f"{path} has no frame {frame!r}")
    q_ref = pin.neutral(full)
    lock_ids = []
    for name, angle in config.locked.items():
        jid = full.getJointId(name)
        q_ref[full.joints[jid].idx_q] = angle
        lock_ids.append(jid)
    reduced = pin.buildReducedModel(full, sorted(lock_ids), q_ref)
    return full, reduced


def _urdf_bat_box(config: ArmConfig) -> tuple[float, np.ndarray]:
    """(mass [kg], box size (3,) [m]) of the bat board in the URDF."""
    root = ET.parse(config.urdf).getroot()
    link = root.find(f"link[@name='{BAT_BOARD_LINK}']")
    mass = None if link is None else link.find("inertial/mass")
    box = None if link is None else link.find("collision/geometry/box")
    if mass is None or box is None or mass.get("value") is None or box.get("size") is None:
        raise ConfigError(config.source, "urdf",
                          f"{config.urdf}: link {BAT_BOARD_LINK!r} needs an inertial mass "
                          "and a collision box")
    return float(mass.get("value", "")), np.array([float(x) for x in box.get("size", "").split()])


def _check(config: ArmConfig, key: str, configured: float, measured: float, what: str) -> None:
    if abs(configured - measured) > TOL:
        raise ConfigError(config.source, key, f"= {configured!r} but {config.urdf} gives {what} = "
                          f"{measured!r}; the URDF is the model: make the two agree")


def derive(config: ArmConfig, full: pin.Model, reduced: pin.Model) -> Derived:
    """Measure the planar arm from the reduced model at q = 0 (see module docstring)."""
    data = reduced.createData()
    q0 = pin.neutral(reduced)
    pin.computeJointJacobians(reduced, data, q0)
    pin.updateFramePlacements(reduced, data)
    jid = [reduced.getJointId(n) for n in PLANAR_JOINTS]
    axes = []
    for j in jid:
        J = pin.getJointJacobian(reduced, data, j, pin.ReferenceFrame.WORLD)
        axes.append(J[3:, reduced.joints[j].idx_v] / np.linalg.norm(J[3:, reduced.joints[j].idx_v]))
    locked = ", ".join(f"{k} = {v:g}" for k, v in config.locked.items())
    gap = float(np.linalg.norm(np.cross(axes[0], axes[1])))
    if gap > TOL:
        raise ConfigError(config.source, "locked", f"{locked} leaves the axes of "
                          f"{PLANAR_JOINTS[0]} and {PLANAR_JOINTS[1]} "
                          f"{math.asin(min(gap, 1.0)):.4g} rad from "
                          "parallel: the arm would not move in one plane")
    k = axes[0]
    up = -np.asarray(reduced.gravity.linear) / np.linalg.norm(reduced.gravity.linear) + 0.0
    if abs(float(k @ up)) > TOL:
        raise ConfigError(config.source, "locked", f"{locked} tilts the plane of motion "
                          f"{math.asin(min(abs(float(k @ up)), 1.0)):.4g} rad from vertical")
    x_axis = np.cross(up, k)
    origin = data.oMi[jid[0]].translation.copy()
    signs = np.array([1.0, 1.0 if float(axes[1] @ k) > 0 else -1.0])

    def planar(p):
        d = p - origin
        return np.array([d @ x_axis, d @ up])

    def angle(v):
        return math.atan2(v[1], v[0])

    elbow = planar(data.oMi[jid[1]].translation)
    fr = {key: data.oMf[reduced.getFrameId(name)] for key, name in BAT_FRAMES.items()}
    mount = planar(fr["mount"].translation)
    link2 = mount - elbow
    psi1, psi12 = angle(elbow), angle(link2)
    bat_dir3 = fr["mount"].rotation[:, 2]
    if abs(float(bat_dir3 @ k)) > TOL:
        raise ConfigError(config.source, "urdf", "the bat's axis (z of bat_mount) leaves the plane")
    bat_dir = np.array([bat_dir3 @ x_axis, bat_dir3 @ up])
    phi_b = _wrap(angle(bat_dir) - psi12)
    l_b = float(np.linalg.norm(fr["tip"].translation - fr["mount"].translation))
    if np.linalg.norm(planar(fr["tip"].translation) - mount - l_b * bat_dir) > TOL:
        raise ConfigError(config.source, "urdf", "bat_tip is not on the bat's axis")

    # Front face (Section 4.1): normal (sin ψ, -cos ψ), ψ = the bat's polar angle.
    psi = psi12 + phi_b
    n_front = np.array([math.sin(psi), -math.cos(psi)])
    def face_normal(name):
        n_urdf = fr[name].rotation[:, 2]
        return np.array([n_urdf @ x_axis, n_urdf @ up])

    # Which URDF face is the paper's front (a mirroring lock swaps them).
    dot = float(face_normal("front") @ n_front)
    if abs(abs(dot) - 1.0) > TOL:
        raise ConfigError(config.source, "urdf", f"frame {BAT_FRAMES['front']} "
                          "(z = outward normal) is not normal to the bat in the plane of motion")
    faces = {"front": "front", "back": "back"} if dot > 0 else {"front": "back", "back": "front"}
    face = {}
    for key, s in (("front", 1.0), ("back", -1.0)):
        urdf_key = faces[key]
        if float(face_normal(urdf_key) @ (s * n_front)) < 1.0 - TOL:
            raise ConfigError(config.source, "urdf", f"frames {BAT_FRAMES['front']} and "
                              f"{BAT_FRAMES['back']} do not face opposite ways")
        face[key] = float((planar(fr[urdf_key].translation) - mount) @ (s * n_front))
    if abs(face["front"] - face["back"]) > TOL or face["front"] <= 0.0:
        raise ConfigError(config.source, "urdf", f"bat faces at {face} from the centre line: "
                          "expected equal positive offsets")
    face_frames = {key: BAT_FRAMES[urdf_key] for key, urdf_key in faces.items()}

    # Inertial parameters of the two moving bodies, about the axis normal to Π.
    bodies = []
    for j, base, direction in ((jid[0], np.zeros(2), psi1), (jid[1], elbow, psi12)):
        Y, M = reduced.inertias[j], data.oMi[j]
        rel = planar(M.act(Y.lever)) - base
        inertia = float(k @ (M.rotation @ Y.inertia @ M.rotation.T) @ k)
        bodies.append((Y.mass, float(np.linalg.norm(rel)), _wrap(angle(rel) - direction), inertia))
    model = PlanarModel(
        l1=float(np.linalg.norm(elbow)), l2=float(np.linalg.norm(link2)), phi_b=phi_b, l_b=l_b,
        m1=bodies[0][0], r1=bodies[0][1], beta1=bodies[0][2], inertia1=bodies[0][3],
        m2=bodies[1][0], r2=bodies[1][1], beta2=bodies[1][2], inertia2=bodies[1][3],
        gravity=float(np.linalg.norm(reduced.gravity.linear)))
    offsets = np.array([_wrap(psi1), _wrap(psi12 - psi1)])

    # The URDF's bat must be the configured bat.
    bat = config.bat
    mass, box = _urdf_bat_box(config)
    forearm = data.oMf[reduced.getFrameId(FOREARM_FRAME)].rotation
    d_mount = fr["mount"].translation - data.oMi[jid[1]].translation
    _check(config, "bat.length", bat.length, l_b, "the bat length |bat_tip - bat_mount|")
    _check(config, "bat.mass", bat.mass, mass, f"the mass of link {BAT_BOARD_LINK}")
    _check(config, "bat.thickness", bat.thickness, 2.0 * face["front"], "twice the face offset")
    _check(config, "bat.thickness", bat.thickness, box[0], "the board's box thickness")
    _check(config, "bat.width", bat.width, box[1], "the board's box width")
    _check(config, "bat.mount_along", bat.mount_along, float(d_mount @ forearm[:, 2]),
           "the mount's distance along the forearm from the joint-4 axis")
    _check(config, "bat.mount_lateral", bat.mount_lateral, float(d_mount @ forearm[:, 0]),
           "the mount's lateral offset from the joint-4 axis")

    # Ranges and configuration (a / b, Fig. 7(b)).
    fids = [full.getJointId(n) for n in PLANAR_JOINTS]
    qidx = tuple(full.joints[j].idx_q for j in fids)
    wam = []
    for i, qi in enumerate(qidx):
        urdf_range = np.array([full.lowerPositionLimit[qi], full.upperPositionLimit[qi]])
        ends = sorted(signs[i] * urdf_range + offsets[i])
        wam.append((float(ends[0]), float(ends[1])))
    lo4, hi4 = full.lowerPositionLimit[qidx[1]], full.upperPositionLimit[qidx[1]]
    phi2 = np.array(config.joints[1].angle)
    same, mirrored = np.array([lo4, hi4]), np.array([-hi4, -lo4])
    wants = 1.0 if np.abs(phi2 - same).sum() <= np.abs(phi2 - mirrored).sum() else -1.0
    if wants != signs[1]:
        raise ConfigError(config.source, "configuration",
                          f"= {config.configuration!r} takes Φ2 = {tuple(phi2)}, which needs "
                          f"{PLANAR_JOINTS[1]} to turn {'with' if wants > 0 else 'against'} "
                          f"{PLANAR_JOINTS[0]}, but {locked} makes it turn "
                          f"{'with' if signs[1] > 0 else 'against'} it (lock wam_j3 at "
                          f"{'0' if wants > 0 else 'π'}; see docs/arm.md)")
    notes = []
    for name, angle_ in config.locked.items():
        qi = full.joints[full.getJointId(name)].idx_q
        if not full.lowerPositionLimit[qi] <= angle_ <= full.upperPositionLimit[qi]:
            notes.append(f"{name} locked at {angle_:g} rad, outside its URDF range "
                         f"[{full.lowerPositionLimit[qi]:g}, {full.upperPositionLimit[qi]:g}]")
    for i, (lim, w) in enumerate(zip(config.joints, wam, strict=True)):
        if max(abs(lim.angle[0] - w[0]), abs(lim.angle[1] - w[1])) > 1e-3:
            notes.append(f"config Φ{i + 1} = [{lim.angle[0]:g}, {lim.angle[1]:g}] differs from "
                         f"{PLANAR_JOINTS[i]}'s URDF range as φ{i + 1} = [{w[0]:.4f}, {w[1]:.4f}]")
    if dot < 0:
        notes.append(f"the URDF's {BAT_FRAMES['front']} is the paper's back side here "
                     "(mirrored forearm): frame_ids['front'] is bat_back")
    if phi_b * config.paper.phi_b < 0:
        notes.append(f"φ_b = {phi_b:.4f} has the opposite sign of the paper's "
                     f"{config.paper.phi_b}: this locking mirrors the forearm and bat")
    return Derived(
        planar=model, signs=_readonly(signs), offsets=_readonly(offsets), origin=_readonly(origin),
        x_axis=_readonly(x_axis), y_axis=_readonly(up), normal_axis=_readonly(k),
        face_offset=face["front"], face_frames=MappingProxyType(face_frames),
        wam_ranges=(wam[0], wam[1]),
        q_locked=_readonly(_q_locked(full, config)),
        planar_q_index=qidx, notes=tuple(notes))


def _q_locked(full: pin.Model, config: ArmConfig) -> np.ndarray:
    q = pin.neutral(full)
    for name, angle in config.locked.items():
        q[full.joints[full.getJointId(name)].idx_q] = angle
    return q
