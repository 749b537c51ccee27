"""The names the configuration knows: objects, shapes, kinds of target and their keys.

Shared by `wambat.config` (the loaders) and `wambat.config_schema` (the pydantic models) without
an import circle between them, and without importing pydantic at `wambat --help`.
"""

from __future__ import annotations

__all__ = ["GEOMETRY_KEYS", "OBJECT_NAMES", "SHAPES", "SIZE_KEYS", "TARGET_KINDS"]

OBJECT_NAMES = ("pingpong", "dumbbell", "square")
SHAPES = ("ball", "dumbbell", "square")
TARGET_KINDS = ("board", "pins", "net", "rings")
GEOMETRY_KEYS = {  # [m] (and [kg] for ball_mass) of each shape
    "ball": ("diameter",),
    "dumbbell": ("ball_diameter", "ball_mass", "rod_length", "rod_diameter"),
    "square": ("edge", "thickness"),
}
SIZE_KEYS = {"board": ("height", "width"), "pins": ("height", "width", "spacing"),
             "net": ("opening",), "rings": ("radii",)}  # [m] of each kind of target
