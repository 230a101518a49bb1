"""Reader for the OPTW benchmark text format of Righini & Salani / Montemanni & Gambardella.

Layout (the OPLib distribution of the Righini–Salani / Cordeau instances):

* line 1: ``k v N t`` — only ``N``, the number of customers, is used;
* line 2: one or two numbers (ignored);
* then ``N + 1`` vertex lines, vertex 0 (the depot) first:
  ``i x y d S f a [a values] O C`` — id, coordinates, service duration, score, two ignored
  fields of which ``a`` counts the ignored values that follow, then the window ``[O, C]``
  of the start of service. On the depot line ``C`` is the time budget ``T_max``.

Travel time = Euclidean distance truncated (rounded *down*) to one decimal for the
Solomon-based instances (``c*``, ``r*``, ``rc*``) and to two decimals for the Cordeau-based
ones (``pr*``). The depot is both start and end of the tour; the returned instance has
the depot as vertex 0 (start) and a copy of it as vertex ``N + 1`` (the finish, window
``[0, T_max]``), customers ``1..N`` keep their ids and are each their own "line".
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from aheadcover.errors import FileFormatError, InputError, ParameterError
from aheadcover.io.inputs import read_input_text
from aheadcover.limits import MAX_OPTW_CUSTOMERS
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solution import Solution

__all__ = ["FORMATS", "ROUNDINGS", "DistanceRule", "benchmark_record", "distance_decimals",
           "distance_rule", "parse_optw", "read_optw"]

#: OPTW file formats (:func:`instance_format`; the selective layer's
#: :func:`~aheadcover.selective.graph.load_instance` also reads its graph JSON).
FORMATS = ("auto", "righini-salani", "json")


#: How travel times are made from the Euclidean distances: truncated (rounded down, the
#: benchmark sets' convention), rounded to nearest, or kept exact.
ROUNDINGS = ("truncate", "round", "none")


def distance_decimals(name: str) -> int:
    """Decimals kept by the benchmark's truncated distances, inferred from its name."""
    rule = distance_rule(name)
    if rule.source != "name":
        raise ParameterError(f"cannot infer the distance rounding of {name!r} from its name "
                             "(Solomon c/r/rc: 1 decimal, Cordeau pr: 2); pass decimals=")
    return int(rule.decimals)  # type: ignore[arg-type]


class DistanceRule(NamedTuple):
    """How a benchmark file's travel times are made, and where that came from.

    ``rounding`` is one of :data:`ROUNDINGS`; ``decimals`` the digits kept (None for
    ``"none"``); ``source`` is ``"name"`` (inferred from a benchmark set's file name),
    ``"given"`` (asked for) or ``"default"`` (a file named as no benchmark set: exact).
    """

    rounding: str
    decimals: int | None
    source: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-safe: what ``optw solve --json`` reports as ``distances``."""
        return {"rounding": self.rounding, "decimals": self.decimals, "source": self.source}


def distance_rule(name: str, decimals: int | None = None,
                  rounding: str | None = None) -> DistanceRule:
    """The rule for the file ``name``: what is given, else what its name says.

    Righini–Salani's and Montemanni–Gambardella's sets truncate the Euclidean distance to one
    decimal for the Solomon-based instances (``c*``, ``r*``, ``rc*``) and to two for the
    Cordeau-based ones (``pr*``). A file named otherwise gets exact distances unless
    ``decimals`` or ``rounding`` say more; ``decimals`` alone means truncation to that many.
    """
    if rounding is not None and rounding not in ROUNDINGS:
        raise ParameterError(f"distance rounding must be one of {', '.join(ROUNDINGS)}, "
                             f"got {rounding!r}")
    if decimals is not None and not (isinstance(decimals, int) and 0 <= decimals <= 9):
        raise ParameterError(f"distance decimals must be a whole number 0-9, got {decimals!r}")
    if rounding == "none":
        if decimals is not None:
            raise ParameterError("exact distances (rounding none) keep no decimals: "
                                 "leave decimals out")
        return DistanceRule("none", None, "given")
    stem = Path(name).stem.lower()
    by_name = 2 if stem.startswith("pr") else 1 if stem.startswith(("rc", "c", "r")) else None
    if decimals is not None:
        return DistanceRule(rounding or "truncate", decimals, "given")
    if by_name is not None:
        return DistanceRule(rounding or "truncate", by_name,
                            "name" if rounding is None else "given")
    if rounding is not None:
        raise ParameterError(f"{name!r} is named as no benchmark set: give the decimals to "
                             f"{rounding} the distances to")
    return DistanceRule("none", None, "default")


def _is_whole(v: float) -> bool:
    return math.isfinite(v) and v == int(v)


def _numbers(line: str, lineno: int, source: str) -> list[float]:
    try:
        return [float(tok) for tok in line.split()]
    except ValueError:
        raise FileFormatError(f"{source}:{lineno}: non-numeric token in {line.strip()[:60]!r}") \
            from None


def parse_optw(text: str, decimals: int | None, name: str = "<string>",
               rounding: str = "truncate") -> OPTWInstance:
    """Parse the text of a benchmark file (see the module docstring).

    Parameters
    ----------
    text : str
        File contents.
    decimals : int or None
        Decimals the travel times keep (1 Solomon, 2 Cordeau); None with ``rounding="none"``.
    name : str
        Used in error messages and as the instance name.
    rounding : {'truncate', 'round', 'none'}
        Distances rounded down to ``decimals`` (the benchmark sets' convention), to nearest, or
        kept exact (:func:`distance_rule`).
    """
    if rounding not in ROUNDINGS:
        raise ParameterError(f"distance rounding must be one of {', '.join(ROUNDINGS)}, "
                             f"got {rounding!r}")
    if rounding != "none" and (decimals is None or decimals < 0):
        raise ParameterError(f"decimals must be >= 0, got {decimals}")
    lines = [(k + 1, ln) for k, ln in enumerate(text.splitlines()) if ln.strip()]
    if len(lines) < 3:
        raise FileFormatError(f"{name}: expected a header, a second line and vertex lines")
    head = _numbers(lines[0][1], lines[0][0], name)
    if len(head) != 4 or not _is_whole(head[2]) or head[2] < 1:
        raise FileFormatError(f"{name}:{lines[0][0]}: first line must be 'k v N t' with N >= 1")
    n_cust = int(head[2])
    if n_cust > MAX_OPTW_CUSTOMERS:
        raise FileFormatError(f"{name}: {n_cust:,} customers, over the limit of "
                              f"{MAX_OPTW_CUSTOMERS:,} (the solvers hold several n x n matrices: "
                              f"about {53 * (n_cust + 2) ** 2 / 1024**3:,.0f} GiB here)")
    from aheadcover import resources

    resources.check_memory(f"reading {name}", 16.0 * (n_cust + 2) ** 2,
                           f"{n_cust:,} customers: two {n_cust + 2:,}² distance matrices",
                           "use a smaller instance or raise --max-memory")
    second = _numbers(lines[1][1], lines[1][0], name)
    if len(second) not in (1, 2):
        raise FileFormatError(f"{name}:{lines[1][0]}: second line must hold one or two numbers")
    body = lines[2:]
    if len(body) < n_cust + 1:
        raise FileFormatError(f"{name}: {len(body)} vertex lines, expected N + 1 = {n_cust + 1}")
    rows = []
    for k, (lineno, ln) in enumerate(body[: n_cust + 1]):
        vals = _numbers(ln, lineno, name)
        if len(vals) < 9:
            raise FileFormatError(f"{name}:{lineno}: vertex line has {len(vals)} fields, "
                                  "expected at least 9 (i x y d S f a O C)")
        a = vals[6]
        if not _is_whole(a) or a < 0 or len(vals) != 9 + int(a):
            raise FileFormatError(f"{name}:{lineno}: field a = {vals[6]:g} but the line has "
                                  f"{len(vals)} fields (expected 9 + a)")
        if not _is_whole(vals[0]) or int(vals[0]) != k:
            raise FileFormatError(f"{name}:{lineno}: vertex id {vals[0]:g}, expected {k}")
        rows.append((vals[1], vals[2], vals[3], vals[4], vals[-2], vals[-1]))
    extra = body[n_cust + 1:]
    if extra:
        raise FileFormatError(f"{name}:{extra[0][0]}: unexpected line after the N + 1 vertices")
    arr = np.array(rows, dtype=float)
    xy, d, score, o, c = arr[:, 0:2], arr[:, 2], arr[:, 3], arr[:, 4], arr[:, 5]
    # Windows before the depot opens (negative times included) are kept: such a customer can
    # never be served, and the window tightening marks it dead. aheadcover's own export of a
    # selective graph writes them (lines whose deadline passed before the start).
    t_max = float(c[0])
    n = n_cust + 2
    m = n_cust + 1
    # Euclidean distances truncated to `decimals`, in place in the travel matrix (two n x n
    # arrays at the peak; an (n, n, 2) difference array held 5 before)
    travel = np.zeros((n, n))
    dist = travel[:m, :m]
    np.subtract.outer(xy[:, 0], xy[:, 0], out=dist)
    np.square(dist, out=dist)
    dy = np.subtract.outer(xy[:, 1], xy[:, 1])
    np.square(dy, out=dy)
    dist += dy
    del dy
    np.sqrt(dist, out=dist)
    if rounding != "none":
        scale = 10.0 ** int(decimals)  # type: ignore[arg-type]
        dist *= scale
        if rounding == "truncate":
            dist += 1e-9
            np.floor(dist, out=dist)
        else:
            np.rint(dist, out=dist)
        dist /= scale
    travel[:m, m] = dist[:, 0]
    travel[m, :m] = dist[0, :]
    open_ = np.concatenate([[o[0]], o[1:], [0.0]])
    close = np.concatenate([[c[0]], c[1:], [t_max]])
    service = np.concatenate([[0.0], d[1:], [0.0]])
    reward = np.concatenate([[0.0], score[1:], [0.0]])
    pair = np.concatenate([[-1], np.arange(1, n_cust + 1), [-1]])
    try:
        return OPTWInstance(open=open_, close=close, service=service, reward=reward,
                            travel=travel, pair=pair, finish=(n_cust + 1,), t_max=t_max,
                            start_time=float(o[0]), name=Path(name).stem)
    except InputError as exc:
        raise FileFormatError(f"{name}: {exc}") from None


def read_optw(path: str | Path, decimals: int | None = None,
              rounding: str | None = None) -> OPTWInstance:
    """Read a benchmark file with the distances of :func:`distance_rule` (default: its name's)."""
    p = Path(path)
    rule = distance_rule(p.name, decimals, rounding)
    text = read_input_text(p, "OPTW")
    return parse_optw(text, rule.decimals, name=str(p), rounding=rule.rounding)


def benchmark_record(inst: OPTWInstance, sol: Solution) -> dict[str, Any]:
    """The benchmark view of a solution.

    Keys ``score``, ``status``, ``bound``, ``gap``, ``runtime_s``, ``route`` (file vertex ids,
    depot 0 first and last), ``arrival_times``.
    """
    depot_copy = inst.n - 1
    route = [0 if v == depot_copy else int(v) for v in sol.route]
    return {
        "instance": inst.name, "score": sol.reward, "status": sol.status,
        "bound": sol.bound if math.isfinite(sol.bound) else None,
        "gap": sol.gap if math.isfinite(sol.gap) else None, "runtime_s": sol.runtime_s,
        "route": route, "arrival_times": list(sol.arrival_times),
        "backend": sol.backend, "method": sol.method,
    }


def instance_format(path: str | Path, fmt: str = "auto") -> str:
    """``fmt``, or for ``"auto"`` the format of ``path`` by its suffix.

    ``"auto"`` gives JSON for ``.json``, else the benchmark text format.
    """
    from aheadcover.errors import check_choice

    check_choice("OPTW file format", fmt, FORMATS)
    if fmt != "auto":
        return fmt
    return "json" if Path(path).suffix.lower() == ".json" else "righini-salani"
