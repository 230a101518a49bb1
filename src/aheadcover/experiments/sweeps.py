"""Sweeps: experiments that expand into independent trials (issue 8).

A :class:`Sweep` names a *trial function* ``trial(params, seed) -> dict`` (pure: the
same parameters and seed give the same row), its default parameters, an optional grid
of parameter axes, which trials depend on the seed, and a *reduce* function that turns
the finished rows into tables and figures. :mod:`aheadcover.experiments.runner` runs the
trials on local processes or a Dask cluster and keeps them in a
:mod:`~aheadcover.experiments.store`.

Adding a sweep is a module-level trial function and one :func:`register` call::

    def _my_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
        return {"value": solve(make_instance(seed, p["n"]), time_limit_s=p["solver_time_limit_s"])}

    register(Sweep("my-sweep", "what it measures", _my_trial,
                   defaults={"n": 50, "solver_time_limit_s": 10.0},
                   grid={"method": ["exact", "heuristic"]},
                   solver_time_limit_key="solver_time_limit_s", default_trials=20))

The trial function must be importable by name on every worker (a top-level function of
an installed module), take only JSON values, and return a JSON-able dict.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aheadcover.errors import ParameterError, check_choice
from aheadcover.experiments.store import canonical_json, json_safe, param_hash

TrialFn = Callable[[Mapping[str, Any], int], Mapping[str, Any]]
ReduceFn = Callable[[Sequence[Mapping[str, Any]], Path | None], dict[str, Any]]


@dataclass(frozen=True)
class Trial:
    """One trial of a sweep: its parameters (without the seed), seed and key."""

    experiment: str
    params: dict[str, Any]
    seed: int
    param_hash: str

    @property
    def key(self) -> tuple[str, int]:
        return (self.param_hash, self.seed)


@dataclass(frozen=True)
class Sweep:
    """A registry entry of :func:`aheadcover.experiments.runner.run_sweep`.

    Parameters
    ----------
    name : str
        Registry name (``aheadcover sweep NAME``).
    description : str
        One line for listings.
    trial : callable
        ``trial(params, seed) -> dict``, a top-level function importable on workers.
    defaults : mapping
        Fixed parameters; every trial gets them. Overrides are coerced to the type of
        the default (an ``int`` given for a ``float`` default becomes a float), so the
        parameter hash does not depend on how a number was typed.
    grid : mapping of sequences
        Axes whose Cartesian product (in the order given) makes the trials' parameter
        points; an override of an axis replaces its values.
    seeded : bool or callable
        Whether a parameter point's trials vary with the seed (``trials`` seeds
        ``first_seed … first_seed + trials - 1``); if false (or ``seeded(params)`` is
        false) the point has one trial, with seed ``first_seed`` (0 by default).
    default_trials : int
        Seeds per seeded point when ``--trials`` is not given.
    reduce : callable, optional
        ``reduce(rows, out) -> dict`` over the finished rows (each ``{**params, "seed":
        seed, **result}``, in trial order); writes figures/CSV to ``out`` if given.
    time_limit_s : float, optional
        Default wall-clock limit of one trial [s].
    solver_time_limit_key : str, optional
        Name of the parameter holding the solver's own time limit; the runner's
        ``solver_time_limit_s`` overrides it and the store reports it per row.
    version : int
        Bump when the trial's meaning changes; recorded in each row's code version.
    """

    name: str
    description: str
    trial: TrialFn
    defaults: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    seeded: bool | Callable[[Mapping[str, Any]], bool] = True
    default_trials: int = 1
    reduce: ReduceFn | None = None
    time_limit_s: float | None = None
    solver_time_limit_key: str | None = None
    version: int = 1

    @property
    def trial_ref(self) -> str:
        """``module:qualname`` of the trial function, as workers import it."""
        return f"{self.trial.__module__}:{self.trial.__qualname__}"

    def parameters(self, overrides: Mapping[str, Any] | None = None
                   ) -> tuple[dict[str, Any], dict[str, list[Any]]]:
        """The fixed parameters and grid axes after ``overrides``, type-checked."""
        fixed = dict(self.defaults)
        axes = {k: list(v) for k, v in self.grid.items()}
        for k, v in (overrides or {}).items():
            if k in axes:
                values = list(v) if isinstance(v, list | tuple) else [v]
                if not values:
                    raise ParameterError(f"{self.name}: grid axis {k!r} needs at least one value")
                proto = self.grid[k][0] if self.grid[k] else None
                axes[k] = [_coerce(self.name, k, x, proto) for x in values]
            elif k in fixed:
                fixed[k] = _coerce(self.name, k, v, self.defaults[k])
            else:
                known = ", ".join(sorted([*fixed, *axes]))
                raise ParameterError(f"{self.name} has no parameter {k!r} (it has: {known})")
        return fixed, axes

    def expand(self, trials: int | None = None, overrides: Mapping[str, Any] | None = None,
               first_seed: int = 0) -> list[Trial]:
        """The sweep's trials in a fixed order: grid points in product order, then seeds.

        Parameters
        ----------
        trials : int, optional
            Seeds per seeded parameter point (default :attr:`default_trials`).
        overrides : mapping, optional
            New values of defaults or grid axes.
        first_seed : int
            Seeds are ``first_seed … first_seed + trials - 1``.
        """
        n = self.default_trials if trials is None else int(trials)
        if n < 1:
            raise ParameterError(f"number of trials must be >= 1, got {trials!r}")
        fixed, axes = self.parameters(overrides)
        out: list[Trial] = []
        names = list(axes)
        for point in itertools.product(*(axes[k] for k in names)):
            params = json_safe({**fixed, **dict(zip(names, point, strict=True))})
            seeded = self.seeded(params) if callable(self.seeded) else self.seeded
            h = param_hash(params)
            for seed in range(first_seed, first_seed + n) if seeded else (first_seed,):
                out.append(Trial(self.name, params, int(seed), h))
        return out


def _coerce(sweep: str, key: str, value: Any, proto: Any) -> Any:
    """Coerce an override to the type of its default ``proto``."""
    if value is None:
        return value
    if proto is None:  # optional numbers: an int means the float, so the hash is stable
        return float(value) if isinstance(value, int) and not isinstance(value, bool) else value
    try:
        if isinstance(proto, bool):
            if isinstance(value, str):
                if value.lower() in ("1", "true", "yes"):
                    return True
                if value.lower() in ("0", "false", "no"):
                    return False
                raise ValueError(value)
            return bool(value)
        if isinstance(proto, int):
            f = float(value)
            if not f.is_integer():
                raise ValueError(value)
            return int(f)
        if isinstance(proto, float):
            f = float(value)
            if not math.isfinite(f):
                raise ValueError(value)
            return f
        if isinstance(proto, str):
            return str(value)
        if isinstance(proto, list):
            return list(value) if isinstance(value, list | tuple) else [value]
    except (TypeError, ValueError):
        raise ParameterError(f"{sweep}: {key} must be of type {type(proto).__name__}, "
                             f"got {value!r}") from None
    return value


SWEEPS: dict[str, Sweep] = {}


def register(sweep: Sweep) -> Sweep:
    """Add ``sweep`` to :data:`SWEEPS` (replacing one of the same name); returns it."""
    SWEEPS[sweep.name] = sweep
    return sweep


def get_sweep(name: str) -> Sweep:
    """The registered sweep ``name``; :class:`ParameterError` if there is none."""
    check_choice("sweep", name, tuple(SWEEPS))
    return SWEEPS[name]


def list_sweeps() -> list[dict[str, Any]]:
    """Name, description and defaults of every registered sweep."""
    return [{"name": s.name, "description": s.description, "defaults": json_safe(s.defaults),
             "grid": json_safe(s.grid), "default_trials": s.default_trials,
             "time_limit_s": s.time_limit_s} for s in SWEEPS.values()]


# ---------------------------------------------------------------------- noop
def _noop_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Return the seed and a hash of (params, seed); optional work and injected faults.

    ``work_s`` sleeps in short steps (as an anytime solver would work), capped by
    ``solver_time_limit_s``. Fault injection for tests: ``fail_seeds`` raise;
    ``exit_seeds`` kill their own worker process (SIGKILL) every time; ``c_loop_seeds``
    run a loop of ``c_loop_n`` iterations in C that no signal interrupts (hard limits).
    """
    if seed in p["fail_seeds"]:
        raise RuntimeError(f"injected failure at seed {seed}")
    if seed in p["exit_seeds"]:
        import os
        import signal

        os.kill(os.getpid(), signal.SIGKILL)
    if seed in p["c_loop_seeds"]:
        sum(range(int(p["c_loop_n"])))
    work = float(p["work_s"])
    limit = p["solver_time_limit_s"]
    budget = work if limit is None else min(work, float(limit))
    end = time.perf_counter() + budget
    while (left := end - time.perf_counter()) > 0:
        time.sleep(min(left, 0.005))
    digest = hashlib.sha256(f"{canonical_json(p)}|{seed}".encode()).hexdigest()
    return {"seed_echo": seed, "hash": digest, "worked_s": budget,
            "hit_solver_time_limit": limit is not None and work > float(limit)}


def _noop_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    digest = hashlib.sha256("".join(sorted(str(r["hash"]) for r in rows)).encode()).hexdigest()
    return {"trials": len(rows), "digest": digest}


register(Sweep(
    "noop", "no-op trials (returns the seed and a hash): executor overhead and tests",
    _noop_trial,
    defaults={"work_s": 0.0, "solver_time_limit_s": None, "fail_seeds": [], "exit_seeds": [],
              "c_loop_seeds": [], "c_loop_n": 300_000_000},
    default_trials=100, reduce=_noop_reduce, solver_time_limit_key="solver_time_limit_s"))


# ---------------------------------------------------------------------- min-speed-random
def _min_speed_random_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Minimum Conformal speed on ``random_route(seed, 2/w, length)`` (Table 3.2 extension)."""
    from aheadcover.coverage import min_uav_speed
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.plans.conformal import ConformalPlanner
    from aheadcover.routes.generators import random_route
    from aheadcover.simulation.raster import rasterize

    w = float(p["width_m"])
    kmax = p["max_curvature_per_m"] if p["max_curvature_per_m"] is not None else 2.0 / w
    route = random_route(seed, kmax, p["length_m"], min_stretch_m=p["min_stretch_m"],
                         max_stretch_m=p["max_stretch_m"], lead_in_m=p["lead_in_m"])
    c = Corridor(route, w, p["gv_speed_mps"], p["footprint_m"])
    ras = rasterize(c, p["cell_m"])
    res = min_uav_speed(ConformalPlanner(), c, ras, required_fraction=p["required_fraction"],
                        tolerance_mps=p["tolerance_mps"])
    return {"min_uav_speed_mps": res.min_uav_speed_mps,
            "coverage_fraction": res.coverage_fraction,
            "lower_bound_mps": res.lower_bound_mps, "upper_bound_mps": res.upper_bound_mps,
            "evaluations": len(res.evaluations), "n_cells": ras.n_cells,
            "max_curvature_per_m": kmax}


def _stats(values: Sequence[float]) -> dict[str, Any]:
    import numpy as np

    if not values:
        return {"n": 0}
    a = np.asarray(values, dtype=float)
    q = np.quantile(a, [0.05, 0.5, 0.95])
    return {"n": int(a.size), "mean": float(a.mean()),
            "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "sem": float(a.std(ddof=1) / np.sqrt(a.size)) if a.size > 1 else 0.0,
            "min": float(a.min()), "p05": float(q[0]), "median": float(q[1]),
            "p95": float(q[2]), "max": float(a.max())}


def _write_rows_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    import csv
    import io

    from aheadcover.io.atomic import write_text_atomic

    names = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=names, lineterminator="\n")
    w.writeheader()
    w.writerows([{k: (canonical_json(v) if isinstance(v, list | dict) else v)
                  for k, v in r.items()} for r in rows])
    write_text_atomic(path, buf.getvalue())


def _min_speed_random_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None
                             ) -> dict[str, Any]:
    speeds = [float(r["min_uav_speed_mps"]) for r in rows if r["min_uav_speed_mps"] is not None]
    table = [{"seed": r["seed"], "min_uav_speed_mps": r["min_uav_speed_mps"],
              "coverage_fraction": r["coverage_fraction"], "lower_bound_mps": r["lower_bound_mps"],
              "upper_bound_mps": r["upper_bound_mps"]} for r in rows]
    within = [r for r in rows if r["min_uav_speed_mps"] is not None
              and r["lower_bound_mps"] <= r["min_uav_speed_mps"] <= r["upper_bound_mps"]]
    data: dict[str, Any] = {
        "min_uav_speed_mps": _stats(speeds),
        "no_speed_found": len(rows) - len(speeds),
        "within_bounds_fraction": len(within) / len(rows) if rows else None,
        "thesis_random_route_mps": 25.0,
        "rows": table}
    if out is not None and rows:
        out.mkdir(parents=True, exist_ok=True)
        _write_rows_csv(out / "min-speed-random.csv", table)
        if speeds:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(6.0, 4.0), constrained_layout=True)
            ax.hist(speeds, bins=min(30, max(5, len(speeds) // 5)), color="#4477aa")
            ax.axvline(25.0, color="#cc3311", lw=1.2, label="thesis, one random route")
            ax.set_xlabel("minimum Conformal UAV speed [m/s]")
            ax.set_ylabel("random routes")
            ax.set_title(f"{len(speeds)} random routes (curvature ≤ 2/w)", fontsize=9)
            ax.legend(fontsize=8)
            from aheadcover.plotting.coverage import save_figure

            save_figure(fig, out / "min-speed-random.png", dpi=150)
            plt.close(fig)
            data["figure"] = str(out / "min-speed-random.png")
    return data


register(Sweep(
    "min-speed-random",
    "minimum Conformal speed on random routes with curvature <= 2/w, one trial per seed "
    "(Monte-Carlo Table 3.2)",
    _min_speed_random_trial,
    defaults={"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0, "length_m": 2000.0,
              "max_curvature_per_m": None, "min_stretch_m": 50.0, "max_stretch_m": 300.0,
              "lead_in_m": 200.0, "cell_m": 8.0, "required_fraction": 0.995,
              "tolerance_mps": 0.05},
    default_trials=100, reduce=_min_speed_random_reduce, time_limit_s=600.0))


# ---------------------------------------------------------------------- coverage-speed
def _coverage_speed_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Coverage of one thesis route type at one UAV speed (one point of Fig. 3.6)."""
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.plans.conformal import ConformalPlanner
    from aheadcover.routes.generators import thesis_route
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    w = float(p["width_m"])
    c = Corridor(thesis_route(p["route"], seed=seed, width_m=w), w, p["gv_speed_mps"],
                 p["footprint_m"])
    s = simulate(ConformalPlanner().plan(c, float(p["uav_speed_mps"])),
                 rasterize(c, p["cell_m"])).summary()
    return {"coverage_fraction": s["coverage_fraction"], "cells_expired": s["cells_expired"],
            "cells_unseen": s["cells_unseen"], "uav_distance_m": s["uav_distance_m"]}


def _coverage_speed_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None
                           ) -> dict[str, Any]:
    groups: dict[tuple[str, float], list[float]] = {}
    for r in rows:
        groups.setdefault((str(r["route"]), float(r["uav_speed_mps"])), []).append(
            float(r["coverage_fraction"]))
    table: list[dict[str, Any]] = [
        {"route": k[0], "uav_speed_mps": k[1], "coverage_fraction": sum(v) / len(v),
         "coverage_min": min(v), "coverage_max": max(v), "seeds": len(v)}
        for k, v in groups.items()]
    required = 0.995
    first_full: dict[str, float | None] = {}
    for (route, speed), v in sorted(groups.items()):
        first_full.setdefault(route, None)
        if first_full[route] is None and sum(v) / len(v) >= required:
            first_full[route] = speed
    data: dict[str, Any] = {"rows": table, "first_speed_reaching_0.995_mps": first_full}
    if out is not None and table:
        from aheadcover.plotting.chapter3 import plot_fig_3_6

        out.mkdir(parents=True, exist_ok=True)
        _write_rows_csv(out / "coverage-speed.csv", table)
        import matplotlib.pyplot as plt

        plt.close(plot_fig_3_6(table, path=out / "coverage-speed.png"))
        data["figure"] = str(out / "coverage-speed.png")
    return data


register(Sweep(
    "coverage-speed",
    "coverage against UAV speed per thesis route type (Fig. 3.6's grid as trials)",
    _coverage_speed_trial,
    defaults={"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0, "cell_m": 2.0},
    grid={"route": ["straight", "r200", "r400", "r600", "r800", "r1000", "random", "spiral"],
          "uav_speed_mps": [float(v) for v in range(15, 41)]},
    seeded=lambda p: p["route"] == "random", default_trials=1,
    reduce=_coverage_speed_reduce, time_limit_s=600.0))


# ---------------------------------------------------------------------- chapter 5 (ch. 5.5)
def _register_chapter5() -> None:
    """``ch5-selective`` and ``ch5-path-lengths`` (:mod:`aheadcover.experiments.chapter5`)."""
    from aheadcover.experiments.chapter5 import register_sweeps

    register_sweeps()


_register_chapter5()
