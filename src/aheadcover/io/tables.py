"""Rows of results (lists of flat dicts) as CSV files, written atomically."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.jsonvalues import json_safe


def _cell(v: Any) -> Any:
    """A list or dict cell as compact standard JSON with sorted keys (readable back).

    Other cells are written as they are. The JSON is :func:`json_safe`'s: numpy numbers as
    numbers, NaN and ±inf as ``null``.
    """
    if isinstance(v, list | tuple | dict):
        return json.dumps(json_safe(v), sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                          allow_nan=False)
    return v


def write_rows_csv(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``rows`` as CSV with a header row of every key (first-seen order).

    List and dict cells are written as JSON.
    """
    fields: list[str] = []
    for r in rows:  # keep first-seen order of every key
        fields += [k for k in r if k not in fields]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    w.writerows([{k: _cell(v) for k, v in r.items()} for r in rows])
    write_text_atomic(path, buf.getvalue())
