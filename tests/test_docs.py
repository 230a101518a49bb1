"""What the project's texts say about themselves holds: they refer to files that exist, name no
development machine's folders, and state the look-ahead window of every chapter-3 speed."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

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


_FOLDERS = r"(/work/|/home/|/root/|/tmp/|\.\./shared/|shared/data/)"  # no-machine-path-check
MACHINE_FOLDER = re.compile(r"(?<![\w.])" + _FOLDERS)


def test_the_machine_folder_check_can_fail():
    assert MACHINE_FOLDER.search("solve /" + "work/main/benchmarks/optw/data/pr01.txt")
    assert MACHINE_FOLDER.search("solve pr01.txt > /" + "tmp/out.json")
    assert not MACHINE_FOLDER.search("solve benchmarks/optw/data/pr01.txt > out.json")


def test_no_tracked_text_names_a_development_machine_folder():
    """Files are named by their path in the repository (issue 18 item 6)."""
    pattern = MACHINE_FOLDER
    bad = []
    for path in _tracked("*.md", "*.py", "*.json", "*.toml", "*.txt", "*.cfg", "*.sh"):
        if path.name == "uv.lock":
            continue
        for k, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(),
                                 start=1):
            if pattern.search(line) and "no-machine-path-check" not in line:
                bad.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()[:100]}")
    assert not bad, "\n".join(bad)


#: The line every file that reports chapter-3 speeds states near its top (issue 18 item 2).
WINDOW_CONVENTION = "Chapter-3 speeds in this file use the look-ahead 2f"
#: A chapter-3 speed: a Table 3.2 route and a speed in m/s on one line (table rows included).
_CH3_SPEED = re.compile(r"\b(r200|r400|r600|r800|r1000)\b.*\bm/s\b|\bm/s\b.*\b(r200|r400|r1000)\b"
                        r"|^\|\s*(straight|r200|r400|r600|r800|r1000)\s*\|\s*\d", re.M)


def test_every_file_with_chapter_3_speeds_states_their_window():
    files = [p for p in _tracked("*.md") if _CH3_SPEED.search(p.read_text(encoding="utf-8"))]
    assert {p.name for p in files} >= {"BENCHMARKS.md", "thesis-notes.md", "planners.md"}
    missing = [str(p.relative_to(ROOT)) for p in files
               if WINDOW_CONVENTION not in "\n".join(p.read_text(encoding="utf-8").splitlines()[:25])]
    assert not missing, f"state the window near the top of: {missing}"


def test_the_window_check_sees_a_chapter_3_speed():
    assert _CH3_SPEED.search("| r200 | 29 | 31.48 |")
    assert _CH3_SPEED.search("Conformal needs 31.5 m/s on r200")
    assert not _CH3_SPEED.search("| pr01 | 308 |")
