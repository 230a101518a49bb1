"""Rules on the shape of the library's code (issue 17), checked on the sources.

* no function longer than :data:`MAX_FUNCTION_LINES` and no class longer than
  :data:`MAX_CLASS_LINES` (ruff checks complexity, C901, but has no length rule);
* the command line is thin: ``cli/`` holds at most 15 % of the library's lines, and no module
  outside it imports argparse or prints.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "aheadcover"
MAX_FUNCTION_LINES = 100
MAX_CLASS_LINES = 300


def _trees() -> list[tuple[Path, ast.Module]]:
    return [(f, ast.parse(f.read_text(encoding="utf-8"))) for f in sorted(SRC.rglob("*.py"))]


def _too_long(tree: ast.Module) -> list[tuple[str, int, int]]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            assert node.end_lineno is not None
            lines = node.end_lineno - node.lineno + 1
            limit = MAX_CLASS_LINES if isinstance(node, ast.ClassDef) else MAX_FUNCTION_LINES
            if lines > limit:
                out.append((node.name, node.lineno, lines))
    return out


def test_no_function_over_100_lines_and_no_class_over_300():
    bad = [f"{f.relative_to(SRC)}:{line} {name} has {n} lines"
           for f, tree in _trees() for name, line, n in _too_long(tree)]
    assert not bad, "\n".join(bad)


def test_the_length_check_sees_a_long_function():
    body = "\n".join(f"    x{k} = {k}" for k in range(MAX_FUNCTION_LINES))
    assert [n for n, _, _ in _too_long(ast.parse(f"def f():\n{body}\n"))] == ["f"]
    assert _too_long(ast.parse("def g():\n    return 1\n")) == []


def _prints_or_argparse(tree: ast.Module) -> list[int]:
    out = []
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id == "print"):
            out.append(node.lineno)
        elif isinstance(node, ast.Import) and any(a.name == "argparse" for a in node.names):
            out.append(node.lineno)
        elif isinstance(node, ast.ImportFrom) and node.module == "argparse":
            out.append(node.lineno)
    return out


def test_only_the_command_line_prints_or_parses_arguments():
    bad = [f"{f.relative_to(SRC)}:{line}" for f, tree in _trees()
           if "cli" not in f.relative_to(SRC).parts[:1] for line in _prints_or_argparse(tree)]
    assert not bad, "print() or argparse outside cli/: " + ", ".join(bad)


def test_the_print_check_sees_a_print():
    assert _prints_or_argparse(ast.parse("import argparse\nprint(1)\nf.print(2)\n")) == [1, 2]


def test_the_command_line_is_at_most_15_percent_of_the_library():
    lines = {f: len(f.read_text(encoding="utf-8").splitlines()) for f in SRC.rglob("*.py")}
    cli = sum(n for f, n in lines.items() if f.relative_to(SRC).parts[0] == "cli")
    assert cli <= 0.15 * sum(lines.values()), f"cli/ has {cli} of {sum(lines.values())} lines"
