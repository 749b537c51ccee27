"""numba's on-disk cache, in a folder named by the compiled sources' digest.

numba keys a cached function (`cache=True`) on its own file's time stamp and size only: a
kernel that inlines a compiled callee from another file keeps its stale machine code when
only the callee's file changes (numba's documented caching limitation). Every kernel module
of the package is therefore hashed together, and the cache lives in a folder of that digest:
any edit to any kernel recompiles them all once, nothing stale is ever loaded (numba's index
already refuses entries of another numba version, its file names carry Python's). A
`NUMBA_CACHE_DIR` set by the user is left as it is.

`configure()` runs when `wambat` is imported, before any kernel module imports numba; it
reads the KERNEL_SOURCES (≈ 0.4 MB, under a millisecond; CRC-32, since importing hashlib
costs more than that) and sets `NUMBA_CACHE_DIR` for this process and the processes it
starts (campaign workers). `tests/test_numba_cache.py` checks
that KERNEL_SOURCES lists every module that compiles with `cache=True`.
"""

from __future__ import annotations

import os
import sys
import zlib

__all__ = ["KERNEL_SOURCES", "cache_dir", "configure"]

PACKAGE = os.path.dirname(os.path.abspath(__file__))
# every module of the package that compiles with cache=True, relative to the package
KERNEL_SOURCES = (
    "link/safety_kernel.py",
    "link/segment_check.py",
    "model/flight/rk4_numba.py",
    "planning/cells_numba.py",
    "planning/choice_numba.py",
    "planning/chosen_numba.py",
    "planning/flight_kernel.py",
    "planning/impact_numba.py",
    "planning/paper_numba.py",
    "planning/poses_numba.py",
    "planning/robust_numba.py",
    "planning/second_contact_numba.py",
    "planning/space_numba.py",
    "planning/strike_numba.py",
    "planning/t_star_numba.py",
    "planning/tracking_numba.py",
    "trajectory/follow_through_numba.py",
    "trajectory/mpc/kernels.py",
    "trajectory/quartic/reachable_numba.py",
)


def cache_dir(root: str | None = None, package: str | None = None) -> str:
    """The cache folder of the kernel sources as they are now (in `package`, default this
    one): ROOT/wambat-numba-DIGEST, DIGEST the CRC-32s of every KERNEL_SOURCES file's name
    and bytes; ROOT `$XDG_CACHE_HOME`, else ~/.cache."""
    package = PACKAGE if package is None else package
    digest = 0
    for name in KERNEL_SOURCES:
        with open(os.path.join(package, *name.split("/")), "rb") as f:
            digest = zlib.crc32(f.read(), zlib.crc32(name.encode(), digest))
    if root is None:
        root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                 ".cache")
    return os.path.join(root, f"wambat-numba-{digest:08x}")


def configure() -> None:
    """NUMBA_CACHE_DIR = cache_dir() unless the user set it (numba reads it at its import;
    numba's own setting too if numba is imported already)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    path = cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = path
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.CACHE_DIR = path          # type: ignore[attr-defined]
