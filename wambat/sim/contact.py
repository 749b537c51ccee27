"""Contact in the simulated world: the first touch of bat and object, and the strike.

`first_contact` searches one control tick [t0, t1] (skipped when the bounding circles are
farther apart than the tick's largest approach) by conservative advancement: at each
instant the gap g between the bat (a board of thickness 2h, `bat_shape`) and the object's
true shape (`wambat.sim.shapes`) is computed and time advances by g / V, V a bound on the
speed of approach of any two points (object: ‖v‖ + |ω_o| ρ_o; bat: |ω1| ρ1 + |ω2| ρ2, with
20 % margin), never less than `MIN_STEP`; a step that ends in overlap is bisected back to
the first touch. The planned contact is never assumed: whichever piece touches first decides
the contact point and the normal.

`resolve_strike` applies the arm-inclusive Stronge impact (Section 2, `wambat.model.impact`)
with W = W_o + J M⁻¹ Jᵀ (J of the touching bat point, M the *true* arm's mass matrix with
armature) and the true e, μ: the object gets eqs. (6), (7), the arm Δω = −M⁻¹ Jᵀ I (56).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.model.arm import Arm
from wambat.model.impact import inverse_inertia_arm, object_after, point_velocity, solve
from wambat.sim.flight import BodyState
from wambat.sim.shapes import Contact, Polygon, Shape, distance, place

__all__ = ["ArmMotion", "Strike", "bat_shape", "first_contact", "point_jacobian",
           "resolve_strike"]

CONTACT_TOL = 1e-5        # [m] gap at which bodies touch
MIN_STEP = 1e-6           # [s] smallest advancement step (V · MIN_STEP ≪ any thickness)
SPEED_MARGIN = 1.2        # safety factor on the approach-speed bound
MAX_ITERATIONS = 5000     # bound on advancement steps within one tick


def bat_shape(arm: Arm, phi: np.ndarray) -> Shape:
    """The bat board at joint angles phi (2,): mount→tip along the bat axis, ±h across."""
    mount = arm.link2_end(phi)
    psi = phi[0] + phi[1] + arm.phi_b
    b = np.array([np.cos(psi), np.sin(psi)])
    n = np.array([np.sin(psi), -np.cos(psi)])  # front normal, eq. (41)
    h, lb = arm.face_offset, arm.l_b
    return (Polygon(np.array([mount + h * n, mount + lb * b + h * n,
                              mount + lb * b - h * n, mount - h * n])),)


def point_jacobian(arm: Arm, phi: np.ndarray, c: np.ndarray) -> np.ndarray:
    """J (2, 2) of the bat's body point now at c: u_b = J ω (columns ω_k × (c − joint_k))."""
    elbow = arm.l1 * np.array([np.cos(phi[0]), np.sin(phi[0])])
    perp = lambda r: np.array([-r[1], r[0]])  # noqa: E731
    return np.stack([perp(c), perp(c - elbow)], axis=-1)


@dataclass(frozen=True)
class ArmMotion:
    """The arm over one tick: cubic Hermite between (φ, ω) at t0 and t1."""

    t0: float
    t1: float
    phi0: np.ndarray
    omega0: np.ndarray
    phi1: np.ndarray
    omega1: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        h = self.t1 - self.t0
        s = (t - self.t0) / h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        phi = h00 * self.phi0 + h10 * h * self.omega0 + h01 * self.phi1 + h11 * h * self.omega1
        d00, d10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
        d01, d11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        omega = (d00 * self.phi0 + d01 * self.phi1) / h + d10 * self.omega0 + d11 * self.omega1
        return phi, omega


def _speed_bound(arm: Arm, motion: ArmMotion, obj_speed: float, obj_spin: float,
                 obj_radius: float) -> float:
    reach2 = arm.l2 + arm.l_b + arm.face_offset
    reach1 = arm.l1 + reach2
    w = np.maximum(np.abs(motion.omega0), np.abs(motion.omega1))
    bat = w[0] * reach1 + w[1] * reach2
    return SPEED_MARGIN * (bat + obj_speed + abs(obj_spin) * obj_radius) + 1e-3


def first_contact(arm: Arm, motion: ArmMotion, flight, shape: Shape, radius: float,
                  tol: float = CONTACT_TOL) -> tuple[float, Contact, BodyState] | None:
    """First touch in [motion.t0, motion.t1] of the bat and the object on `flight`.

    flight: has `state(t) -> BodyState` on the tick; shape: the object's body-frame shape,
    radius its bounding radius [m]. Returns (t_c, contact from bat to object, object state).
    """
    def gap_at(t: float):
        o = flight.state(t)
        phi, _ = motion.at(t)
        return distance(bat_shape(arm, phi), place(shape, o.position, o.angle)), o

    s0 = flight.state(motion.t0)
    V = _speed_bound(arm, motion, 1.05 * float(np.hypot(*s0.velocity)) + 0.05, s0.spin, radius)
    # bounding circles first: bodies this far apart cannot touch within the tick
    psi = motion.phi0[0] + motion.phi0[1] + arm.phi_b
    centre = arm.link2_end(motion.phi0) + 0.5 * arm.l_b * np.array([np.cos(psi), np.sin(psi)])
    bat_radius = float(np.hypot(0.5 * arm.l_b, arm.face_offset))
    if (float(np.hypot(*(s0.position - centre))) - radius - bat_radius
            > V * (motion.t1 - motion.t0)):
        return None
    t, t_prev = motion.t0, motion.t0
    for _ in range(MAX_ITERATIONS):
        c, o = gap_at(t)
        if c.gap < -tol and t > t_prev:  # overshot within MIN_STEP: bisect to the touch
            lo, hi = t_prev, t
            while hi - lo > 1e-9:
                mid = 0.5 * (lo + hi)
                cm, om = gap_at(mid)
                if cm.gap > tol:
                    lo = mid
                else:
                    hi, c, o = mid, cm, om
            return hi, c, o
        if c.gap <= tol:
            return t, c, o
        if t >= motion.t1:
            return None
        t_prev, t = t, min(motion.t1, t + max(c.gap / V, MIN_STEP))
    return None  # pragma: no cover - MAX_ITERATIONS · MIN_STEP exceeds a tick


@dataclass(frozen=True)
class Strike:
    """One resolved impact (the episode's `impact` record)."""

    time: float
    contact_point: np.ndarray      # (2,) [m]
    normal: np.ndarray             # (2,) into the object
    offset: np.ndarray             # (2,) contact point − object's centre of mass [m]
    relative_velocity: np.ndarray  # (2,) object's contact point relative to the bat's [m/s]
    W: np.ndarray                  # (2, 2) [1/kg]
    impulse: np.ndarray            # (2,) on the object [N s]
    object_before: BodyState
    object_after: BodyState
    arm_velocity_jump: np.ndarray  # (2,) Δω [rad/s]
    kinetic_before: float          # [J] object + arm
    kinetic_after: float           # [J]
    approaching: bool              # False: touched while separating (no impulse)

    def record(self) -> dict:
        arr = lambda a: np.asarray(a).tolist()  # noqa: E731
        return {"time": self.time, "contact_point": arr(self.contact_point),
                "normal": arr(self.normal), "offset": arr(self.offset),
                "relative_velocity": arr(self.relative_velocity), "W": arr(self.W),
                "impulse": arr(self.impulse), "object_before": self.object_before.record(),
                "object_after": self.object_after.record(),
                "arm_velocity_jump": arr(self.arm_velocity_jump),
                "kinetic_before": self.kinetic_before, "kinetic_after": self.kinetic_after}


def resolve_strike(arm: Arm, M: np.ndarray, phi: np.ndarray, omega: np.ndarray,
                   contact: Contact, obj: BodyState, mass: float, sigma: float,
                   restitution: float, friction: float) -> Strike:
    """The Stronge impact of the object with the bat on the true arm (see the docstring)."""
    c = contact.point_b
    n = contact.normal  # from bat to object: into the object
    r_o = c - obj.position
    J = point_jacobian(arm, phi, c)
    u_b = J @ omega
    v = point_velocity(obj.velocity, obj.spin, r_o) - u_b  # eq. (2)
    W = inverse_inertia_arm(mass, sigma, r_o, J, M)       # W_o + J M⁻¹ Jᵀ
    kin = lambda vo, wo, w: float(0.5 * mass * vo @ vo + 0.5 * sigma * wo * wo  # noqa: E731
                                  + 0.5 * w @ M @ w)
    before = kin(obj.velocity, obj.spin, omega)
    if float(n @ v) >= 0.0:
        return Strike(obj.t, c, n, r_o, v, W, np.zeros(2), obj, obj, np.zeros(2), before,
                      before, False)
    result = solve(W, n, v, friction, restitution, hypothesis="stronge")
    impulse = np.asarray(result.impulse, dtype=float)
    v_plus, w_plus = object_after(obj.velocity, obj.spin, mass, sigma, r_o, impulse)  # (6), (7)
    d_omega = -np.linalg.solve(M, J.T @ impulse)  # eq. (56)
    after = BodyState(obj.t, obj.position.copy(), np.asarray(v_plus), obj.angle, float(w_plus))
    return Strike(obj.t, c, n, r_o, v, W, impulse, obj, after, d_omega, before,
                  kin(after.velocity, after.spin, omega + d_omega), True)
