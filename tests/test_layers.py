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


#: The import cycles left (issue 17, review §8.1-8.2: an io frame module under one module per
#: format; the OPTW search algorithms in modules of their own under thin backends). This list
#: may only shrink: a new cycle fails the test, and so does a listed one that is gone.
KNOWN_CYCLES = [
    ("aheadcover.io.geodetic", "aheadcover.io.gpx", "aheadcover.io.kml"),
    ("aheadcover.optw.solvers.dplns", "aheadcover.optw.solvers.heuristic",
     "aheadcover.optw.solvers.labelling"),
]


def test_no_import_cycle_but_the_known_ones():
    assert _cycles(_module_graph()) == sorted(KNOWN_CYCLES)


def test_the_cycle_finder_finds_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(g) == [("a", "b", "c")]
