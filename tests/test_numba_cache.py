"""The numba cache's folder (`wambat._numba_cache`): it lists every compiled module, its name
changes with any kernel source and with nothing else, and a user's NUMBA_CACHE_DIR is kept."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from wambat import _numba_cache as nc


def test_every_cached_kernel_module_is_hashed():
    package = Path(nc.PACKAGE)
    found = sorted(p.relative_to(package).as_posix() for p in package.rglob("*.py")
                   if p.name != "_numba_cache.py" and "cache=True" in p.read_text(encoding="utf-8"))
    assert sorted(nc.KERNEL_SOURCES) == found


def _copy_kernels(tmp_path):
    for name in nc.KERNEL_SOURCES:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(nc.PACKAGE) / name, tmp_path / name)


def test_the_folder_follows_the_kernel_sources(tmp_path):
    """The same sources give the same folder; one changed byte in any kernel file another."""
    root = str(tmp_path / "root")
    here = nc.cache_dir(root)
    _copy_kernels(tmp_path / "pkg")
    assert nc.cache_dir(root, str(tmp_path / "pkg")) == here
    callee = tmp_path / "pkg" / "planning" / "impact_numba.py"
    callee.write_bytes(callee.read_bytes() + b"\n")
    changed = nc.cache_dir(root, str(tmp_path / "pkg"))
    assert changed != here
    assert os.path.dirname(changed) == os.path.dirname(here) == root


def test_a_users_cache_dir_is_kept_else_the_digest_folder_is_set(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    nc.configure()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    import numba.core.config as config
    monkeypatch.setattr(config, "CACHE_DIR", config.CACHE_DIR)   # restored after the test
    nc.configure()
    assert os.environ["NUMBA_CACHE_DIR"] == nc.cache_dir(str(tmp_path / "xdg"))
    assert config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]

