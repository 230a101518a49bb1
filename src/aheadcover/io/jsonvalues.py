"""Plain JSON values from what the library computes: the one sanitiser of the package.

Store rows, graph parameters and the command line's ``--json`` all go through it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from aheadcover.errors import ParameterError

__all__ = ["json_safe"]


def json_safe(value: Any) -> Any:
    """Return ``value`` as plain JSON types.

    numpy scalars and arrays become Python numbers and lists, tuples become lists, paths
    become strings, and non-finite floats (NaN, ±inf) become ``None`` so the JSON is
    standard. Mapping keys must be strings.

    Raises
    ------
    ParameterError
        If a value has no JSON form.
    """
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ParameterError(f"JSON object keys must be strings, got {k!r}")
            out[k] = json_safe(v)
        return out
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    item = getattr(value, "item", None)  # numpy scalar
    if callable(item) and getattr(value, "shape", None) == ():
        return json_safe(item())
    tolist = getattr(value, "tolist", None)  # numpy array
    if callable(tolist):
        return json_safe(tolist())
    raise ParameterError(f"value of type {type(value).__name__} has no JSON form: {value!r}")
