"""The project's exceptions.

Every error raised by wambat derives from `WambatError`. Bad input raises
`InputError`, which is also a `ValueError`, with the parameter, its value and the
rule it breaks in the message. Calling an object before it is ready (an estimator before its
first frames) raises `StateError`, a numerical reference that fails raises `NumericalError`;
both are also `RuntimeError`. Expected outcomes (no feasible state, no crossing) are return
values, never exceptions.
"""

from __future__ import annotations

__all__ = ["ConfigError", "InputError", "NumericalError", "StateError", "WambatError"]


class WambatError(Exception):
    """Base class of every error raised by wambat."""


class InputError(WambatError, ValueError):
    """A parameter has a value outside its allowed range or shape."""


class ConfigError(InputError):
    """A configuration file is missing, unreadable, or has a bad value.

    The message names the file, the key and the value.
    """

    def __init__(self, path: object, key: str, message: str):
        self.path = str(path)
        self.key = key
        super().__init__(f"{self.path}: {key}: {message}")



class StateError(WambatError, RuntimeError):
    """An object was called in a state that does not allow the call (e.g. not initialized)."""


class NumericalError(WambatError, RuntimeError):
    """A numerical reference computation failed (an integrator that did not finish)."""
