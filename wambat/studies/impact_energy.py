"""Numbers for docs/impact.md, computed by running the library: `python -m
wambat.studies.impact_energy`.

- `fig3_rows`: the five Fig. 3 instances under both hypotheses (sequence, mode, event
  impulses, impulse, energies), and the Section 2.6 check of E_r for instance (c);
- `arm_effect_rows`: how much the arm's finite inertia (W = W_o + J M^-1 J^T instead
  of eq. 57) changes the post-impact motion of the paper's three objects at the
  batting pose of eq. (66), with the arm of `wambat.model.arm`.
"""

from __future__ import annotations

import numpy as np

from wambat.model.impact.closed_form import solve
from wambat.model.impact.examples import FIG3_LABELS, fig3_instance
from wambat.model.impact.inertia import (
    inverse_inertia_arm,
    inverse_inertia_object,
    joint_velocity_jump,
)
from wambat.model.impact.velocities import bat_after, kinetic_energy, object_after, point_velocity

__all__ = [
    "arm_effect_along_bat",
    "arm_effect_rows",
    "contact_offsets",
    "fig3_markdown",
    "fig3_rows",
    "markdown",
    "poisson_check",
]

PHI_66 = (-0.1563, 1.9659)  # batting pose of eq. (66) [rad]
OMEGA_66 = (-0.5103, -1.3199)  # joint velocities of eq. (66) [rad/s]
V_OBJECT = (0.0, -3.0)  # incoming object velocity: falling at 3 m/s [m/s]
OMEGA_OBJECT = 0.0  # [rad/s]
CORNER_TILT = np.deg2rad(20.0)  # square: corner contact, diagonal 20 deg off the normal
DUMBBELL_TILT = np.deg2rad(45.0)  # dumbbell: hit on one ball, rod 45 deg off the normal
FLIGHT_TIME = 0.5  # [s] flight after which the position difference is quoted (gravity cancels)


def fig3_rows() -> list[dict]:
    """One row per Fig. 3 instance and hypothesis, with the solution and its energies."""
    rows = []
    for label in FIG3_LABELS:
        f = fig3_instance(label)
        for hyp in ("stronge", "poisson"):
            r = solve(f.W, f.n, f.v, f.mu, f.e, hyp)
            rows.append({"instance": label, "mu": f.mu, "hypothesis": hyp, "sequence": r.sequence,
                         "final_mode": r.final_mode, "I_nc": r.I_nc, "I_ns": r.I_ns,
                         "I_nr": r.I_nr, "impulse": r.impulse.tolist(),
                         "kinetic_before": r.kinetic_before, "kinetic_after": r.kinetic_after,
                         "dissipated_friction": r.dissipated_friction,
                         "dissipated_restitution": r.dissipated_restitution,
                         "energy_created": r.energy_created})
    return rows


def poisson_check() -> dict:
    """Section 2.6 for Fig. 3(c): E_r by the solver and by the printed formula, both readings."""
    f = fig3_instance("c")
    p = solve(f.W, f.n, f.v, f.mu, f.e, "poisson")
    n, t = f.n, np.array([f.n[1], -f.n[0]])
    delta, sigma = n - f.mu * t, n + p.rate_after * t
    first = 0.5 * n @ f.W @ (delta - sigma) * p.I_ns**2
    vo, wo = object_after(f.v_o, f.omega_o, f.m_o, f.sigma_o, f.r_o, p.impulse)
    vb, wb = bat_after(f.v_b, f.omega_b, f.m_b, f.sigma_b, f.r_b, p.impulse)
    bodies_before = (kinetic_energy(f.m_o, f.sigma_o, f.v_o, f.omega_o)
                     + kinetic_energy(f.m_b, f.sigma_b, f.v_b, f.omega_b))
    bodies_after = (kinetic_energy(f.m_o, f.sigma_o, vo, wo)
                    + kinetic_energy(f.m_b, f.sigma_b, vb, wb))
    return {"E_r": p.residual_energy,
            "bodies_kinetic_before": float(bodies_before),
            "bodies_kinetic_after": float(bodies_after),
            "formula_with_I_nc": first + 0.5 * (1 - f.e**2) * (n @ f.W @ sigma) * p.I_nc**2,
            "formula_as_printed_I_ns": first + 0.5 * (1 - f.e**2) * (n @ f.W @ sigma) * p.I_ns**2,
            "kinetic_before": p.kinetic_before, "kinetic_after": p.kinetic_after,
            "dissipated_friction": p.dissipated_friction,
            "discrepancy": p.kinetic_before - p.kinetic_after - p.dissipated_friction}


def contact_offsets(obj, n: np.ndarray, t: np.ndarray) -> np.ndarray:
    """A representative r_o (contact minus centre of mass) (2,) for each object shape [m]."""
    g = obj.geometry
    if obj.shape == "ball":
        return -0.5 * g["diameter"] * n
    if obj.shape == "dumbbell":
        from wambat.model.objects import dumbbell_ball_offset

        d, R = dumbbell_ball_offset(g), 0.5 * g["ball_diameter"]
        return d * (-np.cos(DUMBBELL_TILT) * n + np.sin(DUMBBELL_TILT) * t) - R * n
    half_diagonal = g["edge"] / np.sqrt(2.0)
    return half_diagonal * (-np.cos(CORNER_TILT) * n + np.sin(CORNER_TILT) * t)


def arm_effect_rows(arm=None, phi=PHI_66, omega=OMEGA_66, v_o=V_OBJECT,
                    omega_o=OMEGA_OBJECT, a: float | None = None, side: int = 1) -> list[dict]:
    """Post-impact object motion with W of eq. (57) vs the arm-inclusive W, per object.

    arm: a `wambat.model.arm.Arm` (default `load_arm()`); the contact is at signed offset a
    along t̂ from the bat's mount on face `side` (default: the bat's middle,
    a = -side l_b / 2; a point on the bat has -side a in (0, l_b], eq. 44).
    """
    from wambat.config import OBJECT_NAMES, load_object

    if arm is None:
        from wambat.model.arm import load_arm

        arm = load_arm()
    phi, omega = np.asarray(phi, float), np.asarray(omega, float)
    a = -side * 0.5 * arm.l_b if a is None else a
    if not arm.on_bat(np.asarray(a, float), side):
        raise ValueError(f"a = {a!r} on side {side} is not on the bat (-side a must lie in "
                         f"(0, {arm.l_b:.4g}])")
    off = arm.face_offset
    n, t = arm.normal(phi, side), arm.tangent(phi, side)
    u_b = arm.contact_velocity(phi, omega, a, side, off)
    J, M = arm.contact_jacobian(phi, a, side, off), arm.mass_matrix(phi)
    A = J @ np.linalg.solve(M, J.T)  # the arm's inverse inertia at the contact
    rows = []
    for name in OBJECT_NAMES:
        obj = load_object(name)
        m, s, e, mu = obj.mass, obj.moment_of_inertia, obj.restitution, obj.friction
        r_o = contact_offsets(obj, n, t)
        v = point_velocity(np.asarray(v_o, float), omega_o, r_o) - u_b  # eq. (2)
        out = {}
        for kind, W in (("rigid", inverse_inertia_object(m, s, r_o)),
                        ("arm", inverse_inertia_arm(m, s, r_o, J, M))):
            r = solve(W, n, v, mu, e)
            vo, wo = object_after(v_o, omega_o, m, s, r_o, r.impulse)
            out[kind] = (r, vo, float(wo))
        (r0, v0, w0), (r1, v1, w1) = out["rigid"], out["arm"]
        dtheta = joint_velocity_jump(J, M, r1.impulse)
        rows.append({
            "object": name, "mass": m, "e": e, "mu": mu, "a": float(a), "side": side,
            "arm_effective_mass_n": float(1.0 / (n @ A @ n)),
            "sequence": (r0.sequence, r1.sequence), "final_mode": (r0.final_mode, r1.final_mode),
            "v_after_rigid": v0.tolist(), "v_after_arm": v1.tolist(),
            "omega_after_rigid": w0, "omega_after_arm": w1,
            "speed_change_rel": float((np.linalg.norm(v1) - np.linalg.norm(v0))
                                      / np.linalg.norm(v0)),
            "velocity_change_rel": float(np.linalg.norm(v1 - v0) / np.linalg.norm(v0)),
            "position_change_mm": float(1e3 * FLIGHT_TIME * np.linalg.norm(v1 - v0)),
            "direction_change_deg": float(np.degrees(np.arctan2(
                v0[0] * v1[1] - v0[1] * v1[0], v0 @ v1))),
            "omega_change_rel": float((w1 - w0) / w0) if w0 != 0.0 else float("nan"),
            "impulse_change_rel": float(np.linalg.norm(r1.impulse - r0.impulse)
                                        / np.linalg.norm(r0.impulse)),
            "joint_velocity_jump": dtheta.tolist(),
        })
    return rows


def arm_effect_along_bat(arm=None, distances=(0.005, 0.05, 0.105, 0.16, 0.21),
                         side: int = 1) -> list[dict]:
    """`arm_effect_rows` at several distances u from the bat's mount along the bat [m]
    (pose (66)); the signed offset of eq. (42) is a = -side u."""
    if arm is None:
        from wambat.model.arm import load_arm

        arm = load_arm()
    return [{"u": u, "rows": arm_effect_rows(arm, a=-side * u, side=side)} for u in distances]


def _fmt(x, digits=5):
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(_fmt(y, digits) for y in x) + ")"
    if isinstance(x, str):
        return x
    return f"{x:.{digits}g}"


def fig3_markdown() -> str:
    """The Fig. 3 table of docs/impact.md as Markdown."""
    lines = ["| inst. | mu | hyp. | sequence | final | I_nc | I_ns | I_nr | I_r | T- | T+ "
             "| D_fric | D_rest | created |", "|" + "---|" * 14]
    for r in fig3_rows():
        lines.append("| " + " | ".join(_fmt(r[k], 5) for k in (
            "instance", "mu", "hypothesis", "sequence", "final_mode", "I_nc", "I_ns", "I_nr",
            "impulse", "kinetic_before", "kinetic_after", "dissipated_friction",
            "dissipated_restitution", "energy_created")) + " |")
    return "\n".join(lines)


def markdown() -> str:
    """The tables of docs/impact.md as Markdown."""
    lines = [fig3_markdown()]
    lines += ["", "Section 2.6, Fig. 3(c) under Poisson:", ""]
    lines += [f"- {k} = {v:.6g}" for k, v in poisson_check().items()]
    lines += ["", "| object | m [kg] | arm m_eff along n [kg] | v_o+ (57) [m/s] "
              "| v_o+ (arm) [m/s] | ‖Δv_o+‖/‖v_o+‖ | speed change | direction change [deg] "
              f"| Δp after {FLIGHT_TIME} s [mm] | ω_o+ (57) | ω_o+ (arm) | Δθ̇ (56) [rad/s] |",
              "|" + "---|" * 12]
    for r in arm_effect_rows():
        lines.append("| " + " | ".join((
            r["object"], _fmt(r["mass"], 4), _fmt(r["arm_effective_mass_n"], 4),
            _fmt(r["v_after_rigid"], 4), _fmt(r["v_after_arm"], 4),
            f"{100 * r['velocity_change_rel']:.2f} %", f"{100 * r['speed_change_rel']:.2f} %",
            _fmt(r["direction_change_deg"], 3),
            f"{r['position_change_mm']:.1f}",
            _fmt(r["omega_after_rigid"], 4),
            _fmt(r["omega_after_arm"], 4), _fmt(r["joint_velocity_jump"], 3))) + " |")
    sweep = arm_effect_along_bat()
    names = [r["object"] for r in sweep[0]["rows"]]
    lines += ["", "| u [m] from the mount | arm m_eff along n [kg] | " + " | ".join(
        f"‖Δv_o+‖/‖v_o+‖ {k}" for k in names) + " |", "|" + "---|" * (2 + len(names))]
    for item in sweep:
        rows = item["rows"]
        lines.append(f"| {item['u']:.3f} | {rows[0]['arm_effective_mass_n']:.3f} | " + " | ".join(
            f"{100 * r['velocity_change_rel']:.2f} %" for r in rows) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown())
