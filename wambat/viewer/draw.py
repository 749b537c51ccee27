"""The meshcat objects of a swing scene: arm and bat, Π, the object, flights, target, contact.

The arm is drawn from the URDF's primitives (`Arm.geometry_models()`, attached to the reduced
model's joints, Section 4.1), in their URDF colours, posed by Pinocchio's forward kinematics
(`arm_placements`). The object has its true shape and markers (Fig. 4(a),
`wambat.perception.appearance`) in the renderer's colours (`wambat.sim.render.COLOURS`).
The target, flights and contact are drawn unlit (flat colours), the arm and object lit.
"""

from __future__ import annotations

import math

import meshcat
import meshcat.geometry as g
import numpy as np
import pinocchio as pin

from wambat.errors import InputError
from wambat.perception.appearance import Appearance, tape_rectangles
from wambat.sim.render import COLOURS as RENDER_BGR
from wambat.viewer.frames import PlaneFrame, pose_matrix
from wambat.viewer.scene import FlightPath, SwingScene, TargetPlacement

__all__ = ["COLOURS", "SIGMA_SCALE", "arm_placements", "draw_arm", "draw_object",
           "draw_static", "rgb_hex"]

# Flat colours of what the viewer adds (RGB 0-255); the arm's come from the URDF.
COLOURS = {
    "target": (220, 30, 30),
    "incoming": (40, 110, 255),
    "outgoing": (30, 200, 60),
    "contact": (255, 0, 255),
    "plane": (120, 130, 160),
    "background": (16, 18, 32),
}
SIGMA_SCALE = 3.0          # the uncertainty ellipses are drawn at 3 σ
_SIGMA_EVERY = 8           # one ellipse every 8 samples of the incoming path
_NORMAL_LENGTH = 0.15      # [m] drawn length of the contact normal
_PATH_POINT = 0.012        # [m] size of the flights' sample points
_THIN = 0.004              # [m] thickness of flat target parts
_CYLINDER_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
# meshcat's cylinders lie along their y axis, the URDF's along z: Rx(π/2) turns y into z


def rgb_hex(rgb) -> int:
    """0xRRGGBB of an (r, g, b) 0-255 or 0-1 triple (values ≤ 1 read as 0-1)."""
    c = [float(v) for v in rgb[:3]]
    if max(c) <= 1.0:
        c = [255.0 * v for v in c]
    r, gr, b = (int(round(min(max(v, 0.0), 255.0))) for v in c)
    return (r << 16) | (gr << 8) | b


def _bgr(name: str) -> int:
    b, gr, r = RENDER_BGR[name]
    return rgb_hex((r, gr, b))


def _flat(rgb, opacity: float = 1.0) -> g.MeshBasicMaterial:
    return g.MeshBasicMaterial(color=rgb_hex(rgb), opacity=opacity, transparent=opacity < 1.0)


def _lit(colour: int) -> g.MeshLambertMaterial:
    return g.MeshLambertMaterial(color=colour)


# ----------------------------------------------------------------------------- the arm
def _primitive(geometry) -> tuple[g.Geometry, np.ndarray]:
    """meshcat geometry of one URDF primitive and the fix of its axis (4, 4)."""
    kind = type(geometry).__name__              # coal's (hpp-fcl's) primitive classes
    if kind == "Cylinder":
        return g.Cylinder(2 * geometry.halfLength, geometry.radius), _CYLINDER_TO_Z
    if kind == "Box":
        return g.Box(2 * np.asarray(geometry.halfSide)), np.eye(4)
    if kind == "Sphere":
        return g.Sphere(geometry.radius), np.eye(4)
    raise InputError(f"URDF visual of kind {kind!r}: the viewer draws Cylinder, Box, Sphere")


def draw_arm(vis: meshcat.Visualizer, visual: pin.GeometryModel) -> dict[str, np.ndarray]:
    """Add the URDF's visual primitives under vis; returns each one's axis fix (4, 4)."""
    fixes = {}
    for obj in visual.geometryObjects:
        shape, fix = _primitive(obj.geometry)
        vis[obj.name].set_object(shape, _lit(rgb_hex(obj.meshColor)))
        fixes[obj.name] = fix
    return fixes


def arm_placements(arm, visual: pin.GeometryModel, fixes: dict[str, np.ndarray],
                   phi: np.ndarray) -> dict[str, np.ndarray]:
    """World transforms (4, 4) of each visual primitive at the paper's angles phi (2,)."""
    q = arm.wam_from_planar(np.asarray(phi, dtype=float))
    data, gdata = arm.model.createData(), visual.createData()
    pin.forwardKinematics(arm.model, data, q)
    pin.updateGeometryPlacements(arm.model, data, visual, gdata)
    return {obj.name: gdata.oMg[i].homogeneous @ fixes[obj.name]
            for i, obj in enumerate(visual.geometryObjects)}


# ----------------------------------------------------------------------------- the object
def draw_object(vis: meshcat.Visualizer, app: Appearance) -> None:
    """The object in its body frame (x, y in Π, z along Π's normal) with its markers."""
    if app.shape == "ball":
        vis["ball"].set_object(g.Sphere(app.ball_radius), _lit(_bgr("white")))
        return
    if app.shape == "dumbbell":
        for name, sign, colour in (("marker_ball", 1.0, "orange"), ("ball", -1.0, "white")):
            vis[name].set_object(g.Sphere(app.ball_radius), _lit(_bgr(colour)))
            vis[name].set_transform(_translation(sign * app.ball_offset, 0.0, 0.0))
        rod = 2 * app.rod_half_length
        vis["rod"].set_object(g.Cylinder(rod, app.rod_radius), _lit(_bgr("tube")))
        vis["rod"].set_transform(_rz(-math.pi / 2))     # meshcat's y axis onto body x
        return
    vis["cork"].set_object(g.Box([app.edge, app.edge, app.thickness]), _lit(_bgr("cork")))
    for k, (cx, cy, hx, hy) in enumerate(tape_rectangles(app.edge)):
        vis[f"tape{k}"].set_object(g.Box([2 * hx, 2 * hy, _THIN / 4]), _lit(_bgr("tape")))
        vis[f"tape{k}"].set_transform(_translation(cx, cy, app.thickness / 2 + _THIN / 8))


def _translation(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _rz(angle: float) -> np.ndarray:
    out = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


# ----------------------------------------------------------------------------- static parts
def _path(vis: meshcat.Visualizer, frame: PlaneFrame, path: FlightPath, rgb) -> None:
    pts = frame.to_world(path.position).T.astype(np.float32)       # (3, N)
    vis["line"].set_object(g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(
        color=rgb_hex(rgb))))
    vis["points"].set_object(g.Points(g.PointsGeometry(pts), g.PointsMaterial(
        size=_PATH_POINT, color=rgb_hex(rgb))))


def _uncertainty(vis: meshcat.Visualizer, frame: PlaneFrame, path: FlightPath, rgb) -> None:
    if path.sigma is None:
        return
    for k in range(0, len(path.t), _SIGMA_EVERY):
        radii = np.maximum(SIGMA_SCALE * path.sigma[k], 1e-4).tolist() + [1e-4]
        vis[f"e{k}"].set_object(g.Ellipsoid(radii), _flat(rgb, opacity=0.35))
        vis[f"e{k}"].set_transform(pose_matrix(frame, path.position[k], 0.0))


def _target(vis: meshcat.Visualizer, frame: PlaneFrame, placed: TargetPlacement) -> None:
    tgt, d = placed.target, placed.point
    size, red = tgt.size, COLOURS["target"]
    if tgt.kind == "board":
        vis["board"].set_object(g.Box([0.01, size["height"], size["width"]]), _flat(red))
        vis["board"].set_transform(pose_matrix(frame, d, 0.0))
    elif tgt.kind == "pins":   # three pins in a row along x, `spacing` apart at their widest
        pitch = size["width"] + size["spacing"]
        for k in (-1, 0, 1):
            vis[f"pin{k + 1}"].set_object(g.Cylinder(size["height"], size["width"] / 2),
                                          _flat(red))
            p = d + np.array([k * pitch, 0.0])
            vis[f"pin{k + 1}"].set_transform(pose_matrix(frame, p, 0.0))
    elif tgt.kind == "net":    # the opening: a horizontal hoop, its diameter along Π's x
        vis["opening"].set_object(g.LineLoop(_circle(size["opening"] / 2),
                                             g.LineBasicMaterial(color=rgb_hex(red))))
        vis["opening"].set_transform(pose_matrix(frame, d, 0.0))
        vis["rim"].set_object(g.Box([size["opening"], 0.02, _THIN]), _flat(red))
        vis["rim"].set_transform(pose_matrix(frame, d, 0.0))
    else:                      # rings on the floor: circles about d, and their section in Π
        for k, r in enumerate(size["radii"]):
            vis[f"ring{k}"].set_object(g.LineLoop(_circle(r),
                                                  g.LineBasicMaterial(color=rgb_hex(red))))
            vis[f"ring{k}"].set_transform(pose_matrix(frame, d, 0.0))
        r_max = max(size["radii"])
        vis["floor"].set_object(g.Box([2 * r_max, 0.02, _THIN]), _flat(red))
        vis["floor"].set_transform(pose_matrix(frame, d, 0.0))


def _circle(r: float, n: int = 96) -> g.PointsGeometry:
    """A horizontal circle of radius r [m] about the origin: in Π's x and normal, y = 0."""
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    pts = np.stack([r * np.cos(a), np.zeros_like(a), r * np.sin(a)]).astype(np.float32)
    return g.PointsGeometry(pts)


def _plane(vis: meshcat.Visualizer, frame: PlaneFrame, lo: np.ndarray, hi: np.ndarray) -> None:
    centre, span = (lo + hi) / 2, hi - lo
    vis.set_object(g.Box([span[0], span[1], 1e-3]), _flat(COLOURS["plane"], opacity=0.12))
    vis.set_transform(pose_matrix(frame, centre, 0.0, depth=-0.2))    # behind the arm


def draw_static(vis: meshcat.Visualizer, frame: PlaneFrame, scene: SwingScene,
                extent: tuple[np.ndarray, np.ndarray]) -> None:
    """Π (over `extent` = (lo, hi) corners in Π [m]), flights, uncertainty, target, contact
    (the outgoing flight and the contact only for a scene with a strike)."""
    _plane(vis["plane"], frame, *extent)
    _path(vis["incoming"], frame, scene.incoming, COLOURS["incoming"])
    _uncertainty(vis["incoming/sigma"], frame, scene.incoming, COLOURS["incoming"])
    _target(vis["target"], frame, scene.target)
    if scene.outgoing is None or scene.contact_point is None or scene.contact_normal is None:
        return                                              # a throw that was never struck
    _path(vis["outgoing"], frame, scene.outgoing, COLOURS["outgoing"])
    c, n = scene.contact_point, scene.contact_normal
    vis["contact/point"].set_object(g.Sphere(0.008), _flat(COLOURS["contact"]))
    vis["contact/point"].set_transform(pose_matrix(frame, c, 0.0, depth=0.08))
    ends = frame.to_world(np.stack([c, c + _NORMAL_LENGTH * n]), depth=0.08)
    vis["contact/normal"].set_object(g.Line(g.PointsGeometry(ends.T.astype(np.float32)),
                                            g.LineBasicMaterial(color=rgb_hex(COLOURS["contact"]))))
    tip = pose_matrix(frame, c + _NORMAL_LENGTH * n, math.atan2(n[1], n[0]), depth=0.08)
    vis["contact/tip"].set_object(g.Cylinder(0.03, 0.0, radiusTop=0.0, radiusBottom=0.012),
                                  _flat(COLOURS["contact"]))
    vis["contact/tip"].set_transform(tip @ _rz(-math.pi / 2))
