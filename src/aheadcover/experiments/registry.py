"""Every experiment by name: the sweeps and the thesis's tables and figures.

The sweeps run with ``aheadcover sweep NAME``, the thesis's tables and figures with
``aheadcover reproduce NAME``.

Each experiment module declares its sweeps in a module-level ``SWEEPS`` tuple
(:class:`~aheadcover.experiments.sweeps.Sweep`) and its reproduce entries in ``ENTRIES``
(:class:`~aheadcover.experiments.entries.Entry`); :data:`MODULES` lists the modules with the
names they declare. A module is imported only when one of its experiments is used, so listing
the names (``aheadcover sweep --help``, ``aheadcover reproduce --help``) imports no chapter;
tests check that every module declares exactly the names listed here. Adding a chapter is a
new module with its ``SWEEPS``/``ENTRIES`` and one :class:`Module` line below; the runner and
the executors know no experiment.

The chapter-5 entries (``table-5.1``, ``fig-5.6`` … ``fig-5.11``) run a resumable sweep
(:mod:`aheadcover.experiments.chapter5`) and take the options
:data:`~aheadcover.experiments.entries.SWEEP_OPTIONS`.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from aheadcover.errors import check_choice
from aheadcover.experiments.entries import Entry
from aheadcover.experiments.sweeps import Sweep

__all__ = ["ENTRY_MODULES", "MODULES", "REGISTRY", "SWEEP_MODULES", "Entry", "Module",
           "entry_names", "get", "get_sweep", "list_sweeps", "register", "sweep_names",
           "unregister"]


@dataclass(frozen=True)
class Module:
    """An experiment module and the names of what it declares."""

    path: str
    sweeps: tuple[str, ...] = ()
    entries: tuple[str, ...] = ()


#: The experiment modules, in the order their names are listed.
MODULES = (
    Module("aheadcover.experiments.noop", sweeps=("noop",)),
    Module("aheadcover.experiments.chapter3", sweeps=("min-speed-random", "coverage-speed"),
           entries=("table-3.2", "fig-3.6", "fig-3.7", "fig-3.8", "bounds-3.4")),
    Module("aheadcover.experiments.chapter3_planners", entries=("table-3.1", "planners-3.2")),
    Module("aheadcover.experiments.chapter4",
           entries=("fig-4.1", "fig-4.2", "fig-4.4", "ch4-speeds", "ch4-example")),
    Module("aheadcover.experiments.chapter5", sweeps=("ch5-selective", "ch5-path-lengths"),
           entries=("table-5.1", "fig-5.6", "fig-5.7", "fig-5.8", "fig-5.9", "fig-5.10",
                    "fig-5.11")),
)

#: Every sweep of the package by name, and the module whose ``SWEEPS`` declares it.
SWEEP_MODULES: dict[str, str] = {name: m.path for m in MODULES for name in m.sweeps}
#: Every reproduce entry by name, and the module whose ``ENTRIES`` declares it.
ENTRY_MODULES: dict[str, str] = {name: m.path for m in MODULES for name in m.entries}


def _declared(module: str, attribute: str, name: str) -> Any:
    found = [x for x in getattr(importlib.import_module(module), attribute) if x.name == name]
    if len(found) != 1:  # pragma: no cover - the registry tests keep MODULES in step
        raise LookupError(f"{module}.{attribute} declares {name!r} {len(found)} times")
    return found[0]


# ---------------------------------------------------------------------- reproduce entries
class _Entries(Mapping[str, Entry]):
    """The reproduce entries by name.

    A chapter module is imported when one of its entries is looked up, not when the names are
    listed.
    """

    def __getitem__(self, name: str) -> Entry:
        if name not in ENTRY_MODULES:
            raise KeyError(name)
        entry: Entry = _declared(ENTRY_MODULES[name], "ENTRIES", name)
        return entry

    def __iter__(self) -> Iterator[str]:
        return iter(ENTRY_MODULES)

    def __len__(self) -> int:
        return len(ENTRY_MODULES)


#: The one registry of ``aheadcover reproduce``: name -> :class:`Entry`, built from the
#: modules' ``ENTRIES``.
REGISTRY: Mapping[str, Entry] = _Entries()


def entry_names() -> tuple[str, ...]:
    """The names of every reproduce entry, in :data:`MODULES` order."""
    return tuple(ENTRY_MODULES)


def get(name: str) -> Entry:
    """The reproduce entry ``name``; :class:`~aheadcover.errors.ParameterError` if there is none."""
    check_choice("experiment", name, entry_names())
    return REGISTRY[name]


# ---------------------------------------------------------------------- sweeps (issue 8)
#: Sweeps added at run time with :func:`register` (outside the package).
_REGISTERED: dict[str, Sweep] = {}


def sweep_names() -> tuple[str, ...]:
    """The names of every sweep: the package's, then those registered."""
    return (*SWEEP_MODULES, *(n for n in _REGISTERED if n not in SWEEP_MODULES))


def register(sweep: Sweep) -> Sweep:
    """Add a sweep of your own; returns it.

    Its trial must be a top-level function importable on every worker; it replaces a
    registered one of the same name.
    """
    _REGISTERED[sweep.name] = sweep
    return sweep


def unregister(name: str) -> None:
    """Remove a sweep added with :func:`register` (the package's cannot be removed)."""
    _REGISTERED.pop(name, None)


def get_sweep(name: str) -> Sweep:
    """The sweep ``name``; :class:`~aheadcover.errors.ParameterError` if there is none."""
    check_choice("sweep", name, sweep_names())
    if name in _REGISTERED:
        return _REGISTERED[name]
    sweep: Sweep = _declared(SWEEP_MODULES[name], "SWEEPS", name)
    return sweep


def list_sweeps() -> list[dict[str, Any]]:
    """Name, description and defaults of every sweep."""
    from aheadcover.io.jsonvalues import json_safe

    return [{"name": s.name, "description": s.description, "defaults": json_safe(s.defaults),
             "grid": json_safe(s.grid), "default_trials": s.default_trials,
             "time_limit_s": s.time_limit_s} for s in map(get_sweep, sweep_names())]
