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
