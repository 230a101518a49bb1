"""The lock file is the install: it matches pyproject.toml, and .ci/run refuses a stale one in
one line before installing anything (issue 25)."""

from __future__ import annotations

import os
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _pinned_uv() -> str:
    """The path of the pinned uv (scripts/uv installs it the first time)."""
    out = subprocess.run([str(ROOT / "scripts" / "uv"), "python", "find", "--help"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for cand in (os.environ.get("UV"), str(ROOT / ".uv" / "bin" / "uv"), shutil.which("uv")):
        if cand and Path(cand).exists():
            return cand
    pytest.fail("scripts/uv ran but no uv binary was found")


def _copy_project(dst: Path) -> Path:
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)
    return dst


def test_the_lock_matches_pyproject():
    proc = subprocess.run([str(ROOT / "scripts" / "uv"), "lock", "--check", "--offline"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


PLATFORMS = {  # marker values, and the wheel platform tags that install there
    "linux-x86_64": ({"sys_platform": "linux", "platform_machine": "x86_64",
                      "platform_system": "Linux"}, ("manylinux", "x86_64")),
    "linux-aarch64": ({"sys_platform": "linux", "platform_machine": "aarch64",
                       "platform_system": "Linux"}, ("manylinux", "aarch64")),
    "macos-arm64": ({"sys_platform": "darwin", "platform_machine": "arm64",
                     "platform_system": "Darwin"}, ("macosx", "arm64")),
}


def _wheel_fits(filename: str, minor: int, plat: tuple[str, str]) -> bool:
    py, abi, tag = filename[:-4].split("-")[-3:]
    pys = py.split(".")
    ok_py = ("py3" in pys or f"cp3{minor}" in pys
             or (abi == "abi3" and any(p.startswith("cp3") and int(p[3:]) <= minor for p in pys)))
    ok_plat = tag == "any" or any(
        t.startswith(plat[0]) and (plat[1] in t or "universal2" in t) for t in tag.split("."))
    return ok_py and ok_plat


@pytest.mark.parametrize("minor", [11, 12, 13])
@pytest.mark.parametrize("platform", sorted(PLATFORMS))
def test_the_runtime_lock_installs_from_wheels_everywhere_it_promises(minor, platform):
    """Python 3.11-3.13 on Linux x86-64/aarch64 and macOS: every package the runtime install
    resolves to there has a wheel for it (nothing is built from source on a user's machine)."""
    from packaging.markers import Marker

    env, plat = PLATFORMS[platform]
    env = {**env, "python_version": f"3.{minor}", "python_full_version": f"3.{minor}.0",
           "implementation_name": "cpython", "platform_python_implementation": "CPython",
           "os_name": "posix", "extra": ""}
    lock = tomllib.loads((ROOT / "uv.lock").read_text(encoding="utf-8"))["package"]
    index: dict[str, list[dict]] = {}
    for p in lock:
        index.setdefault(p["name"], []).append(p)
    seen: set[tuple[str, str]] = set()
    stack = list(index["aheadcover"][0]["dependencies"])
    missing = []
    while stack:
        dep = stack.pop()
        if "marker" in dep and not Marker(dep["marker"]).evaluate(env):
            continue
        for p in index[dep["name"]]:
            if "version" in dep and p["version"] != dep["version"]:
                continue
            key = (p["name"], p["version"])
            if key in seen and not dep.get("extra"):
                continue
            seen.add(key)
            if not any(_wheel_fits(w["url"].rsplit("/", 1)[1], minor, plat)
                       for w in p.get("wheels", [])):
                missing.append(key)
            stack += p.get("dependencies", [])
            for e in dep.get("extra", []):
                stack += p.get("optional-dependencies", {}).get(e, [])
    assert len(seen) > 40  # numpy, scipy, shapely, ortools, ompl, dask … all resolved
    assert not missing, f"no wheel for Python 3.{minor} on {platform}: {sorted(missing)}"


EXPECTED = {
    "a new dependency": "(requests >=2 is new)",
    "a changed range": "(shapely >=2.0 -> >=2.1.5)",
    "a range edited in the lock": "(shapely >=1.8 -> >=2.0)",
    "a version edited in the lock": "uv.lock is stale or damaged (uv: ",
}


@pytest.mark.parametrize("change", sorted(EXPECTED))
def test_ci_run_stops_in_one_line_on_a_stale_lock(tmp_path, change):
    uv = _pinned_uv()
    proj = _copy_project(tmp_path / "proj")
    name, old, new = {
        "a new dependency": ("pyproject.toml", '    "numpy>=2.0",\n',
                             '    "numpy>=2.0",\n    "requests>=2",\n'),
        "a changed range": ("pyproject.toml", '"shapely>=2.0"', '"shapely>=2.1.5"'),
        "a range edited in the lock": ("uv.lock", '{ name = "shapely", specifier = ">=2.0" }',
                                       '{ name = "shapely", specifier = ">=1.8" }'),
        "a version edited in the lock": ("uv.lock", 'name = "shapely"\nversion = "',
                                         'name = "shapely"\nversion = "0.'),
    }[change]
    path = proj / name
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, (name, old)
    path.write_text(text.replace(old, new), encoding="utf-8")
    env = {**os.environ, "UV": uv}
    proc = subprocess.run([str(proj / ".ci" / "run")], cwd=proj, capture_output=True,
                          text=True, timeout=120, env=env)
    assert proc.returncode == 1
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "scripts/uv lock" in lines[0]
    assert EXPECTED[change] in lines[0]
    assert not (proj / ".venv").exists()  # nothing was installed


def test_setup_venv_refuses_a_python_the_lock_does_not_cover(tmp_path):
    fake = tmp_path / "python3"
    fake.write_text("#!/bin/sh\nexit 1\n")
    fake.chmod(0o755)
    proc = subprocess.run([str(ROOT / "scripts" / "setup-venv")], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, env={**os.environ, "PYTHON": str(fake)})
    assert proc.returncode == 2
    assert "lock covers Python 3.11-3.13" in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_lock_versions_prints_the_changes_for_this_interpreter(tmp_path):
    """scripts/lock-versions (used by check-latest and update-lock): markers are evaluated for
    the interpreter, so a package locked at two versions (one per Python) compares right."""
    import sys

    old = tmp_path / "old.txt"
    new = tmp_path / "new.txt"
    old.write_text("numpy==2.4.6 ; python_full_version < '3.12'\n"
                   "numpy==2.5.5 ; python_full_version >= '3.12'\n"
                   "shapely==2.2.0\n    # via aheadcover\nold-only==1.0\n")
    new.write_text("numpy==2.4.7\nShapely==2.2.0\nnew_only==0.3\n")
    proc = subprocess.run([str(ROOT / "scripts" / "lock-versions"), str(old), str(new)],
                          capture_output=True, text=True, timeout=60,
                          env={**os.environ, "LOCK_PY": sys.executable})
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: line.split()[1:] for line in proc.stdout.splitlines()}
    locked_numpy = "2.4.6" if sys.version_info < (3, 12) else "2.5.5"
    assert rows["numpy"] == [locked_numpy, "->", "2.4.7"]
    assert rows["old-only"] == ["1.0", "->", "-"]
    assert rows["new-only"] == ["-", "->", "0.3"]
    assert "shapely" not in rows  # same version, other spelling
    same = subprocess.run([str(ROOT / "scripts" / "lock-versions"), str(new), str(new)],
                          capture_output=True, text=True, timeout=60,
                          env={**os.environ, "LOCK_PY": sys.executable})
    assert same.stdout.strip() == "no version changes"
