"""The WAM model (robots/wam4_bat.urdf) and the planar arm derived from it (wambat.model.arm)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wambat.config import load_arm as load_arm_config
from wambat.errors import ConfigError
from wambat.model.arm import load_arm

# Barrett's standard DH table (WAM User's Manual): (a, alpha, d) per joint, then the tool plate.
DH = [(0.0, -math.pi / 2, 0.0), (0.0, math.pi / 2, 0.0), (0.045, -math.pi / 2, 0.55),
      (-0.045, math.pi / 2, 0.0)]
BASE_HEIGHT = 0.346  # [m]
TOOL_D = 0.36        # [m] libbarrett's tool plate
BAT_MOUNT_D = 0.405  # [m] along z4 (docs/arm.md)


def dh_chain(q: np.ndarray) -> list[np.ndarray]:
    """World transforms (4x4) of DH frames 0..4 and the tool plate, by direct DH products."""
    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def tr(x, y, z):
        T = np.eye(4)
        T[:3, 3] = (x, y, z)
        return T

    T = tr(0, 0, BASE_HEIGHT)
    out = [T]
    for (a, alpha, d), theta in zip(DH, q, strict=True):
        T = T @ rz(theta) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)
        out.append(T)
    out.append(T @ tr(0, 0, TOOL_D))
    return out


@pytest.fixture(scope="module")
def config():
    return load_arm_config()


@pytest.fixture(scope="module")
def arm(config):
    return load_arm(config)


def test_urdf_frames_equal_direct_dh_products_over_random_configurations(arm):
    """Each URDF link wam_link<i> is DH frame i: placements agree to 1e-12 over 200 q."""
    model, data = arm.full_model, arm.full_model.createData()
    names = ["wam_dh0", "wam_link1", "wam_link2", "wam_link3", "wam_link4", "wam_tool"]
    ids = [model.getFrameId(n) for n in names]
    rng = np.random.default_rng(42)
    worst = 0.0
    for q in rng.uniform(-math.pi, math.pi, (200, 4)):
        pin.framesForwardKinematics(model, data, q)
        for fid, T in zip(ids, dh_chain(q), strict=True):
            worst = max(worst, float(np.abs(data.oMf[fid].homogeneous - T).max()))
    assert worst < 1e-12


def test_inertials_are_the_published_figures_in_dh_frames(arm):
    """Link masses and COMs in the DH frames are libbarrett's; the bat adds 0.3433 kg to link 4."""
    full = arm.full_model
    masses = [full.inertias[full.getJointId(f"wam_j{i}")].mass for i in range(1, 5)]
    assert masses == pytest.approx([10.7677, 3.8749, 1.8023, 1.0651 + 0.3433], abs=1e-12)
    # Link 3's COM (-38.26e-3, 207.51e-3, 0.03e-3) m in DH frame 3, seen from the world.
    data = full.createData()
    q = np.array([0.3, -0.7, 1.1, 0.4])
    pin.framesForwardKinematics(full, data, q)
    T3 = dh_chain(q)[3]
    com3_world = T3[:3, :3] @ np.array([-38.26e-3, 207.51e-3, 0.03e-3]) + T3[:3, 3]
    link3 = data.oMf[full.getFrameId("wam_link3")]
    assert np.allclose(link3.act(np.array([-38.26e-3, 207.51e-3, 0.03e-3])), com3_world, atol=1e-12)


# libbarrett wam4.conf (inertial specifications, Sept 2008), typed here independently of the
# URDF: mass [kg], COM in DH frame i [m], inertia about the COM in DH-frame axes
# (Ixx, Ixy, Ixz, Iyy, Iyz, Izz) [1e-6 kg m²].
PUBLISHED = [
    (10.7677, (-4.43e-3, 121.89e-3, -0.66e-3),
     (134880.33, -2130.41, -124.85, 113283.69, 685.55, 90463.30)),
    (3.8749, (-2.37e-3, 31.06e-3, 15.42e-3),
     (21409.58, 271.72, 24.61, 13778.75, -1819.20, 15589.06)),
    (1.8023, (-38.26e-3, 207.51e-3, 0.03e-3),
     (59110.77, -2496.12, 7.38, 3245.50, -17.67, 59270.43)),
    (1.0651, (10.95e-3, -0.03e-3, 140.54e-3), (18485.77, 2.19, -1608.68, 18916.58, 5.15, 1975.17)),
]


def _published_bodies() -> list[tuple[float, np.ndarray, np.ndarray, int]]:
    """(mass, COM, inertia about COM, DH frame index) of the 4 links and the bat (paper's box)."""
    out = []
    for i, (m, c, (xx, xy, xz, yy, yz, zz)) in enumerate(PUBLISHED, start=1):
        inertia = 1e-6 * np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out.append((m, np.array(c), inertia, i))
    m, t, w, length = 0.3433, 0.015, 0.15, 0.21  # thickness along x4, width along y4, length z4
    box = m / 12 * np.diag([w**2 + length**2, t**2 + length**2, t**2 + w**2])
    out.append((m, np.array([0.0, 0.0, BAT_MOUNT_D + length / 2]), box, 4))
    return out


def test_every_body_inertia_is_the_published_table_in_the_dh_frame(arm):
    """Pinocchio's body of wam_j<i> (mass, COM, inertia about the COM, in the joint frame) equals
    libbarrett's link i placed by the DH row Tz(d) Tx(a) Rx(α), the bat merged into body 4 (1e-11).
    This sees every tensor entry, including link 1's, which the joint-space dynamics cannot."""
    full = arm.full_model
    for i in range(1, 5):
        a, alpha, d = DH[i - 1]
        c, s = math.cos(alpha), math.sin(alpha)
        rot = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])  # joint frame <- DH frame i
        offset = np.array([a, 0.0, d])
        parts = [(m, rot @ com + offset, rot @ inertia @ rot.T)
                 for m, com, inertia, k in _published_bodies() if k == i]
        mass = sum(p[0] for p in parts)
        com = sum(p[0] * p[1] for p in parts) / mass
        about_com = sum(I + m * ((r - com) @ (r - com) * np.eye(3) - np.outer(r - com, r - com))
                        for m, r, I in parts)
        body = full.inertias[full.getJointId(f"wam_j{i}")]
        assert body.mass == pytest.approx(mass, abs=1e-12)
        assert np.abs(body.lever - com).max() < 1e-12
        assert np.abs(body.inertia - about_com).max() < 1e-11  # bat's box written to 1e-11


def test_full_model_dynamics_equal_a_direct_jacobian_sum_of_the_published_bodies(arm):
    """crba and generalized gravity of the 4-DOF model = Σ m JvᵀJv + JωᵀIJω and -Σ m Jvᵀ g, built
    from the DH chain and the published table alone, over 200 random q of all 4 joints (1e-10)."""
    full = arm.full_model
    data = full.createData()
    rng = np.random.default_rng(42)
    bodies = _published_bodies()
    worst_m = worst_g = 0.0
    for q in rng.uniform(-math.pi, math.pi, (200, 4)):
        T = dh_chain(q)
        M, G = np.zeros((4, 4)), np.zeros(4)
        for m, com, inertia, k in bodies:
            p = T[k][:3, :3] @ com + T[k][:3, 3]
            Jv, Jw = np.zeros((3, 4)), np.zeros((3, 4))
            for j in range(k):  # joint j + 1 turns about z of DH frame j
                Jw[:, j] = T[j][:3, 2]
                Jv[:, j] = np.cross(T[j][:3, 2], p - T[j][:3, 3])
            R = T[k][:3, :3]
            M += m * Jv.T @ Jv + Jw.T @ (R @ inertia @ R.T) @ Jw
            G += m * 9.81 * Jv[2]  # holding torque against gravity along -z (URDF z up)
        Mp = pin.crba(full, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        worst_m = max(worst_m, float(np.abs(Mp - M).max()))
        G_pin = pin.computeGeneralizedGravity(full, data, q)
        worst_g = max(worst_g, float(np.abs(G_pin - G).max()))
    assert worst_m < 1e-10
    assert worst_g < 1e-10


def test_bat_frames_of_the_full_model_follow_the_dh_chain(arm):
    """Over 200 random q of all 4 joints: bat_mount = DH frame 4 moved 0.405 m along z4, bat_tip
    0.21 m further, bat_front / bat_back at mid-length ∓h/2 along x4 with outward normals ∓x4."""
    full, data = arm.full_model, arm.full_model.createData()
    rng = np.random.default_rng(42)
    h2, mid = 0.0075, BAT_MOUNT_D + 0.105
    worst = 0.0
    for q in rng.uniform(-math.pi, math.pi, (200, 4)):
        pin.framesForwardKinematics(full, data, q)
        T4 = dh_chain(q)[4]
        x4, z4, o4 = T4[:3, 0], T4[:3, 2], T4[:3, 3]
        expected = {"bat_mount": (o4 + BAT_MOUNT_D * z4, z4), "bat_tip": (o4 + 0.615 * z4, z4),
                    "bat_front": (o4 + mid * z4 - h2 * x4, -x4),
                    "bat_back": (o4 + mid * z4 + h2 * x4, x4)}
        for name, (pos, z_axis) in expected.items():
            M = data.oMf[full.getFrameId(name)]
            worst = max(worst, float(np.abs(M.translation - pos).max()),
                        float(np.abs(M.rotation[:, 2] - z_axis).max()))
    assert worst < 1e-12


def test_front_side_is_visited_first_counterclockwise_from_the_mount(arm):
    """Section 4.1: walking the bat's rectangle counterclockwise from the mid-point of its
    mount-end edge, the first long side reached is the one Pinocchio's front frame sits on."""
    ref, h2 = arm.reference, arm.face_offset
    assert arm.frame_names["front"] == "bat_front"  # configuration a: the URDF names agree
    rng = np.random.default_rng(42)
    for phi in rng.uniform(-3, 3, (20, 2)):
        mount = ref.frame_position(phi, "bat_mount")
        axis = ref.frame_position(phi, "bat_tip") - mount
        axis /= np.linalg.norm(axis)
        side = np.array([-axis[1], axis[0]])  # one of the two in-plane normals
        corners = [mount + h2 * side, mount - h2 * side]  # the two ends of the mount edge
        # counterclockwise about the rectangle's centre: the corner ahead of the mount-end
        # mid-point is the one with positive cross product (mid-point -> corner) × (centre)
        centre = mount + 0.5 * arm.l_b * axis
        def ccw(u, v):
            return u[0] * v[1] - u[1] * v[0]

        ahead = [c for c in corners if ccw(mount - centre, c - centre) > 0][0]
        first_long_side_mid = ahead + 0.5 * arm.l_b * axis
        front = ref.frame_position(phi, arm.frame_names["front"])
        assert np.abs(front - first_long_side_mid).max() < 1e-12


def test_derived_planar_figures_match_the_paper(arm, config):
    """l1, l2 within 1 mm and φ_b within 1 mrad of Fig. 7(b); l_b = 0.21 m; faces ±h/2."""
    paper = config.paper
    assert (paper.l1, paper.l2, paper.phi_b, paper.l_b) == (0.5518, 0.4075, 0.1107, 0.21)  # Fig. 7b
    assert abs(arm.l1 - config.paper.l1) < 1e-3
    assert abs(arm.l2 - config.paper.l2) < 1e-3
    assert abs(arm.phi_b - config.paper.phi_b) < 1e-3
    assert arm.l_b == pytest.approx(config.paper.l_b, abs=1e-12)
    # the exact values follow from the DH offsets and the inferred mount
    assert arm.l1 == pytest.approx(math.hypot(0.55, 0.045), abs=1e-12)
    assert arm.l2 == pytest.approx(math.hypot(BAT_MOUNT_D, 0.045), abs=1e-12)
    assert arm.phi_b == pytest.approx(math.atan2(0.045, BAT_MOUNT_D), abs=1e-12)
    assert arm.face_offset == pytest.approx(config.bat.thickness / 2, abs=1e-12)


def test_angle_map_offsets_signs_and_plane_embedding(arm):
    """φ1 = θ2 + π/2 + atan(0.045/0.55), φ2 = θ4 - atan(.045/.55) - φ_b; x = -world x, y = up."""
    d = arm.derived
    assert d.signs.tolist() == [1.0, 1.0]
    assert d.offsets[0] == pytest.approx(math.pi / 2 + math.atan2(0.045, 0.55), abs=1e-12)
    assert d.offsets[1] == pytest.approx(-math.atan2(0.045, 0.55) - arm.phi_b, abs=1e-12)
    assert np.allclose(d.x_axis, [-1, 0, 0], atol=1e-12)
    assert np.allclose(d.y_axis, [0, 0, 1], atol=1e-12)
    assert np.allclose(d.origin, [0, 0, BASE_HEIGHT], atol=1e-12)
    rng = np.random.default_rng(42)
    phi = rng.uniform(-3, 3, (50, 2))
    assert np.allclose(arm.planar_from_wam(arm.wam_from_planar(phi)), phi, atol=1e-14)


def test_reduced_model_poses_equal_full_model_at_the_locked_angles(arm):
    """The 2-DOF model places the bat tip as the 4-DOF model with j1, j3 at their locks (1e-12)."""
    full, red = arm.full_model, arm.model
    fd, rd = full.createData(), red.createData()
    rng = np.random.default_rng(42)
    for phi in rng.uniform(-2, 2, (50, 2)):
        pin.framesForwardKinematics(full, fd, arm.full_configuration(phi))
        pin.framesForwardKinematics(red, rd, arm.wam_from_planar(phi))
        a = fd.oMf[full.getFrameId("bat_tip")].translation
        b = rd.oMf[red.getFrameId("bat_tip")].translation
        assert np.abs(a - b).max() < 1e-12


def test_planar_frames_follow_the_closed_form_and_stay_in_one_plane(arm):
    """Mount = l1 l̂1 + l2 l̂2; tip = mount + l_b (cos, sin)(φ1+φ2+φ_b); constant depth."""
    ref = arm.reference
    rng = np.random.default_rng(42)
    phi = rng.uniform(-3, 3, (100, 2))
    assert np.abs(ref.frame_position(phi, "bat_mount") - arm.link2_end(phi)).max() < 1e-12
    psi = phi.sum(-1) + arm.phi_b
    tip = arm.link2_end(phi) + arm.l_b * np.stack([np.cos(psi), np.sin(psi)], -1)
    assert np.abs(ref.frame_position(phi, "bat_tip") - tip).max() < 1e-12
    data = arm.model.createData()
    depths = []
    for p in phi[:20]:
        pin.framesForwardKinematics(arm.model, data, arm.wam_from_planar(p))
        depths.append(data.oMf[arm.frame_ids["tip"]].translation @ arm.derived.normal_axis)
    assert np.ptp(depths) < 1e-12


def test_front_face_frame_is_the_papers_front_side(arm):
    """bat_front lies h/2 along the front normal (41) from the centre line, at mid-length."""
    ref = arm.reference
    phi = np.array([[0.2, 1.0], [-0.1563, 1.9659], [2.0, -0.5]])
    for name, side in (("bat_front", 1), ("bat_back", -1)):
        expected = arm.contact_point(phi, -side * arm.l_b / 2, side, offset=arm.face_offset)
        assert np.abs(ref.frame_position(phi, name) - expected).max() < 1e-12


def test_wam_ranges_are_the_urdf_limits_shifted_by_the_offsets(arm):
    """J2's ±2.0 and J4's [-0.9, 3.1] as φ ranges, reported beside the paper's Φ1, Φ2."""
    (lo1, hi1), (lo2, hi2) = arm.wam_ranges()
    o = arm.derived.offsets
    assert (lo1, hi1) == pytest.approx((-2.0 + o[0], 2.0 + o[0]), abs=1e-12)
    assert (lo2, hi2) == pytest.approx((-0.9 + o[1], 3.1 + o[1]), abs=1e-12)
    assert arm.limits[0].angle == (-0.429, 3.571)
    assert any("Φ1" in n for n in arm.derived.notes)


def test_configuration_b_needs_a_mirrored_joint_4(config):
    """'b' with j3 locked at 0 is refused, naming the fix; j3 = π gives J4 mirrored and φ_b < 0."""
    b_joint2 = dataclasses.replace(config.joints[1], angle=config.phi2_ranges["b"])
    b = dataclasses.replace(config, configuration="b", joints=(config.joints[0], b_joint2))
    with pytest.raises(ConfigError, match=r"configuration: = 'b'.*lock wam_j3 at π"):
        load_arm(b)
    mirrored = load_arm(dataclasses.replace(b, locked={"wam_j1": 0.0, "wam_j3": math.pi}))
    assert mirrored.derived.signs.tolist() == [1.0, -1.0]
    assert mirrored.phi_b == pytest.approx(-math.atan2(0.045, BAT_MOUNT_D), abs=1e-12)
    assert mirrored.l1 == pytest.approx(math.hypot(0.55, 0.045), abs=1e-12)
    lo2, hi2 = mirrored.wam_ranges()[1]
    assert hi2 - lo2 == pytest.approx(4.0) and lo2 < -2.9
    assert any("outside its URDF range" in n for n in mirrored.derived.notes)
    assert mirrored.frame_names["front"] == "bat_back"  # the mirror swaps the faces
    fp = mirrored.reference.frame_position(np.array([0.3, 0.4]), "bat_back")
    expected = mirrored.contact_point(np.array([0.3, 0.4]), -mirrored.l_b / 2, 1,
                                      offset=mirrored.face_offset)
    assert np.abs(fp - expected).max() < 1e-12
    # its closed forms still agree with Pinocchio
    phi = np.random.default_rng(42).uniform(-2, 2, (20, 2))
    a = np.full(20, -0.1)
    ref = mirrored.reference
    assert np.abs(ref.contact_point(phi, a, 1) - mirrored.contact_point(phi, a, 1)).max() < 1e-12
    assert np.abs(ref.mass_matrix(phi) - mirrored.mass_matrix(phi)).max() < 1e-12


def test_missing_urdf_path_is_named(config):
    bad = dataclasses.replace(config, urdf=Path("/nonexistent/wam.urdf"))
    with pytest.raises(ConfigError, match=r"urdf: = '/nonexistent/wam.urdf': no such URDF file"):
        load_arm(bad)


def test_unparsable_urdf_is_reported(config, tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ConfigError, match=r"broken.urdf' is not a valid URDF"):
        load_arm(dataclasses.replace(config, urdf=broken))


def test_locking_that_breaks_the_plane_is_refused(config):
    """j3 = 0.5 turns the J4 axis out of parallel with J2's: the error gives the angle."""
    bad = dataclasses.replace(config, locked={"wam_j1": 0.0, "wam_j3": 0.5})
    with pytest.raises(ConfigError, match=r"locked: wam_j1 = 0, wam_j3 = 0.5 leaves the axes .* "
                                          r"0.5 rad from parallel"):
        load_arm(bad)


def test_unknown_or_missing_locked_joints_are_refused(config):
    with pytest.raises(ConfigError, match=r"locked: joint 'wam_j9' not in"):
        load_arm(dataclasses.replace(config, locked={"wam_j1": 0.0, "wam_j9": 0.0}))
    with pytest.raises(ConfigError, match=r"leaves joints \['wam_j2', 'wam_j3', 'wam_j4'\] free"):
        load_arm(dataclasses.replace(config, locked={"wam_j1": 0.0}))


def test_bat_config_must_match_the_urdf(config):
    bat = dataclasses.replace(config.bat, mass=0.5)
    with pytest.raises(ConfigError, match=r"bat.mass: = 0.5 but .* gives the mass of link "
                                          r"bat_board = 0.3433"):
        load_arm(dataclasses.replace(config, bat=bat))
    bat = dataclasses.replace(config.bat, mount_along=0.36)
    with pytest.raises(ConfigError, match=r"bat.mount_along: = 0.36 but"):
        load_arm(dataclasses.replace(config, bat=bat))


def test_summary_lists_the_derived_model(arm):
    s = arm.summary()
    assert s["l1"] == pytest.approx(0.5518, abs=1e-3)
    assert s["bodies"]["m1"] == pytest.approx(3.8749 + 1.8023)
    assert s["bodies"]["m2"] == pytest.approx(1.0651 + 0.3433)
    assert s["angle_map"]["signs"] == [1.0, 1.0]


def test_wambat_info_json_prints_the_model_and_library_versions(capsys):
    """`wambat info --json`: derived l1, the (66) mass matrix equal to crba, pin's version."""
    import json

    from wambat.cli import main

    assert main(["info", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["arm"]["l1"] == pytest.approx(0.5518, abs=1e-3)
    ref = out["reference_pose"]
    assert ref["phi"] == [-0.1563, 1.9659]
    assert np.allclose(ref["mass_matrix"], ref["mass_matrix_pinocchio_crba"], atol=1e-12)
    assert out["libraries"]["pin"] == pin.__version__


def test_wambat_info_with_a_missing_urdf_exits_2_naming_the_path(tmp_path, capsys):
    from wambat.cli import main

    override = tmp_path / "over.toml"
    override.write_text('[arm]\nurdf = "/nowhere/wam.urdf"\n')
    assert main(["info", "--config", str(override)]) == 2
    assert "'/nowhere/wam.urdf': no such URDF file" in capsys.readouterr().err


def test_urdf_inertias_are_physically_consistent(arm):
    """Every body inertia about its COM is positive definite and obeys the triangle inequality."""
    full = arm.full_model
    for j in range(1, full.njoints):
        eig = np.linalg.eigvalsh(full.inertias[j].inertia)
        assert eig.min() > 0
        assert eig[0] + eig[1] >= eig[2]


def test_geometry_models_hold_primitives_on_the_reduced_joints(arm):
    """Visuals and collisions are boxes, cylinders and spheres; the board sits on J2's joint."""
    visual, collision = arm.geometry_models()
    kinds = {type(g.geometry).__name__ for g in [*visual.geometryObjects,
                                                  *collision.geometryObjects]}
    assert kinds <= {"Box", "Cylinder", "Sphere"}
    board = visual.geometryObjects[visual.getGeometryId("bat_board_0")]
    assert arm.model.names[board.parentJoint] == "wam_j4"
    assert visual.ngeoms == 8 and collision.ngeoms == 7


def test_urdf_joint_limits_are_the_manuals(arm):
    """Ranges J1 ±2.6, J2 ±2.0, J3 ±2.8, J4 [-0.9, 3.1] rad; continuous torques 63/84/50/27 N m."""
    full = arm.full_model
    assert full.lowerPositionLimit.tolist() == [-2.6, -2.0, -2.8, -0.9]
    assert full.upperPositionLimit.tolist() == [2.6, 2.0, 2.8, 3.1]
    assert full.effortLimit.tolist() == [63.0, 84.0, 50.0, 27.0]
    assert [arm.limits[0].torque, arm.limits[1].torque] == [(-84.0, 84.0), (-27.0, 27.0)]
