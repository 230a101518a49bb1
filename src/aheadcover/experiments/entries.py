"""Reproduce entries: the thesis's tables and figures by name (``aheadcover reproduce NAME``).

This module holds the value type only. Each experiment module declares its entries as data, a
module-level ``ENTRIES`` tuple (as it declares its sweeps in ``SWEEPS``), and
:mod:`aheadcover.experiments.registry` names them::

    def _table_6_1(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
        return {"rows": table_6_1(out, cell_m=cell_m or 2.0, progress=progress)}

    ENTRIES = (Entry("table-6.1", "what it shows", _table_6_1, default_cell_m=2.0),)

An entry computes its rows and, given a folder, writes its figure/CSV there. Defaults are
sized to finish in about a minute; ``--cell 1`` and the full settings run on demand.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aheadcover.errors import ParameterError

__all__ = ["SWEEP_OPTIONS", "Entry", "rows_of"]

#: Options of the sweep-backed entries (keyword arguments of :meth:`Entry.call`;
#: ``--trials``, ``--time-limit``, ``--store``, ``--executor``, ``--workers``, ``--set``).
SWEEP_OPTIONS = ("trials", "time_limit_s", "store", "executor", "workers", "overrides")


@dataclass(frozen=True)
class Entry:
    """One reproducible table or figure.

    ``run(out, cell_m, progress, **options)`` computes it; ``options`` names the keyword
    options it takes beyond those three (see :data:`SWEEP_OPTIONS`).
    """

    name: str
    description: str
    run: Callable[..., Any]
    default_cell_m: float | None
    options: tuple[str, ...] = ()

    def call(self, out: Path | None, cell_m: float | None, progress: Any,
             **options: Any) -> Any:
        """Run with the options that are set (None = not given).

        An option the entry does not take raises :class:`ParameterError`.
        """
        given = {k: v for k, v in options.items() if v is not None}
        bad = sorted(set(given) - set(self.options))
        if bad:
            flags = ", ".join("--" + k.removesuffix("_s").replace("_", "-") for k in bad)
            raise ParameterError(f"{self.name} does not take {flags}")
        return self.run(out, cell_m, progress, **given)


def rows_of(fn: Callable[..., Any], fallback_cell_m: float) -> Callable[..., dict[str, Any]]:
    """An entry's ``run`` for a function ``fn(out, cell_m=…, progress=…) -> rows``.

    The ``run`` returns ``{"rows": rows}``, with the cell ``fallback_cell_m`` when none is given.
    """
    def run(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
        return {"rows": fn(out, cell_m=cell_m or fallback_cell_m, progress=progress)}

    return run
