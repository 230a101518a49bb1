"""What the project's texts say about themselves holds: they refer to files that exist, name no
development machine's folders, and state the look-ahead window of every chapter-3 speed."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tracked(*patterns: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z", *patterns], cwd=ROOT, capture_output=True,
                         check=True).stdout.decode().split("\0")
    return [ROOT / f for f in out if f and (ROOT / f).is_file()]


def test_code_and_readme_refer_only_to_docs_that_exist():
    missing = []
    for path in _tracked("src/*.py", "tests/*.py", "benchmarks/*.py", "README.md", "BENCHMARKS.md"):
        for ref in re.findall(r"\bdocs/[\w./-]+?\.md\b", path.read_text(encoding="utf-8")):
            if not (ROOT / ref).exists():
                missing.append(f"{path.relative_to(ROOT)}: {ref}")
    assert not missing, "\n".join(missing)


def test_no_tracked_text_names_a_development_machine_folder():
    """Files are named by their path in the repository (issue 18 item 6)."""
    pattern = re.compile(r"(?<![\w.])(/work/|/home/|/root/|\.\./shared/|shared/data/)")
    bad = []
    for path in _tracked("*.md", "*.py", "*.json", "*.toml", "*.txt", "*.cfg", "*.sh"):
        if path.name == "uv.lock":
            continue
        for k, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(),
                                 start=1):
            if pattern.search(line) and "no-machine-path-check" not in line:
                bad.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()[:100]}")
    assert not bad, "\n".join(bad)


#: The line every file with chapter-3 speed tables states near its top (issue 18 item 2).
WINDOW_CONVENTION = "Chapter-3 speeds in this file use the look-ahead 2f"
_CH3_TABLE_ROW = re.compile(r"^\|.*\b(r200|r400|r600|r800|r1000|straight)\b.*\|", re.M)


@pytest.mark.parametrize("name", ["README.md", "BENCHMARKS.md", "docs/thesis-notes.md",
                                  "docs/planners.md", "docs/guide-known-route.md"])
def test_every_file_with_chapter_3_speeds_states_their_window(name):
    text = (ROOT / name).read_text(encoding="utf-8")
    if not _CH3_TABLE_ROW.search(text) and "m/s" not in text:
        pytest.skip(f"{name} reports no chapter-3 speed")
    head = "\n".join(text.splitlines()[:25])
    assert WINDOW_CONVENTION in head, f"{name}: state the window near the top"


def test_the_window_check_sees_a_chapter_3_table():
    assert _CH3_TABLE_ROW.search("| r200 | 29 | 31.48 |")
    assert not _CH3_TABLE_ROW.search("| pr01 | 308 |")
