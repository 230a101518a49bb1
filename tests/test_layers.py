"""The layer order of the library, checked on every import statement (module level or inside a
function): route → corridor → planner → plan → simulator → result, with plotting, experiments
and the command line on top. A lower layer never imports a higher one."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "aheadcover"

#: What each computing package may not import (plotting, experiments and the CLI sit above all
#: of them; the façade ``coverage`` above plans and simulation).
ABOVE = ("aheadcover.cli", "aheadcover.plotting", "aheadcover.experiments", "aheadcover.demo")
FORBIDDEN = {
    "geometry": (*ABOVE, "aheadcover.plans", "aheadcover.simulation", "aheadcover.coverage",
                 "aheadcover.selective", "aheadcover.optw"),
    "theory": (*ABOVE, "aheadcover.coverage"),
    "kinematics": (*ABOVE, "aheadcover.coverage", "aheadcover.selective"),
    "routes": (*ABOVE, "aheadcover.coverage"),
    "plans": (*ABOVE, "aheadcover.coverage", "aheadcover.simulation"),
    "simulation": (*ABOVE, "aheadcover.coverage"),
    "optw": (*ABOVE, "aheadcover.selective", "aheadcover.coverage"),
    "selective": ABOVE,
    "io": (*ABOVE, "aheadcover.coverage"),
    # live operation sits on the computing layers (the LiveSession will drive the planners)
    "live": ABOVE,
    "coverage.py": ABOVE,
}


def _imports(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out += [(node.lineno, node.module)]
            out += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_never_imports_one_above_it(layer):
    files = [SRC / layer] if layer.endswith(".py") else sorted((SRC / layer).rglob("*.py"))
    assert files and all(f.exists() for f in files)
    bad = [f"{f.relative_to(SRC)}:{line} imports {name}"
           for f in files for line, name in _imports(f)
           if any(name == p or name.startswith(p + ".") for p in FORBIDDEN[layer])]
    assert not bad, "\n".join(bad)


def test_the_check_sees_imports_inside_functions(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def g():\n    from aheadcover.cli import main\n    import aheadcover.plotting\n")
    assert [n for _, n in _imports(f)] == ["aheadcover.cli", "aheadcover.cli.main",
                                           "aheadcover.plotting"]


# ---------------------------------------------------------------------- import cycles
def _module_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (every import statement, at any depth)."""
    mods: dict[str, Path] = {}
    for f in SRC.rglob("*.py"):
        parts = f.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = f
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, f in mods.items():
        for _, target in _imports(f):
            while target and target not in mods:
                target = target.rpartition(".")[0]
            # a module's own package __init__ runs before it anyway: not an edge
            if target and target != m and not m.startswith(target + "."):
                graph[m].add(target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[tuple[str, ...]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(tuple(sorted(comp)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_no_import_cycle_between_modules():
    """No module imports itself through others, at any depth (issue 17 ended the last four:
    experiments chapter5/runner/sweeps, io geodetic/gpx/kml, optw partition/solve and
    optw/solvers dplns/heuristic/labelling)."""
    assert _cycles(_module_graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(g) == [("a", "b", "c")]


def _package_graph() -> dict[str, set[str]]:
    """Top-level package (or module) of ``aheadcover`` -> the ones its modules import."""
    def top(mod: str) -> str:
        parts = mod.split(".")
        return ".".join(parts[:2])

    out: dict[str, set[str]] = {}
    for m, targets in _module_graph().items():
        if m == "aheadcover":
            continue  # the package's front door re-exports from every layer
        src = top(m)
        out.setdefault(src, set())
        for t in targets:
            if t != "aheadcover" and top(t) != src:
                out[src].add(top(t))
    for targets in out.values():
        targets &= set(out)
    return out


def test_no_import_cycle_between_packages():
    """geometry, plans, simulation, selective, optw, io, …: no two import each other, even
    through others (the review found plans ⇄ simulation and selective ⇄ plotting)."""
    graph = _package_graph()
    assert {"aheadcover.plans", "aheadcover.simulation", "aheadcover.cli"} <= set(graph)
    assert _cycles(graph) == []
