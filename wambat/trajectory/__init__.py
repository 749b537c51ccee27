"""Joint-trajectory generators for the swing to the batting state (Section 5.3, Appendix E).

Three generators share the interface of `wambat.trajectory.base.Generator`:

- "quartic": the paper's quartic (59) with its exact range checks (60)-(64);
- "ruckig": jerk-limited time-optimal trajectories (ruckig, community version);
- "mpc": a QP over the remaining swing solved with OSQP (`wambat.trajectory.mpc`).

`GENERATORS[name]` imports the module on first use and returns the generator class; an
unknown name (or a module that is missing) raises `InputError` listing the valid keys.
`make_generator(name, **options)` builds an instance.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

from wambat.errors import InputError
from wambat.trajectory.base import (
    CheckResult,
    Generator,
    JointLimits,
    StartState,
    Terminal,
    Trajectory,
    Violation,
)
from wambat.trajectory.intervals import IntervalUnion

__all__ = [
    "GENERATORS",
    "CheckResult",
    "Generator",
    "IntervalUnion",
    "JointLimits",
    "StartState",
    "Terminal",
    "Trajectory",
    "Violation",
    "make_generator",
]

# name -> (module, class); imported lazily so that one missing backend does not break the rest
_REGISTRY: dict[str, tuple[str, str]] = {
    "quartic": ("wambat.trajectory.quartic", "QuarticGenerator"),
    "ruckig": ("wambat.trajectory.ruckig_generator", "RuckigGenerator"),
    "mpc": ("wambat.trajectory.mpc", "MpcGenerator"),
}


class _Registry(Mapping):
    """Read-only mapping name -> generator class, importing each module on first use."""

    def __getitem__(self, name: str) -> type:
        if name not in _REGISTRY:
            raise InputError(f"trajectory generator {name!r} is unknown; valid: "
                             f"{', '.join(sorted(_REGISTRY))}")
        module_name, class_name = _REGISTRY[name]
        try:
            module = importlib.import_module(module_name)
            return getattr(module, class_name)
        except (ImportError, AttributeError) as err:
            raise InputError(f"trajectory generator {name!r} is not available ({module_name}."
                             f"{class_name}: {err}); valid: {', '.join(sorted(_REGISTRY))}"
                             ) from err

    def __contains__(self, name: object) -> bool:
        return name in _REGISTRY

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(_REGISTRY))

    def __len__(self) -> int:
        return len(_REGISTRY)


GENERATORS: Mapping[str, type] = _Registry()


def make_generator(name: str, **options: object) -> Generator:
    """An instance of the generator `name` ("quartic", "ruckig", "mpc") built with `options`."""
    return GENERATORS[name](**options)
