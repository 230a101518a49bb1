"""Rows of results (lists of flat dicts) as CSV files, written atomically."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from aheadcover.io.atomic import write_text_atomic


def write_rows_csv(path: str | Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write ``rows`` (same keys in each) as CSV with a header row."""
    fields: list[str] = []
    for r in rows:  # keep first-seen order of every key
        fields += [k for k in r if k not in fields]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(path, buf.getvalue())
