"""The package's import graph keeps the layout's rules (issue 11).

Every module of `wambat/` is parsed (ast: every import, at module level, inside functions
and under `if TYPE_CHECKING:`), and the graph of imports between wambat's modules must have
no circle; the library (model, perception, estimation, prediction, planning, trajectory,
link and the top-level modules) must import none of cli, bench, sim, viewer, studies; and
only `wambat/viewer/` may import meshcat.

An edge goes to the most specific module named: `from wambat.model.arm import planar`
reaches `wambat.model.arm.planar`, `from wambat.model.arm import Arm` reaches the package
`wambat.model.arm` (its `__init__`).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "wambat"
APPS = ("wambat.cli", "wambat.bench", "wambat.sim", "wambat.viewer", "wambat.studies")
LIBRARY_PACKAGES = ("wambat.model", "wambat.perception", "wambat.estimation",
                    "wambat.prediction", "wambat.planning", "wambat.trajectory", "wambat.link")


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, name: str, modules: set[str]) -> set[str]:
    """Every module named by an import in the file (wambat's resolved to the most specific
    module that exists; others by their top-level name)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in modules else base)
    return found


def import_graph(root: Path = ROOT) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(edges between wambat's modules, every import of each module)."""
    files = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    modules = set(files)
    every = {name: imports_of(path, name, modules) for name, path in files.items()}
    edges = {}
    for name, targets in every.items():
        inside = set()
        for target in targets:
            # `import wambat.a.b` names wambat.a.b; a name that is not a module is an
            # attribute of the closest module above it
            while target and target not in modules and target.startswith("wambat"):
                target = target.rpartition(".")[0]
            if target in modules and target != name:
                inside.add(target)
        edges[name] = inside
    return edges, every


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import circle [a, b, ..., a], or None (depth-first search, colours)."""
    colour = dict.fromkeys(edges, 0)          # 0 new, 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if colour.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if colour.get(nxt) == 0:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(edges):
        if colour[node] == 0:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def in_package(name: str, packages: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in packages)


def is_library(name: str) -> bool:
    """The library: its packages and the top-level modules (wambat.errors, ...)."""
    return in_package(name, LIBRARY_PACKAGES) or name.count(".") <= 1 and not in_package(
        name, APPS)


def violations(edges: dict[str, set[str]], every: dict[str, set[str]]) -> list[str]:
    found = [f"{name} imports {target}" for name, targets in sorted(edges.items())
             if is_library(name) for target in sorted(targets) if in_package(target, APPS)]
    found += [f"{name} imports {target}" for name, targets in sorted(every.items())
              if not in_package(name, ("wambat.viewer",))
              for target in sorted(targets) if target.split(".")[0] == "meshcat"]
    return found


@pytest.fixture(scope="module")
def graph() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    return import_graph()


def test_graph_sees_the_package(graph):
    """The parse finds the modules and their edges (a graph that saw nothing passes)."""
    edges, _ = graph
    assert len(edges) > 80
    assert "wambat.trajectory.mpc.qp" in edges["wambat.trajectory.mpc.generator"]
    assert "wambat.model.arm.planar" in edges["wambat.model.arm.arm"]


def test_no_import_circle(graph):
    edges, _ = graph
    cycle = find_cycle(edges)
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def test_library_does_not_import_the_applications_and_only_the_viewer_meshcat(graph):
    edges, every = graph
    assert violations(edges, every) == []


def test_planted_violations_are_found(tmp_path):
    """A copy of a small tree with a TYPE_CHECKING circle, a function-level import of the
    CLI from the library and meshcat outside the viewer: each one is reported."""
    pkg = tmp_path / "wambat"
    for sub in ("model", "cli", "viewer"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "model" / "a.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from wambat.model.b import B\n")
    (pkg / "model" / "b.py").write_text(
        "from wambat.model import a\n\ndef f():\n    from wambat.cli import main\n"
        "    import meshcat\n")
    (pkg / "viewer" / "draw.py").write_text("import meshcat.geometry\n")
    edges, every = import_graph(pkg)
    assert find_cycle(edges) == ["wambat.model.a", "wambat.model.b", "wambat.model.a"]
    assert violations(edges, every) == ["wambat.model.b imports wambat.cli",
                                        "wambat.model.b imports meshcat"]


def test_package_entry_points_are_lazy_and_resolve():
    """`import wambat` loads none of Pinocchio, SciPy, numba (a fresh interpreter); every
    name of `wambat.__all__` then resolves to the object of its home module."""
    import subprocess
    import sys

    code = ("import sys, wambat; print(sorted(m for m in ('pinocchio', 'scipy', 'numba') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
    import wambat
    from wambat.estimation.hybrid import HybridEstimator
    from wambat.model.arm import load_arm
    from wambat.prediction.predictors import get_predictor
    from wambat.trajectory import make_generator

    assert (wambat.load_arm, wambat.HybridEstimator, wambat.get_predictor,
            wambat.make_generator) == (load_arm, HybridEstimator, get_predictor, make_generator)
    assert all(hasattr(wambat, name) for name in wambat.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        wambat.nope  # noqa: B018
