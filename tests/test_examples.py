"""Every numbered example runs, from a clean folder, and prints what it promises."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("[0-9]*_*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip(), "an example must show its result"
    assert "Traceback" not in p.stderr


def test_examples_are_numbered_from_one():
    nums = [int(p.name.split("_")[0]) for p in EXAMPLES]
    assert nums == list(range(1, len(nums) + 1))
