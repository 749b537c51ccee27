"""wambat: batting an in-flight object to a target with a 2-DOF Barrett WAM.

An implementation of Jia, Gardner and Mu, "Batting an in-flight object to the
target", IJRR 38(4), 2019: planar frictional impact, projectile flight under drag
and Magnus, the WAM arm from its URDF, joint trajectories and their limits, and
image-based estimation of the object's motion.

The entry points a user starts from:

- `load_arm()`: the planar arm from the WAM's URDF (`wambat.model.arm`);
- `HybridEstimator`: the object's state from camera frames (`wambat.estimation.hybrid`);
- `get_predictor(name)`: a flight predictor (`wambat.prediction.predictors`);
- `make_generator(name)`: a joint-trajectory generator (`wambat.trajectory`);
- the errors `WambatError`, `InputError`, `ConfigError`, `StateError`, `NumericalError`.

The first four are imported on first use (PEP 562), so `import wambat` (and `wambat
--help`) does not import Pinocchio, SciPy or numba.
"""

from __future__ import annotations

import importlib

from wambat import _numba_cache
from wambat.errors import ConfigError, InputError, NumericalError, StateError, WambatError

_numba_cache.configure()   # before any kernel module imports numba (its docstring says why)

__version__ = "0.1.0"

TYPE_CHECKING = False   # True for type checkers; not `typing`'s, whose import costs a few ms
if TYPE_CHECKING:
    from wambat.estimation.hybrid import HybridEstimator
    from wambat.model.arm import load_arm
    from wambat.prediction.predictors import get_predictor
    from wambat.trajectory import make_generator

__all__ = [
    "ConfigError",
    "HybridEstimator",
    "InputError",
    "NumericalError",
    "StateError",
    "WambatError",
    "__version__",
    "get_predictor",
    "load_arm",
    "make_generator",
]

# name -> module that defines it, imported on first access
_LAZY = {
    "HybridEstimator": "wambat.estimation.hybrid",
    "get_predictor": "wambat.prediction.predictors",
    "load_arm": "wambat.model.arm",
    "make_generator": "wambat.trajectory",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value        # later reads skip this function
        return value
    raise AttributeError(f"module 'wambat' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
