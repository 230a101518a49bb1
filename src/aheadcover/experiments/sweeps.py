"""Sweeps: experiments that expand into independent trials (issue 8).

A :class:`Sweep` names a *trial function* ``trial(params, seed) -> dict`` (pure: the
same parameters and seed give the same row), its default parameters, an optional grid
of parameter axes, which trials depend on the seed, and a *reduce* function that turns
the finished rows into tables and figures. :mod:`aheadcover.experiments.runner` runs the
trials on local processes or a Dask cluster and keeps them in a
:mod:`~aheadcover.experiments.store`.

This module holds the value types only. Each experiment module declares its sweeps as data, a
module-level ``SWEEPS`` tuple, and :mod:`aheadcover.experiments.registry` names them::

    def _my_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
        return {"value": solve(make_instance(seed, p["n"]), time_limit_s=p["solver_time_limit_s"])}

    SWEEPS = (Sweep("my-sweep", "what it measures", _my_trial,
                    defaults={"n": 50, "solver_time_limit_s": 10.0},
                    grid={"method": ["exact", "heuristic"]},
                    solver_time_limit_key="solver_time_limit_s", default_trials=20),)

(then its name in the module's line of ``registry.MODULES``), or, for a sweep of your own outside the package,
:func:`aheadcover.experiments.registry.register`.

The trial function must be importable by name on every worker (a top-level function of
an installed module), take only JSON values, and return a JSON-able dict.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aheadcover.errors import ParameterError
from aheadcover.experiments.store import param_hash
from aheadcover.io.jsonvalues import json_safe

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
        """``(param_hash, seed)``: the trial's key within its experiment."""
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
