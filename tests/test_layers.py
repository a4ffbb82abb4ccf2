"""The import structure of src/rvq, read from the source (no module is imported).

docs/architecture.md draws these layers. Every import counts, at module level and inside
functions: a lazy import is still an arrow. Three rules:

- no import cycle between modules;
- an import goes down the layer table (or stays inside its own package), never up or sideways;
- no module imports another package's private name (``from rvq.x import _name``).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src"

LAYERS: list[tuple[str, ...]] = [
    ("rvq", "rvq.errors", "rvq.files", "rvq.progress", "rvq.rule"),
    ("rvq.config",),
    ("rvq.features", "rvq.stats"),
    ("rvq.units",),
    ("rvq.envs",),
    ("rvq.fast",),
    ("rvq.agents", "rvq.vector"),
    ("rvq.engine",),
    ("rvq.report",),
    ("rvq.experiments", "rvq.sweep"),
    ("rvq.baselines", "rvq.bench"),
    ("rvq.cli",),
]
"""Bottom to top. A module may import from its own package and from the rows below its own."""

KNOWN_PRIVATE_READS: set[tuple[str, str, str]] = set()
"""``(importer, module, name)`` private imports that are known and to be removed, not to be copied."""


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted((SRC / "rvq").rglob("*.py"))}


def imports(name: str, path: Path, known: set[str]) -> Iterator[tuple[str, str | None, int]]:
    """``(module imported, name taken from it or None, line)`` for every rvq import of a module."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "rvq":
                    yield alias.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            if base.split(".")[0] != "rvq":
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                # ``from rvq import fast`` imports the module rvq.fast; ``from rvq.fast import kernels`` a name
                yield (sub, None, node.lineno) if sub in known else (base, alias.name, node.lineno)


def graph() -> dict[str, list[tuple[str, str | None, int]]]:
    found = modules()
    known = set(found)
    return {name: [(target, taken, line) for target, taken, line in imports(name, path, known)]
            for name, path in found.items()}


def unit_of(module: str) -> str | None:
    """The layer table's entry that holds ``module``: its package, or the top-level module itself."""
    best = None
    for row in LAYERS:
        for unit in row:
            if (module == unit or module.startswith(unit + ".")) and (best is None or len(unit) > len(best)):
                best = unit
    return best


def rank_of(unit: str) -> int:
    return next(i for i, row in enumerate(LAYERS) if unit in row)


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module, or of one that imports itself (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in edges.get(v, ()):
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def layer_violations(imports_of: dict[str, list[tuple[str, str | None, int]]]) -> list[str]:
    bad = []
    for importer, targets in imports_of.items():
        own = unit_of(importer)
        for target, _, line in targets:
            theirs = unit_of(target)
            if own is None or theirs is None or own == theirs:
                continue
            if rank_of(theirs) >= rank_of(own):
                bad.append(f"{importer}:{line} imports {target} ({theirs} is not below {own})")
    return bad


def private_reads(imports_of: dict[str, list[tuple[str, str | None, int]]]) -> list[str]:
    bad = []
    for importer, targets in imports_of.items():
        for target, taken, line in targets:
            if unit_of(importer) == unit_of(target):
                continue
            private = [p for p in target.split(".") + [taken or ""] if p.startswith("_") and not p.startswith("__")]
            if private and (importer, target, taken) not in KNOWN_PRIVATE_READS:
                bad.append(f"{importer}:{line} takes {taken or target} from {target}, private to another package")
    return bad


# --- the house -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def house():
    return graph()


def test_every_module_has_a_layer(house):
    assert [m for m in house if unit_of(m) is None] == [], "add the new package to LAYERS and docs/architecture.md"


def test_no_import_cycle(house):
    edges = {m: {t for t, _, _ in targets if t in house} for m, targets in house.items()}
    assert cycles(edges) == []


def test_imports_go_down_the_layers(house):
    assert layer_violations(house) == []


def test_no_private_name_of_another_package(house):
    assert private_reads(house) == []


# --- the checks themselves can fail ----------------------------------------------------------


def test_a_cycle_is_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"a"}}) == [["a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_an_upward_or_sideways_import_and_a_private_read_are_found():
    upward = {"rvq.engine.runs": [("rvq.experiments.bar", "BarConfig", 3)],
              "rvq.sweep.jobs": [("rvq.experiments.jobs", None, 4)],
              "rvq.report.plots": [("rvq.engine.outputs", "read_timing", 5)]}
    assert layer_violations(upward) == [
        "rvq.engine.runs:3 imports rvq.experiments.bar (rvq.experiments is not below rvq.engine)",
        "rvq.sweep.jobs:4 imports rvq.experiments.jobs (rvq.experiments is not below rvq.sweep)",
    ]
    private = {"rvq.report.plots": [("rvq.engine.outputs", "_cell", 7), ("rvq.report.nav_plots", "_no_trace", 8)],
               "rvq.bench": [("rvq.stats._checks", "finite_sample", 9)]}
    assert private_reads(private) == [
        "rvq.report.plots:7 takes _cell from rvq.engine.outputs, private to another package",
        "rvq.bench:9 takes finite_sample from rvq.stats._checks, private to another package",
    ]


def test_function_level_and_relative_imports_are_read(tmp_path):
    package = tmp_path / "rvq" / "engine"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "lazy.py").write_text("def f():\n    from rvq.experiments import bar\n    from . import pool\n")
    (package / "pool.py").write_text("")
    found = {"rvq.engine", "rvq.engine.lazy", "rvq.engine.pool"}
    assert list(imports("rvq.engine.lazy", package / "lazy.py", found)) == [
        ("rvq.experiments", "bar", 2), ("rvq.engine.pool", None, 3)]
