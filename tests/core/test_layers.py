"""The package layering of docs/architecture.md, read from the code's own imports.

Every `import` counts, including those inside functions: a cycle hidden by a late import is
still a cycle at run time. The rules:

- no import cycles between the project's modules;
- each top-level package imports only the packages below it (LAYERS);
- the planner (gcs.planner) is pure and imports nothing else of the GCS;
- the pure domain modules import no I/O (sockets, clocks, processes, MAVLink libraries).
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# What each top-level package may import besides itself and the standard library / third parties.
LAYERS: dict[str, set[str]] = {
    "acw": set(),
    "sitl_stub": {"acw"},
    "onboard": {"acw"},
    "gcs": {"acw"},
    "console": {"acw"},
    "campaign": {"acw", "console"},
    "acw_cli": {"acw", "sitl_stub", "onboard", "gcs", "console", "campaign"},
}

# Domain modules with no I/O: what they may not import (first dotted component).
PURE = [
    "acw.tasks", "acw.energy", "acw.formations", "acw.geometry", "acw.separation", "acw.px4", "acw.world",
    "acw.status", "acw.simparams", "acw.config", "gcs.planner",
]
IO_MODULES = {"socket", "asyncio", "subprocess", "threading", "time", "pymavlink", "mavsdk", "sqlite3"}


def _modules() -> dict[str, Path]:
    mods: dict[str, Path] = {}
    for pkg in LAYERS:
        for path in (ROOT / pkg).rglob("*.py"):
            if "generated" in path.parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            mods[".".join(parts)] = path
    return mods


def _imports(name: str, path: Path, mods: dict[str, Path]) -> tuple[set[str], set[str]]:
    """(project modules, all first components) imported by one module, function-level included."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    targets: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets += [f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in node.names]
    project, tops = set(), set()
    for t in targets:
        tops.add(t.split(".")[0])
        while t and t not in mods:
            t = t.rpartition(".")[0]
        if t and t != name:
            project.add(t)
    return project, tops


@pytest.fixture(scope="module")
def graph() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    mods = _modules()
    edges: dict[str, set[str]] = defaultdict(set)
    tops: dict[str, set[str]] = {}
    for name, path in mods.items():
        edges[name], tops[name] = _imports(name, path, mods)
    return edges, tops


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for start in list(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


def test_the_rule_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles(graph) -> None:
    edges, _ = graph
    assert _cycles(edges) == []


def test_each_package_imports_only_the_layers_below(graph) -> None:
    edges, _ = graph
    wrong = sorted(
        f"{m} imports {t}"
        for m, targets in edges.items()
        for t in targets
        if (top := t.split(".")[0]) != m.split(".")[0] and top not in LAYERS[m.split(".")[0]]
    )
    assert wrong == []


def test_the_planner_imports_nothing_else_of_the_gcs(graph) -> None:
    edges, _ = graph
    wrong = sorted(
        f"{m} imports {t}"
        for m, targets in edges.items()
        if m.startswith("gcs.planner")
        for t in targets
        if t.startswith("gcs.") and not t.startswith("gcs.planner")
    )
    assert wrong == []


def test_the_domain_core_does_no_io(graph) -> None:
    _, tops = graph
    wrong = sorted(
        f"{m} imports {io}"
        for m, imported in tops.items()
        if any(m == p or m.startswith(p + ".") for p in PURE)
        for io in imported & IO_MODULES
    )
    assert wrong == []
