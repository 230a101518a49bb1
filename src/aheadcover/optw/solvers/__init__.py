"""OPTW solver backends (plug-ins, one module each) and the registry that finds them.

Layers, each importing only those below it: :mod:`.base` (the :class:`Backend` contract, the
requests, options and phase loop); the algorithms in private modules — :mod:`._ils` (iterated
local search), :mod:`._dssr` (the exact DSSR labelling DP), :mod:`._heuristic_labelling` (the
reduced-dominance labelling heuristic), :mod:`._hybrid` (segment LNS, hybrid search and the
hybrid DSSR engine); on top the backend entry points :mod:`.highs`, :mod:`.cpsat`,
:mod:`.gurobi`, :mod:`.labelling` (``dp``) and :mod:`.heuristic`, and :mod:`.dplns`, the
public names of the labelling heuristics. :mod:`.registry` imports a backend only when used.
"""

from aheadcover.optw.solvers.base import Backend, Option
from aheadcover.optw.solvers.registry import (
    BACKENDS,
    available_backends,
    backend_info,
    load_backend,
)

__all__ = ["BACKENDS", "Backend", "Option", "available_backends", "backend_info", "load_backend"]
