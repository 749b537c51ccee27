"""The planner's compiled kernels, each a `*_numba` module of this package with its NumPy
reference beside it: loaded by name where numba is installed (a dependency, so in practice
always), None where it is not, and the caller then runs the reference."""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["kernel"]


def kernel(name: str) -> ModuleType | None:
    """The module `wambat.planning.<name>` (e.g. "space_numba"), or None when it cannot be
    imported because numba is missing."""
    try:
        return importlib.import_module(f"wambat.planning.{name}")
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
