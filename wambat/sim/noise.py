"""The default noise model of issue 14: how each throw's true world differs from the planner's.

Per throw (never tuned; docs/simulator.md states it):

- `coefficients`: e_d and e_m = Table 2's value × (1 + u), u ~ U[−0.1, 0.1], independent;
- `impact`: e and μ the same way;
- `camera`: measurement mode adds N(0, R) per axis, R = 1.11e-5 m², and 1.5° to the angle of
  the dumbbell and the square; rendered mode the perception layer's sensor noise and blur
  (the factor scales the noise's standard deviation);
- `arm_inertia`: the simulated arm's link masses and inertias × (1 + u), u ~ U[−0.05, 0.05];
- `arm_friction`: the drives' viscous friction (J1 0.78, J2 0.23 N m s/rad) × (1 + u),
  u ~ U[−0.2, 0.2]; the factor scales the friction itself (0 removes it) and the spread;
- `spin_decay`: ω_o(t) = ω_o(0) exp(−t/τ), τ = 2.5 s (the factor scales the rate 1/τ);
- `latency`: τ_p = 3.25 ms from image to trajectory switch;
- `jitter`: frame times ± 0.2 ms (uniform).

Every source takes a factor (`NAME=FACTOR`, 0 switches it off, 1 is the default): the
factor scales the half-width of u (or the noise's σ, the decay rate, the delay).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from wambat.errors import InputError
from wambat.model.arm.drives import DRIVE_ARMATURE, DRIVE_VISCOUS_FRICTION
from wambat.sim.arm import ArmTruth

__all__ = ["NOISE_SOURCES", "NoiseModel", "WorldDraw", "parse_noise"]

NOISE_SOURCES: Mapping[str, str] = MappingProxyType({
    "coefficients": "e_d, e_m x (1 + u), u ~ U[-0.1, 0.1]",
    "impact": "e, mu x (1 + u), u ~ U[-0.1, 0.1]",
    "camera": ("R = 1.11e-5 m^2 per axis, 1.5 deg orientation (measurement); "
               "sensor noise (rendered)"),
    "arm_inertia": "link masses and inertias x (1 + u), u ~ U[-0.05, 0.05]",
    "arm_friction": "viscous friction J1 0.78, J2 0.23 N m s/rad x (1 + u), u ~ U[-0.2, 0.2]",
    "spin_decay": "omega_o(t) = omega_o(0) exp(-t / 2.5 s)",
    "latency": "tau_p = 3.25 ms from image to trajectory switch",
    "jitter": "frame times +- 0.2 ms (uniform)",
})
COEFFICIENT_SPREAD = 0.1   # half-width of u for e_d, e_m, e, μ
INERTIA_SPREAD = 0.05      # half-width of u for the arm's masses and inertias
FRICTION_SPREAD = 0.2      # half-width of u for the drives' viscous friction
SPIN_DECAY_TIME = 2.5      # [s] τ of the true spin's decay
LATENCY = 3.25e-3          # [s] τ_p (Appendix G)
JITTER = 0.2e-3            # [s] half-width of the frame-time jitter
POSITION_VARIANCE = 1.11e-5  # [m²] R per axis (Appendix D)
ANGLE_SIGMA = math.radians(1.5)  # [rad] orientation noise of the dumbbell and the square


def parse_noise(items: Iterable[str] | Mapping[str, float]) -> dict[str, float]:
    """`["camera=0.5", "latency=0"]` (or a mapping) -> {name: factor}; InputError naming it."""
    out: dict[str, float] = {}
    pairs: list[tuple[str, float]]
    if isinstance(items, Mapping):
        pairs = [(str(k), float(v)) for k, v in items.items()]
    else:
        parsed = []
        for item in items:
            name, sep, value = str(item).partition("=")
            if not sep:
                raise InputError(f"noise {item!r} must read NAME=FACTOR (e.g. camera=0.5)")
            try:
                parsed.append((name.strip(), float(value)))
            except ValueError as err:
                raise InputError(f"noise {item!r}: FACTOR {value!r} is not a number") from err
        pairs = parsed
    for name, factor in pairs:
        if name not in NOISE_SOURCES:
            raise InputError(f"noise source {name!r} must be one of {', '.join(NOISE_SOURCES)}")
        if not (math.isfinite(factor) and factor >= 0.0):
            raise InputError(f"noise {name} = {factor!r} must be a finite factor >= 0")
        out[name] = float(factor)
    return out


@dataclass(frozen=True)
class WorldDraw:
    """One throw's true world (what the planner does not know)."""

    e_d: float
    e_m: float
    restitution: float
    friction: float
    arm: ArmTruth
    spin_decay_time: float     # [s]; inf = no decay
    latency: float             # [s]
    jitter: float              # [s] half-width
    position_variance: float   # [m²] per axis (measurement mode)
    angle_sigma: float         # [rad] (measurement mode, dumbbell and square)
    camera_scale: float        # factor on the rendered sensor noise

    def record(self) -> dict:
        """The drawn values as JSON-able numbers (an episode's `true_coefficients` and more)."""
        return {"e_d": self.e_d, "e_m": self.e_m, "e": self.restitution, "mu": self.friction,
                "arm_mass_scale": list(self.arm.mass_scale),
                "arm_inertia_scale": list(self.arm.inertia_scale),
                "arm_viscous_friction": list(self.arm.viscous_friction),
                "spin_decay_time": self.spin_decay_time, "latency": self.latency,
                "jitter": self.jitter}


@dataclass(frozen=True)
class NoiseModel:
    """Factors of the noise sources (1 = issue 14's default, 0 = off)."""

    factors: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # a plain dict (a mappingproxy does not pickle to worker processes); never mutated
        object.__setattr__(self, "factors", parse_noise(dict(self.factors)))

    @classmethod
    def off(cls) -> NoiseModel:
        """Every source switched off: the true world is the planner's."""
        return cls({name: 0.0 for name in NOISE_SOURCES})

    def factor(self, name: str) -> float:
        return self.factors.get(name, 1.0)

    def record(self) -> dict:
        """{source: {"factor", "model"}} for a campaign's JSON."""
        return {n: {"factor": self.factor(n), "model": d} for n, d in NOISE_SOURCES.items()}

    def draw(self, rng: np.random.Generator, e_d: float, e_m: float, restitution: float,
             friction: float) -> WorldDraw:
        """The true world of one throw from the nominal (Table 2) coefficients."""
        f = self.factor

        def scaled(value: float, spread: float) -> float:
            return value * (1.0 + rng.uniform(-spread, spread))

        c, i = COEFFICIENT_SPREAD * f("coefficients"), COEFFICIENT_SPREAD * f("impact")
        true_ed, true_em = scaled(e_d, c), scaled(e_m, c)
        true_e = min(1.0, scaled(restitution, i))
        true_mu = scaled(friction, i)
        s = INERTIA_SPREAD * f("arm_inertia")
        mass = tuple(1.0 + rng.uniform(-s, s, 2))
        inertia = tuple(1.0 + rng.uniform(-s, s, 2))
        fr = f("arm_friction")
        viscous = tuple(fr * b * (1.0 + rng.uniform(-FRICTION_SPREAD * fr, FRICTION_SPREAD * fr))
                        for b in DRIVE_VISCOUS_FRICTION)
        arm = ArmTruth(mass_scale=mass, inertia_scale=inertia,  # type: ignore[arg-type]
                       armature=DRIVE_ARMATURE, viscous_friction=viscous,  # type: ignore[arg-type]
                       # the drives' nominal b₀ (the controller's feed-forward) at this factor
                       nominal_viscous_friction=tuple(  # type: ignore[arg-type]
                           fr * b for b in DRIVE_VISCOUS_FRICTION))
        decay = f("spin_decay")
        cam = f("camera")
        return WorldDraw(
            e_d=true_ed, e_m=true_em, restitution=true_e, friction=true_mu, arm=arm,
            spin_decay_time=SPIN_DECAY_TIME / decay if decay > 0 else math.inf,
            latency=LATENCY * f("latency"), jitter=JITTER * f("jitter"),
            position_variance=POSITION_VARIANCE * cam * cam, angle_sigma=ANGLE_SIGMA * cam,
            camera_scale=cam)
