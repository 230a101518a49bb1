"""The released artefacts work: the sdist and wheel build, the wheel installs into a clean
environment from the lock, and its CLI runs the demo there (issue 25)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import aheadcover

ROOT = Path(__file__).resolve().parents[1]
UV = ROOT / "scripts" / "uv"


def _run(*cmd: object, cwd: Path) -> str:
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "UV_PROJECT_ENVIRONMENT")}
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, f"{cmd}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def test_version_is_one_number_everywhere():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert meta["version"] == aheadcover.__version__
    assert f"## [{aheadcover.__version__}]" in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")


def test_cli_version(capsys):
    from aheadcover.cli import main

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"aheadcover {aheadcover.__version__}"


def test_wheel_installs_into_a_clean_environment_and_runs_the_demo(tmp_path):
    dist = tmp_path / "dist"
    # PyPA's `python -m build`: the sdist, then the wheel from the sdist (what a release
    # publishes); setuptools comes from the locked test environment, so nothing is downloaded
    src = tmp_path / "src"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    for f in filter(None, files):  # a clean copy of the tracked tree: no build/ or egg-info
        if (ROOT / f).is_file():
            (src / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, src / f)
    _run(sys.executable, "-m", "build", "--no-isolation", "--outdir", dist, src, cwd=tmp_path)
    (wheel,) = dist.glob("aheadcover-*.whl")
    (sdist,) = dist.glob("aheadcover-*.tar.gz")
    names = zipfile.ZipFile(wheel).namelist()
    assert "aheadcover/py.typed" in names and "aheadcover/cli/main.py" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not any(n.startswith(("tests/", "benchmarks/")) for n in names)
    with tarfile.open(sdist) as tar:
        members = {m.name.split("/", 1)[1] for m in tar.getmembers() if "/" in m.name}
    assert {"LICENSE", "README.md", "pyproject.toml"} <= members

    # a fresh environment with the runtime dependencies exactly as locked (no extras), from
    # uv's cache (filled by setup-venv), then the wheel alone
    env = tmp_path / "env"
    _run("env", f"UV_PROJECT_ENVIRONMENT={env}", UV, "sync", "--project", ROOT, "--frozen",
         "--offline", "--no-install-project", "--python", sys.executable, "--quiet",
         cwd=tmp_path)
    py = env / "bin" / "python"
    _run(UV, "pip", "install", "--quiet", "--offline", "--no-deps", "--python", py, wheel,
         cwd=tmp_path)
    _run(UV, "pip", "check", "--quiet", "--python", py, cwd=tmp_path)  # the wheel's ranges hold

    where = _run(py, "-c", "import aheadcover; print(aheadcover.__file__)", cwd=tmp_path)
    assert Path(where.strip()).is_relative_to(env)  # the installed copy, not the source tree
    cli = env / "bin" / "aheadcover"
    assert _run(cli, "--version", cwd=tmp_path).strip() == f"aheadcover {aheadcover.__version__}"
    assert "demo" in _run(cli, "--help", cwd=tmp_path)
    out = json.loads(_run(cli, "demo", "--out", tmp_path / "demo", "--cell", "8", "--json",
                          "--quiet", cwd=tmp_path))
    assert (tmp_path / "demo" / "summary.json").exists()
    assert out["runs"] and all(0.0 <= r["coverage_fraction"] <= 1.0 for r in out["runs"])
    assert out["min_speed"]
