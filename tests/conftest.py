"""Fixtures shared across the suite: the planar arm loaded from the URDF, the camera."""

from __future__ import annotations

import pytest

from wambat.model.arm import Arm, load_arm
from wambat.perception.camera import Camera


@pytest.fixture(scope="session")
def arm() -> Arm:
    """The planar arm from the shipped URDF and `config/arm.toml` (built complete, read-only)."""
    return load_arm()


@pytest.fixture(scope="session")
def cam() -> Camera:
    """The paper's camera from `config/camera.toml`."""
    return Camera.from_config()
