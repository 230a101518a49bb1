"""The thesis's tables and figures by name, for ``aheadcover reproduce NAME``.

An entry computes its rows and, given a folder, writes its figure/CSV there. Defaults are
sized to finish in about a minute; ``--cell 1`` and the full settings run on demand.

It also names every sweep (``aheadcover sweep NAME``): :data:`SWEEP_MODULES` maps each to the
module whose ``SWEEPS`` declares it; :func:`get_sweep` loads it.

The chapter-5 entries (``table-5.1``, ``fig-5.6`` … ``fig-5.11``) run a resumable sweep
(:mod:`aheadcover.experiments.chapter5`) and take the options ``trials``,
``time_limit_s``, ``store``, ``executor``, ``workers`` and ``overrides``
(``--trials``, ``--time-limit``, ``--store``, ``--executor``, ``--workers``, ``--set``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aheadcover.errors import ParameterError, check_choice
from aheadcover.experiments.sweeps import Sweep

#: Options of the sweep-backed entries (keyword arguments of :meth:`Entry.call`).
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
        """Run with the options that are set (None = not given); an option the entry does
        not take raises :class:`ParameterError`."""
        given = {k: v for k, v in options.items() if v is not None}
        bad = sorted(set(given) - set(self.options))
        if bad:
            flags = ", ".join("--" + k.removesuffix("_s").replace("_", "-") for k in bad)
            raise ParameterError(f"{self.name} does not take {flags}")
        return self.run(out, cell_m, progress, **given)


def _table_3_2(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
    from aheadcover.experiments.chapter3 import monotone_trend, table_3_2

    rows = table_3_2(out, cell_m=cell_m or 2.0, progress=progress)
    return {"rows": rows, "tighter_curves_need_more_speed": monotone_trend(rows),
            "window": "min_uav_speed_mps: route known 2f beyond the deadline (lookahead_m, the "
                      "default); min_uav_speed_literal_window_mps: the thesis's literal f"}


def _fig(fn_name: str) -> Callable[..., dict[str, Any]]:
    def run(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
        from aheadcover.experiments import chapter3

        fn = getattr(chapter3, fn_name)
        return {"rows": fn(out, cell_m=cell_m or 2.0, progress=progress)}

    return run


def _planners(fn_name: str) -> Callable[..., dict[str, Any]]:
    def run(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
        from aheadcover.experiments import chapter3_planners

        fn = getattr(chapter3_planners, fn_name)
        return {"rows": fn(out, cell_m=cell_m or 2.0, progress=progress)}

    return run


def _fig_4(which: str) -> Callable[..., dict[str, Any]]:
    def run(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
        from aheadcover.plotting import predictive

        if out is None:
            raise ValueError("unreachable")  # the CLI always gives a folder for figures
        out.mkdir(parents=True, exist_ok=True)
        path = out / f"{which}.png"
        if which == "fig-4.1":
            predictive.plot_shifted_deadlines(path=path)
        else:
            predictive.plot_sampled_deadlines(path=path)
        return {"rows": [], "figure": str(path)}

    return run


def _fig_4_4(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
    from aheadcover.experiments import chapter4

    return {"rows": chapter4.fig_4_4(out, cell_m=cell_m or 10.0, progress=progress)}


def _ch4_speeds(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
    from aheadcover.experiments import chapter4

    return {"rows": chapter4.arc_speed_table(out, cell_m=cell_m or 10.0, progress=progress)}


def _ch4_example(out: Path | None, cell_m: float | None, progress: Any) -> dict[str, Any]:
    from aheadcover.theory.predictive import worked_example_ratio, worked_example_rho

    rows = []
    for f in (50.0, 100.0, 150.0):
        for rho in (10.0, 20.0, 50.0, None):
            rows.append({"footprint_m": f, "rho_m": rho,
                         "ratio_corrected": worked_example_ratio(f, rho),
                         "ratio_printed": worked_example_ratio(f, rho, reading="printed")})
    return {"rows": rows, "rho_reproducing_60_at_f100_m": worked_example_rho(100.0),
            "note": "d_map = 500 m, w = 200 m; the thesis states ≈ 60·v_gv without f or rho"}


def _ch5(name: str) -> Callable[..., dict[str, Any]]:
    def run(out: Path | None, cell_m: float | None, progress: Any, **options: Any
            ) -> dict[str, Any]:
        from aheadcover.experiments.chapter5 import run_entry

        return run_entry(name, out, cell_m, progress, **options)

    return run


REGISTRY: dict[str, Entry] = {e.name: e for e in (
    Entry("table-3.2", "minimum UAV speed per route type (Conformal; window 2f, and the "
                       "thesis's literal f)", _table_3_2, 2.0),
    Entry("fig-3.6", "coverage against UAV speed, 15–40 m/s, per route type", _fig("fig_3_6"), 2.0),
    Entry("fig-3.7", "coverage maps at increasing speed", _fig("fig_3_7"), 2.0),
    Entry("fig-3.8", "coverage maps at 25 m/s as the radius grows", _fig("fig_3_8"), 2.0),
    Entry("bounds-3.4", "closed forms (3.3), (3.7), (3.9) beside Conformal on their routes",
          _fig("bounds_3_4"), 4.0),
    Entry("table-3.1", "Conformal vs the trimmed and refined planners on r200, 20-30 m/s",
          _planners("table_3_1"), 2.0),
    Entry("planners-3.2", "minimum speed per route type: Conformal vs trimmed vs refined vs w/f·v_gv",
          _planners("planner_comparison"), 2.0),
    Entry("fig-4.1", "possible deadlines shifted by t_mov = 0.01, 0.1, 1, 10 s", _fig_4("fig-4.1"),
          None),
    Entry("fig-4.2", "deadlines of 5000 random vehicle paths with the bound arcs",
          _fig_4("fig-4.2"), None),
    Entry("fig-4.4", "unknown route: naive lawn mower vs the arc policy at two speeds", _fig_4_4,
          10.0),
    Entry("ch4-speeds", "smallest complete arc-policy speed per test route vs the bounds",
          _ch4_speeds, 10.0),
    Entry("ch4-example", "the worked example of ch. 4.3 (≈ 60·v_gv) under both readings",
          _ch4_example, None),
    Entry("table-5.1", "max subgraph variables and solve time per method vs vertices, beside "
          "the thesis", _ch5("table-5.1"), 5.0, SWEEP_OPTIONS),
    Entry("fig-5.6", "UAV distance: Conformal full corridor / hidden regions only",
          _ch5("fig-5.6"), 5.0, SWEEP_OPTIONS),
    Entry("fig-5.7", "MILP solution time per method vs vertices", _ch5("fig-5.7"), 5.0,
          SWEEP_OPTIONS),
    Entry("fig-5.8", "simulated covered cells per method vs vertices, simulated/reward",
          _ch5("fig-5.8"), 5.0, SWEEP_OPTIONS),
    Entry("fig-5.9", "MILP reward per method vs vertices (and Prop. 5.4.2/5.4.3 checks)",
          _ch5("fig-5.9"), 5.0, SWEEP_OPTIONS),
    Entry("fig-5.10", "max variables in a subgraph per method vs vertices", _ch5("fig-5.10"),
          5.0, SWEEP_OPTIONS),
    Entry("fig-5.11", "UAV path distance at V_uav = 20 m/s, t_total = 120 s (small default "
          "limit)", _ch5("fig-5.11"), 5.0, SWEEP_OPTIONS),
)}


def get(name: str) -> Entry:
    check_choice("experiment", name, tuple(REGISTRY))
    return REGISTRY[name]


# ---------------------------------------------------------------------- sweeps (issue 8)
#: Every sweep of the package by name, and the module whose ``SWEEPS`` declares it. The
#: module is imported only when its sweep is used, so listing the names (``aheadcover sweep
#: --help``) imports no chapter; tests check that every module declares exactly these names.
SWEEP_MODULES: dict[str, str] = {
    "noop": "aheadcover.experiments.noop",
    "min-speed-random": "aheadcover.experiments.chapter3",
    "coverage-speed": "aheadcover.experiments.chapter3",
    "ch5-selective": "aheadcover.experiments.chapter5",
    "ch5-path-lengths": "aheadcover.experiments.chapter5",
}

#: Sweeps added at run time with :func:`register` (outside the package).
_REGISTERED: dict[str, Sweep] = {}


def sweep_names() -> tuple[str, ...]:
    """The names of every sweep: the package's, then those registered."""
    return (*SWEEP_MODULES, *(n for n in _REGISTERED if n not in SWEEP_MODULES))


def register(sweep: Sweep) -> Sweep:
    """Add a sweep of your own (its trial a top-level function importable on every worker);
    it replaces a registered one of the same name. Returns it."""
    _REGISTERED[sweep.name] = sweep
    return sweep


def unregister(name: str) -> None:
    """Remove a sweep added with :func:`register` (the package's cannot be removed)."""
    _REGISTERED.pop(name, None)


def get_sweep(name: str) -> Sweep:
    """The sweep ``name``; :class:`ParameterError` if there is none."""
    check_choice("sweep", name, sweep_names())
    if name in _REGISTERED:
        return _REGISTERED[name]
    module = importlib.import_module(SWEEP_MODULES[name])
    found: Sweep = next(s for s in module.SWEEPS if s.name == name)
    return found


def list_sweeps() -> list[dict[str, Any]]:
    """Name, description and defaults of every sweep."""
    from aheadcover.io.jsonvalues import json_safe

    return [{"name": s.name, "description": s.description, "defaults": json_safe(s.defaults),
             "grid": json_safe(s.grid), "default_trials": s.default_trials,
             "time_limit_s": s.time_limit_s} for s in map(get_sweep, sweep_names())]
