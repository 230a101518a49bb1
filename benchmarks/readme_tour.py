"""Time the README's five-minute tour, command by command (issue 22 item 6).

Reads the ```bash block under "## A five-minute tour of the CLI" in README.md, runs each command
in order in a fresh temporary folder (``$A`` is this checkout's ``.venv/bin/aheadcover``;
``A=…`` lines and comments are skipped), and prints the wall time of each and the total, so
that the README can state them. A command that fails stops the run with its exit status.
Usage: ``.venv/bin/python benchmarks/readme_tour.py [--json]``.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def tour_commands(readme: Path) -> list[str]:
    """The tour's commands, continuation lines joined, comments dropped."""
    text = readme.read_text()
    m = re.search(r"## A five-minute tour of the CLI\n+```bash\n(.*?)```", text, re.S)
    if m is None:
        raise SystemExit("README.md has no tour block")
    cmds: list[str] = []
    buf = ""
    for line in m.group(1).splitlines():
        line = re.sub(r"\s+#.*$", "", line).rstrip()
        if not line or line.startswith("#"):
            continue
        if line.endswith("\\"):
            buf += line[:-1] + " "
            continue
        cmd = (buf + line).strip()
        buf = ""
        if not cmd.startswith("A="):
            cmds.append(cmd)
    return cmds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="one JSON line per command")
    a = ap.parse_args()
    exe = str(ROOT / ".venv" / "bin" / "aheadcover")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for cmd in tour_commands(ROOT / "README.md"):
            line = cmd.replace("$A", shlex.quote(exe))
            t0 = time.perf_counter()
            done = subprocess.run(line, shell=True, cwd=tmp, capture_output=True, text=True,
                                  check=False)
            dt = time.perf_counter() - t0
            rows.append({"command": cmd, "seconds": round(dt, 1), "status": done.returncode})
            print(json.dumps(rows[-1]) if a.json else f"{dt:7.1f} s  {cmd}", flush=True)
            if done.returncode != 0:
                sys.stderr.write(done.stderr[-2000:])
                raise SystemExit(done.returncode)
    total = sum(float(r["seconds"]) for r in rows)
    print(json.dumps({"total_s": round(total, 1)}) if a.json else f"{total:7.1f} s  in all")


if __name__ == "__main__":
    main()
