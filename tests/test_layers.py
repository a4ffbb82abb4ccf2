"""The import structure of src/rvq, read from the source (no module is imported).

docs/architecture.md draws these layers. Every import counts, at module level and inside
functions: a lazy import is still an arrow. Three rules:

- no import cycle between modules;
- an import goes down the layer table (or stays inside its own package), never up or sideways;
- no module imports another package's private name (``from rvq.x import _name``).

And no private part of numba is used but those listed in ``KNOWN_PRIVATE_NUMBA``.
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
    ("rvq.compiled",),
    ("rvq.agents", "rvq.vector"),
    ("rvq.runs",),
    ("rvq.report",),
    ("rvq.experiments", "rvq.sweep"),
    ("rvq.baselines",),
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
                # ``from rvq import compiled`` imports the module rvq.compiled; ``from rvq.compiled import kernels`` a name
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


# --- numba's private parts ---------------------------------------------------------------------

NUMBA = ("numba", "llvmlite")
NAMED_TUPLE_API = frozenset({"_replace", "_fields", "_field_defaults", "_asdict", "_make"})
"""Underscored by namedtuple so as not to clash with field names, yet public."""
PRIVATE_CODEGEN = frozenset({"inttoptr", "create_struct_proxy"})
"""Reading memory at a raw address as a numba structure: public names, a private layout."""

KNOWN_PRIVATE_NUMBA: dict[tuple[str, str], str] = {
    ("rvq/compiled/jit.py", "_nrt"): "leaves and kernels run without reference counting (each array row taken cost two atomics)",
    ("rvq/compiled/rules.py", "_nrt"): "the inlined and called rules take the leaves' option",
    ("rvq/compiled/rules.py", "_get_module_for_linking"): "inlined rules marked alwaysinline where callers link them: "
                                                      "public forceinline passes on to what compiles inside them",
    ("rvq/compiled/agent.py", "_nrt"): "the agent's steps run without reference counting",
    ("rvq/compiled/agent.py", "_meminfo"): "the structure's payload address, handed to the bound steps",
    ("rvq/compiled/agent.py", "inttoptr"): "the bound steps read the agent's structure at its payload address",
    ("rvq/compiled/agent.py", "create_struct_proxy"): "the same payload read as numba's structure model",
    ("rvq/compiled/agent.py", "numba.core.cgutils"): "the payload read's code generation",
    ("rvq/compiled/bar_trial.py", "_get_ptr_by_name"): "a robot's part chosen by pointer inside the team's payload",
    ("rvq/compiled/bar_trial.py", "numba.core.cgutils"): "the team's payload read's code generation",
    ("rvq/compiled/numerics.py", "_getvalue"): "the Generator model built field by field",
    ("rvq/compiled/numerics.py", "create_struct_proxy"): "the Generator model built field by field",
    ("rvq/compiled/numerics.py", "numba.core.cgutils"): "the Generator model's code generation",
    ("rvq/compiled/numerics.py", "numba.np.random.random_methods.buffered_bounded_lemire_uint32"):
        "numpy's bounded integer draw, to the same bits as Generator.integers",
}
"""``(file under src, name)``: the private numba uses left, each with why; the list may only shrink."""


def _numba_internal(name: str) -> bool:
    """A module of numba's internals (numba.core, numba.np) other than numba's types."""
    if name.split(".")[0] != "numba" or name.split(".")[1:2] not in (["core"], ["np"]):
        return False
    return not (name == "numba.core.types" or name.startswith("numba.core.types."))


def private_numba_uses(tree: ast.Module) -> list[tuple[str, int]]:
    """``(name, line)`` of each private numba use in a module: an import from numba's internals, an
    underscored name taken from numba, and, in a module that imports numba, an underscored attribute
    (not of ``self``), keyword or dict key or ``getattr`` name; ``inttoptr`` and ``create_struct_proxy`` anywhere."""
    found: list[tuple[str, int]] = []
    uses_numba = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                uses_numba |= alias.name.split(".")[0] in NUMBA
                if _numba_internal(alias.name) or any(p.startswith("_") for p in alias.name.split(".")[1:]):
                    found.append((alias.name, node.lineno))
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            if node.module.split(".")[0] not in NUMBA:
                continue
            uses_numba = True
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                if alias.name.startswith("_"):
                    found.append((alias.name, node.lineno))
                elif _numba_internal(full):
                    found.append((full, node.lineno))
        elif isinstance(node, (ast.Attribute, ast.Name)):
            name = node.attr if isinstance(node, ast.Attribute) else node.id
            if name in PRIVATE_CODEGEN:
                found.append((name, node.lineno))
    if not uses_numba:
        return found
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Attribute):
            own = isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")
            names = [] if own or node.attr in NAMED_TUPLE_API else [node.attr]
        elif isinstance(node, ast.keyword) and node.arg:
            names = [node.arg]
        elif isinstance(node, ast.Dict):
            names = [k.value for k in node.keys if isinstance(k, ast.Constant) and isinstance(k.value, str)]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in (
                "getattr", "hasattr", "setattr") and len(node.args) > 1 and isinstance(node.args[1], ast.Constant):
            names = [str(node.args[1].value)]
        found += [(n, node.lineno) for n in names if n.startswith("_") and not n.startswith("__")]
    return found


def private_numba_inventory(root: Path = SRC) -> dict[tuple[str, str], list[int]]:
    """Every private numba use under ``root``: ``(file, name)`` and the lines it is on."""
    uses: dict[tuple[str, str], list[int]] = {}
    for path in sorted((root / "rvq").rglob("*.py")):
        for name, line in private_numba_uses(ast.parse(path.read_text(), filename=str(path))):
            uses.setdefault((path.relative_to(root).as_posix(), name), []).append(line)
    for lines in uses.values():
        lines.sort()
    return uses


def unlisted_and_gone(uses: dict[tuple[str, str], list[int]], known: dict[tuple[str, str], str]) -> list[str]:
    new = [f"{file}:{uses[file, name][0]} uses numba's private {name}" for file, name in sorted(uses.keys() - known)]
    gone = [f"{file} no longer uses {name}: take it off KNOWN_PRIVATE_NUMBA" for file, name in sorted(known.keys() - uses)]
    return new + gone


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


def test_no_private_numba_use_but_the_known_ones():
    assert unlisted_and_gone(private_numba_inventory(), KNOWN_PRIVATE_NUMBA) == []


# --- the checks themselves can fail ----------------------------------------------------------


def test_a_cycle_is_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"a"}}) == [["a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_an_upward_or_sideways_import_and_a_private_read_are_found():
    upward = {"rvq.runs.engines": [("rvq.experiments.bar", "BarConfig", 3)],
              "rvq.sweep.jobs": [("rvq.experiments.jobs", None, 4)],
              "rvq.report.plots": [("rvq.runs.outputs", "read_timing", 5)]}
    assert layer_violations(upward) == [
        "rvq.runs.engines:3 imports rvq.experiments.bar (rvq.experiments is not below rvq.runs)",
        "rvq.sweep.jobs:4 imports rvq.experiments.jobs (rvq.experiments is not below rvq.sweep)",
    ]
    private = {"rvq.report.plots": [("rvq.runs.outputs", "_cell", 7), ("rvq.report.nav_plots", "_no_trace", 8)],
               "rvq.experiments.bench": [("rvq.stats._checks", "finite_sample", 9)]}
    assert private_reads(private) == [
        "rvq.report.plots:7 takes _cell from rvq.runs.outputs, private to another package",
        "rvq.experiments.bench:9 takes finite_sample from rvq.stats._checks, private to another package",
    ]


def test_function_level_and_relative_imports_are_read(tmp_path):
    package = tmp_path / "rvq" / "runs"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "lazy.py").write_text("def f():\n    from rvq.experiments import bar\n    from . import pool\n")
    (package / "pool.py").write_text("")
    found = {"rvq.runs", "rvq.runs.lazy", "rvq.runs.pool"}
    assert list(imports("rvq.runs.lazy", package / "lazy.py", found)) == [
        ("rvq.experiments", "bar", 2), ("rvq.runs.pool", None, 3)]


def test_a_private_numba_use_is_found_and_a_gone_one_is_named(tmp_path):
    package = tmp_path / "rvq" / "compiled"
    package.mkdir(parents=True)
    (package / "kernels.py").write_text(
        "import numba\nfrom numba.core import cgutils, types\nfrom numba.np.random import random_methods\n"
        "from numba.core.types import float64\n"
        "leaf = numba.njit(_nrt=False)\n"
        "def f(kernel, state, self, row):\n"
        "    kernel._cache.flush()\n"
        "    getattr(kernel, '_cache')\n"
        "    options = {'_dbg_optnone': True}\n"
        "    return state._meminfo.data, self._own, row._replace(x=1)\n")
    (package / "plain.py").write_text("import os\ndef g(builder, x):\n    os._exit(0)\n"
                                      "    return builder.inttoptr(x)\n")
    uses = private_numba_inventory(tmp_path)
    assert {name: lines for (_, name), lines in uses.items()} == {
        "numba.core.cgutils": [2], "numba.np.random.random_methods": [3], "_nrt": [5],
        "_cache": [7, 8], "_dbg_optnone": [9], "_meminfo": [10], "inttoptr": [4]}
    known = {("rvq/compiled/kernels.py", name): "why" for name in ("_nrt", "_cache", "_dbg_optnone", "_meminfo",
                                                                 "numba.core.cgutils", "numba.np.random.random_methods")}
    known["rvq/compiled/kernels.py", "_getvalue"] = "no longer there"
    assert unlisted_and_gone(uses, known) == [
        "rvq/compiled/plain.py:4 uses numba's private inttoptr",
        "rvq/compiled/kernels.py no longer uses _getvalue: take it off KNOWN_PRIVATE_NUMBA"]
