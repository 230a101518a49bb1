"""Backend registry: name -> module, imported only when used.

A backend module is a :class:`~aheadcover.optw.solvers.base.Backend`: it defines ``NAME``,
``FORMULATIONS`` (accepted ``formulation`` values), ``DEFAULT_FORMULATION``, ``OPTIONS`` (the
keyword options it reads, name -> :class:`~aheadcover.optw.solvers.base.Option`) and
``solve(instance, request) -> BackendOutcome``.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass

from aheadcover.errors import SolverError, check_choice
from aheadcover.optw.solvers.base import Backend

__all__ = ["BACKENDS", "BackendInfo", "available_backends", "backend_info", "load_backend"]


@dataclass(frozen=True)
class BackendInfo:
    """Static description of a backend (no import of the solver needed)."""

    name: str
    module: str
    requires: str | None
    description: str

    @property
    def available(self) -> bool:
        """True iff the solver package can be imported."""
        return self.requires is None or importlib.util.find_spec(self.requires) is not None


BACKENDS: dict[str, BackendInfo] = {
    b.name: b for b in (
        BackendInfo("highs", "aheadcover.optw.solvers.highs", "highspy",
                    "HiGHS MILP (thesis or strong formulation), the default"),
        BackendInfo("cpsat", "aheadcover.optw.solvers.cpsat", "ortools",
                    "OR-Tools CP-SAT: AddCircuit with optional nodes, integer-scaled times"),
        BackendInfo("gurobi", "aheadcover.optw.solvers.gurobi", "gurobipy",
                    "Gurobi MILP (thesis or strong formulation) when gurobipy is installed"),
        BackendInfo("dp", "aheadcover.optw.solvers.labelling", None,
                    "labelling DP with decremental state-space relaxation (Righini-Salani)"),
        BackendInfo("heuristic", "aheadcover.optw.solvers.heuristic", None,
                    "iterated local search (insertion + shake), no optimality proof"),
    )
}


def backend_info(name: str) -> BackendInfo:
    """The :class:`BackendInfo` of ``name`` (ParameterError if unknown)."""
    check_choice("backend", name, tuple(BACKENDS))
    return BACKENDS[name]


def available_backends() -> tuple[str, ...]:
    """Names of the backends whose solver package is importable."""
    return tuple(name for name, info in BACKENDS.items() if info.available)


def load_backend(name: str) -> Backend:
    """Import and return the backend module.

    SolverError if its solver is missing or the module is not a
    :class:`~aheadcover.optw.solvers.base.Backend`.
    """
    info = backend_info(name)
    if not info.available:
        raise SolverError(f"backend {name!r} is unavailable: {info.requires!r} is not installed")
    try:
        module = importlib.import_module(info.module)
    except ImportError as exc:  # pragma: no cover - broken installation
        raise SolverError(f"backend {name!r} failed to import: {exc}") from exc
    if not isinstance(module, Backend):
        missing = [m for m in ("NAME", "FORMULATIONS", "DEFAULT_FORMULATION", "OPTIONS", "solve")
                   if not hasattr(module, m)]
        raise SolverError(f"backend {name!r} ({info.module}) lacks {', '.join(missing)}")
    return module
