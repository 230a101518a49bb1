"""Sizes of OPTW models: what Table 5.1 reports for every solve (``Solution.info``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from aheadcover.optw.formulation import column_count
from aheadcover.optw.instance import OPTWInstance

__all__ = ["model_sizes", "partition_info"]


def model_sizes(inst: OPTWInstance) -> dict[str, int]:
    """Size of the MILP of ``inst``: vertices and the variable counts of both formulations.

    ``variables`` is the column count of the thesis model of 5.3.3
    (:func:`~aheadcover.optw.formulation.build_model` with ``"thesis"``: one ``v_k`` per
    customer, ``z_f`` per finish, ``x_ij`` per arc with a finite travel time, ``u_i`` per
    vertex) — what Table 5.1 calls "Vars"; ``variables_strong`` the same for the
    ``"strong"`` formulation the HiGHS backend solves by default.
    """
    return {"vertices": int(inst.n),
            "variables": column_count(inst, "thesis"),
            "variables_strong": column_count(inst, "strong")}


def partition_info(sizes: Sequence[dict[str, int]], complete: bool = True,
                   **extra: Any) -> dict[str, Any]:
    """The :attr:`Solution.info` of a solve over subgraphs of the given :func:`model_sizes`.

    Keys: ``subgraphs``, ``subgraph_vertices``, ``subgraph_variables``,
    ``subgraph_variables_strong`` (lists, in temporal order), ``max_subgraph_vertices``,
    ``max_subgraph_variables`` (thesis formulation, Table 5.1's "Vars"),
    ``max_subgraph_variables_strong``, ``variables_formulation`` (``"thesis"``) and
    ``complete`` (False when a subgraph failed and later ones were not built), plus
    ``extra``.
    """
    verts = [int(z["vertices"]) for z in sizes]
    var = [int(z["variables"]) for z in sizes]
    strong = [int(z["variables_strong"]) for z in sizes]
    return {"subgraphs": len(sizes), "subgraph_vertices": verts, "subgraph_variables": var,
            "subgraph_variables_strong": strong,
            "max_subgraph_vertices": max(verts, default=0),
            "max_subgraph_variables": max(var, default=0),
            "max_subgraph_variables_strong": max(strong, default=0),
            "variables_formulation": "thesis", "complete": bool(complete), **extra}
