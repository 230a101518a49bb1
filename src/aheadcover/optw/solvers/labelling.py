"""The ``dp`` backend: the exact labelling DP with decremental state-space relaxation.

``formulation="dssr"`` (default): :class:`~._dssr.DssrEngine` (Righini & Salani's DSSR, the
algorithm and its bounds described in :mod:`._dssr`); ``"hybrid"``:
:class:`~._hybrid.HybridEngine`, the same with its reward phase bracketed by the labelling
heuristics and the segment LNS of :mod:`._hybrid`. Both run the phases of 5.3.3 through
:func:`~.base.run_phases`; this module is the entry point only.
"""

from __future__ import annotations

from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solvers._dssr import DSSR_OPTIONS, DssrEngine
from aheadcover.optw.solvers._hybrid import HYBRID_OPTIONS, HybridEngine
from aheadcover.optw.solvers.base import (
    WARM_START_OPTIONS,
    BackendOutcome,
    Option,
    SolveRequest,
    run_phases,
)

__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "NAME", "OPTIONS", "DssrEngine", "HybridEngine",
           "solve"]

NAME = "dp"
FORMULATIONS: tuple[str, ...] = ("dssr", "hybrid")
DEFAULT_FORMULATION = "dssr"
#: The options of :func:`aheadcover.optw.solve` this backend reads.
OPTIONS: dict[str, Option] = {**WARM_START_OPTIONS, **DSSR_OPTIONS, **HYBRID_OPTIONS}


def solve(inst: OPTWInstance, req: SolveRequest) -> BackendOutcome:
    """Solve ``inst`` with the DSSR labelling DP.

    With ``formulation="hybrid"`` the DP is bracketed by the labelling heuristics and the
    segment LNS of :mod:`._hybrid`.
    """
    if req.formulation == "hybrid":
        return run_phases(HybridEngine(inst, req), inst, req, method="dp-hybrid")
    return run_phases(DssrEngine(inst, req), inst, req, method="dp-dssr")
