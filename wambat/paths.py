"""Where the project's data lives: robot descriptions, configuration, test data.

The package is installed in editable mode from the repository (`make venv`), so
`robots/` and `config/` are found beside the `wambat/` package. `WAMBAT_ROOT`
overrides the repository root.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CONFIG_DIR", "REPO_ROOT", "ROBOTS_DIR", "TEST_DATA_DIR", "VIZ_DIR"]

REPO_ROOT = Path(os.environ.get("WAMBAT_ROOT", Path(__file__).resolve().parent.parent))
CONFIG_DIR = REPO_ROOT / "config"
ROBOTS_DIR = REPO_ROOT / "robots"
VIZ_DIR = REPO_ROOT / "viz"
TEST_DATA_DIR = REPO_ROOT / "tests" / "data"
