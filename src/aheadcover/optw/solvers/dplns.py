"""Labelling-based heuristics for the OPTW: a heuristic labelling DP and a segment LNS.

The public names of the algorithms, which live in modules of their own:

* :func:`labelling_heuristic` and :func:`route_objective` — :mod:`._heuristic_labelling`:
  the labelling DP of :mod:`._dssr` with the dominance reduced to ``(tau, rho)`` (or
  ng-memory), a fast heuristic pass, not a bound;
* :func:`segment_improve` and :func:`hybrid_search` — :mod:`._hybrid`: the exact
  re-optimisation of a time segment of a route by the DSSR engine, and the search that
  combines the labelling heuristic, the ILS of :mod:`._ils` and segment steps with shakes
  until the deadline (the ``heuristic`` backend's default ``lns`` formulation).

Every route these functions return has been checked by
:func:`~aheadcover.optw.feasibility.evaluate_route`.
"""

from __future__ import annotations

from aheadcover.optw.solvers._heuristic_labelling import labelling_heuristic, route_objective
from aheadcover.optw.solvers._hybrid import hybrid_search, segment_improve

__all__ = ["hybrid_search", "labelling_heuristic", "route_objective", "segment_improve"]
