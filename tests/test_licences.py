"""docs/licences.md lists every locked package with its licence, and the runtime install is
free of GPL and proprietary terms (issue 25)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _lock() -> list[dict]:
    return tomllib.loads((ROOT / "uv.lock").read_text(encoding="utf-8"))["package"]


def _doc_sections() -> dict[str, dict[tuple[str, str], str]]:
    sections: dict[str, dict[tuple[str, str], str]] = {}
    current = None
    for line in (ROOT / "docs" / "licences.md").read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            m = re.match(r"## (?:extra `(\w+)`|(runtime))", line)
            assert m, line
            current = m.group(1) or m.group(2)
            sections[current] = {}
        elif line.startswith("| ") and not line.startswith("| package") and current:
            name, version, licence = (c.strip() for c in line.strip("|").split("|"))
            sections[current][(name, version)] = licence
    return sections


def _runtime_closure(packages: list[dict]) -> set[tuple[str, str]]:
    """Every (name, version) the lock can install for ``aheadcover`` without extras."""
    index: dict[str, list[dict]] = {}
    for p in packages:
        index.setdefault(p["name"], []).append(p)
    root = index["aheadcover"][0]
    out: set[tuple[str, str]] = set()
    stack = [(d, tuple(d.get("extra", ()))) for d in root["dependencies"]]
    while stack:
        dep, extras = stack.pop()
        for p in index[dep["name"]]:
            if "version" in dep and p["version"] != dep["version"]:
                continue
            key = (p["name"], p["version"])
            if key in out and not extras:
                continue
            out.add(key)
            stack += [(d, tuple(d.get("extra", ()))) for d in p.get("dependencies", [])]
            for e in extras:
                stack += [(d, tuple(d.get("extra", ())))
                          for d in p.get("optional-dependencies", {}).get(e, [])]
    return out


def test_every_locked_package_is_listed_with_a_licence():
    locked = {(p["name"], p["version"]) for p in _lock() if p["name"] != "aheadcover"}
    sections = _doc_sections()
    listed = {key for rows in sections.values() for key in rows}
    assert listed == locked, (f"missing: {sorted(locked - listed)}; "
                              f"not in uv.lock: {sorted(listed - locked)}; run scripts/licences")
    assert all(lic for rows in sections.values() for lic in rows.values())


def test_the_runtime_section_is_the_runtime_install():
    runtime = _runtime_closure(_lock())
    assert set(_doc_sections()["runtime"]) == runtime


def test_the_runtime_install_has_no_gpl_or_proprietary_package():
    for (name, version), licence in _doc_sections()["runtime"].items():
        words = licence.replace("LGPL", "").upper()
        assert "GPL" not in words and "PROPRIETARY" not in words, (name, version, licence)


def test_the_project_is_mit_and_ships_its_licence():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert meta["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
