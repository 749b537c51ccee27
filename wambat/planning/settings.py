"""The planner's settings: what is pluggable (predictor, generator, inverse inertia), the
discretization of Section 6, and the batting-time search of Algorithm 1 (Section 7).

`PlannerSettings` validates itself; `PlannerSettings.from_file()` reads `config/planner.toml`
(or another file with the same keys; a key that is not a setting is an error naming it).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import tomllib

from wambat.errors import ConfigError, InputError
from wambat.model.arm.drives import DRIVE_ARMATURE
from wambat.prediction.predictors import MAX_HORIZON

__all__ = ["CHOICES", "INERTIA", "LIMITS", "MODES", "SECTION_BITS", "WINDOW", "WINDOWS",
           "PlannerSettings"]

MODES = ("paper", "region")
CHOICES = ("innermost", "robust")   # region mode's choice rule (search.py, robust.py)
WINDOWS = ("vertical", "horizontal")   # what the target reads of a crossing's move (robust.py)
INERTIA = ("infinite", "arm")       # W of eq. (57), or W_o + J M⁻¹ Jᵀ (eq. 56)
LIMITS = ("wam", "paper")           # Φ1, Φ2 ∩ the WAM's stops, or the paper's Φ1, Φ2
PREDICTOR_NAMES = ("closed_form", "rk4", "gravity")
GENERATOR_NAMES = ("quartic", "ruckig", "mpc")

# paper mode's tracking of [η_a, η_b] (Section 6, step 3; `tracking`, `paper_numba`)
WINDOW = 4          # ω2 steps evaluated per call on each side of a tracked bound
SECTION_BITS = 3    # each refinement call splits a bracket into 2**3 parts


@dataclass(frozen=True)
class PlannerSettings:
    """Everything a planning cycle can be configured with."""

    mode: str = "paper"
    predictor: str = "rk4"            # post-impact task test (53); the paper's: "closed_form"
    incoming_predictor: str = "rk4"   # the object's flight to t* (Algorithm 1 line 9)
    generator: str = "quartic"        # joint trajectories (59) and their reachable sets
    inertia: str = "infinite"
    limits: str = "wam"
    torque_check: bool = False        # check the chosen plan's torques by inverse dynamics
    contact_samples: int = 50         # discretized s over the feasible stretch of γ(s)
    scan_samples: int = 720           # s over the whole boundary to find that stretch
    omega2_samples: int = 50          # discretized ω2 over its reduced range (step 2)
    omega1_intervals: int = 8         # l: subintervals of [ζ_a, ζ_b] (step 2(b))
    tracking_step_fraction: float = 0.04   # ω2 step of the tracking, × |Ω2|
    boundary_bisections: int = 6      # bisections on each tracked bound η_a, η_b
    task_tolerance: float = 1e-4      # [m] |q_y − d_y| at which ω1's bisection stops
    task_horizon: float = 1.2         # [s] search horizon of the task test
    task_table: bool = True           # region mode: (53)'s sign tests from a per-t* table
    impulse_table: bool = True        # tabulated sign tests: impulses from a per-pose table
    task_grid: int = 24               # bracketing intervals of the task test
    batting_x: float = 0.30           # [m] t* initialised where the object reaches this x
    delta_t: float = 0.01             # [s] δt of Algorithm 1 line 13
    max_tries: int = 7                # batting times tried per cycle (t*, t*+δt, t*−δt, …)
    min_swing: float = 0.02           # [s] smallest t* − t_a planned for
    reuse_shift: float = 1e-3         # [m] a task table kept for a later cycle
                                      # while p(t*) moves at most this (0: never kept)
    table_threads: int = 1            # numba threads for the task table's v* (1: one chain
                                      # of rows, the reference; > 1: one chain per spin)
    armature: tuple[float, float] = DRIVE_ARMATURE  # [kg m²] drives' reflected inertia
    # the chosen state's second-contact screen (`second_contact`): the bat's follow-through
    # against the object's predicted post-impact flight, sampled after t*
    second_contact_check: bool = False
    second_contact_window: float = 0.3        # [s] after t* (the simulator watches 0.3 s)
    second_contact_step: float = 1e-3         # [s] sampling step (refined where close)
    second_contact_separation: float = 2e-3   # [m] gap that counts as separated
    second_contact_clearance: float = 0.0     # [m] a later gap at most this is a contact
    second_contact_alternates: int = 4        # other states of the region tried on failure
    # region mode: other found states of Ξ tried when the chosen one fails its own checks
    # (NO_TRAJECTORY, NO_STOP of `_plan_from`; `Planner._alternates`); paper mode: never
    choice_alternates: int = 4
    # region mode's choice rule: the innermost cell, or the one whose crossing moves least
    # under the planner's uncertainty (`robust.py`): the belief's relative σ of e, μ, e_d,
    # e_m, the target's window, the boundary margin kept and the candidates evaluated; not
    # read in paper mode (its choice is (65))
    region_choice: str = "innermost"
    belief_e: float = 0.05
    belief_mu: float = 0.05
    belief_e_d: float = 0.05
    belief_e_m: float = 0.05
    robust_window: str = "vertical"
    robust_margin: float = 0.5
    robust_candidates: int = 12

    def __post_init__(self) -> None:
        for name, choices in (("mode", MODES), ("inertia", INERTIA), ("limits", LIMITS),
                              ("predictor", PREDICTOR_NAMES),
                              ("incoming_predictor", PREDICTOR_NAMES),
                              ("generator", GENERATOR_NAMES), ("region_choice", CHOICES),
                              ("robust_window", WINDOWS)):
            if getattr(self, name) not in choices:
                raise InputError(f"{name} = {getattr(self, name)!r} must be one of "
                                 f"{', '.join(map(repr, choices))}")
        for name, lo in (("contact_samples", 2), ("scan_samples", 8), ("omega2_samples", 2),
                         ("omega1_intervals", 1), ("boundary_bisections", 0),
                         ("task_grid", 1), ("max_tries", 1), ("table_threads", 1),
                         ("second_contact_alternates", 0), ("choice_alternates", 0),
                         ("robust_candidates", 1)):
            value = getattr(self, name)
            if not isinstance(value, int) or value < lo:
                raise InputError(f"{name} = {value!r} must be an integer >= {lo}")
        for name in ("tracking_step_fraction", "task_tolerance", "task_horizon", "delta_t",
                     "min_swing", "second_contact_window", "second_contact_step",
                     "second_contact_separation"):
            value = float(getattr(self, name))
            if not value > 0.0:
                raise InputError(f"{name} = {value!r} must be > 0")
        if not float(self.second_contact_window) <= MAX_HORIZON:
            raise InputError(f"second_contact_window = {self.second_contact_window!r} s must be "
                             f"<= MAX_HORIZON = {MAX_HORIZON} s")
        if not float(self.second_contact_clearance) >= 0.0:
            raise InputError(f"second_contact_clearance = {self.second_contact_clearance!r} "
                             "must be >= 0 [m]")
        for name in ("belief_e", "belief_mu", "belief_e_d", "belief_e_m"):
            value = float(getattr(self, name))
            if not 0.0 <= value < 1.0:
                raise InputError(f"{name} = {value!r} must be a relative σ in [0, 1)")
        if not 0.0 <= float(self.robust_margin) <= 1.0:
            raise InputError(f"robust_margin = {self.robust_margin!r} must be in [0, 1]")
        if not float(self.reuse_shift) >= 0.0:
            raise InputError(f"reuse_shift = {self.reuse_shift!r} must be >= 0 [m]")
        if len(self.armature) != 2 or any(not float(x) >= 0.0 for x in self.armature):
            raise InputError(f"armature = {self.armature!r} must be two values >= 0 [kg m²]")

    @classmethod
    def from_file(cls, path: Path | str | None = None) -> PlannerSettings:
        """Settings from a TOML file of top-level keys (default `config/planner.toml`)."""
        from wambat.config import CONFIG_DIR

        path = Path(path) if path is not None else CONFIG_DIR / "planner.toml"
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as err:
            raise ConfigError(path, "(file)", f"cannot be read: {err}") from err
        if "armature" in data:
            data["armature"] = tuple(data["armature"])
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise ConfigError(path, key, f"is not a planner setting; valid: {sorted(known)}")
        try:
            return cls(**data)
        except InputError as err:
            raise ConfigError(path, "(value)", str(err)) from err

    def replace(self, **changes: object) -> PlannerSettings:
        """A copy with `changes` (validated); unknown names raise InputError."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise InputError(f"planner setting(s) {unknown} unknown; valid: {sorted(known)}")
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return PlannerSettings(**values)  # type: ignore[arg-type]
