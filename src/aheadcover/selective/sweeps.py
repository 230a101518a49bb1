"""Hidden polygons and their sweep lines (thesis ch. 5.3.1, ch. 2.3.1–2.3.2).

1. **Components**: connected components of the hidden cells on the grid (8-connected by
   default: diagonal neighbours join).
2. **Hulls**: the enclosing hull of each component's cell *centres* (ch. 2.3.1 "representing
   each cell as a point"): convex by default, or shapely's concave hull (``hull='concave'``,
   the thesis cites a concave-hull library). One or two cells give a point or a segment.
3. **Sweep lines**: parallel segments spaced ``f`` apart, perpendicular to the polygon's
   minimum-altitude direction (the rotating-calipers minimum width, ch. 2.3.2), so that
   ``ceil(width / f)`` lines suffice — no other orientation needs fewer. Line ``j`` owns the
   strip of width ``f`` centred on it; it is clipped to the extent of the polygon inside
   that strip, then inset by ``f / 2`` at both ends because the ``f × f`` footprint (aligned
   with the direction of flight) reaches ``f / 2`` ahead and behind the UAV. A strip piece
   shorter than ``f`` gives a zero-length line (a point pass). The footprint swept along the
   lines then covers the whole polygon (tested by rasterisation).
4. **Greedy merge** (ch. 5.3.1): two polygons closer than ``merge_distance_m`` are merged
   into the hull of both when the closed TSP tour of the merged hull's lines is shorter than
   the two separate tours; the best merge is applied first and the process repeats until no
   merge shortens the total. Tours are exact (dynamic programming over subsets and line
   directions) up to :data:`EXACT_TSP_MAX_LINES` lines, otherwise a heuristic: boustrophedon
   order, improved by 2-opt with exact re-orientation of the lines (see :func:`tour_length`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely.geometry import MultiPoint, Polygon
from shapely.geometry.base import BaseGeometry

from aheadcover.defaults import SELECTIVE_FOOTPRINT_M
from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.selective.hidden import HiddenCells

__all__ = [
    "EXACT_TSP_MAX_LINES",
    "HULLS",
    "HiddenPolygon",
    "SweepSet",
    "build_sweeps",
    "footprint_covers",
    "hidden_components",
    "hull_of_points",
    "merge_polygons",
    "min_altitude",
    "sweep_lines",
    "tour_cost",
    "tour_length",
    "width_at",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Hull kinds.
HULLS = ("convex", "concave")
#: Largest number of lines whose closed tour is solved exactly.
EXACT_TSP_MAX_LINES = 9
#: Largest number of lines improved by 2-opt (beyond: construction + re-orientation only).
TWO_OPT_MAX_LINES = 16
#: Geometric tolerance [m].
GEOM_EPS_M = 1e-7


# ------------------------------------------------------------------ components and hulls
def hidden_components(hidden: HiddenCells, connectivity: int = 8) -> list[IntArray]:
    """Raster indices of the hidden cells, one array per connected component.

    Parameters
    ----------
    hidden : HiddenCells
    connectivity : {4, 8}
        Grid neighbourhood.

    Returns
    -------
    list of (k,) int arrays
        Ordered by the smallest close time of the component (then by first cell index).
    """
    if connectivity not in (4, 8):
        raise ParameterError(f"connectivity must be 4 or 8, got {connectivity!r}")
    idx = hidden.hidden_index
    if idx.size == 0:
        return []
    grid = hidden.raster.grid
    j, i = np.divmod(hidden.raster.flat[idx], grid.nx)
    i0, j0 = int(i.min()), int(j.min())
    img = np.zeros((int(j.max()) - j0 + 1, int(i.max()) - i0 + 1), dtype=bool)
    img[j - j0, i - i0] = True
    structure = np.ones((3, 3), bool) if connectivity == 8 else None
    labels, n = ndimage.label(img, structure=structure)
    lab = labels[j - j0, i - i0] - 1
    order = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[order], np.arange(n + 1))
    comps = [idx[order[bounds[k]:bounds[k + 1]]] for k in range(n)]
    tc = hidden.t_close_s
    comps.sort(key=lambda c: (float(tc[c].min()), int(c[0])))
    return comps


def hull_of_points(points: FloatArray, hull: str = "convex",
                   concave_ratio: float = 0.3) -> BaseGeometry:
    """Enclosing hull of points: a Polygon, or a LineString / Point when degenerate."""
    check_choice("hull", hull, HULLS)
    mp = MultiPoint(np.asarray(points, dtype=float))
    if hull == "convex":
        return mp.convex_hull
    g = shapely.concave_hull(mp, ratio=float(concave_ratio))
    if g.geom_type not in ("Polygon", "LineString", "Point"):
        return mp.convex_hull
    return g


# ------------------------------------------------------------------ minimum altitude
def min_altitude(geom: BaseGeometry) -> tuple[float, float]:
    """Minimum width of a geometry and the direction of the lines that achieve it.

    Rotating calipers over the convex hull (ch. 2.3.2): the minimum width is attained with
    one caliper flush with a hull edge, so every edge direction is tried.

    Returns
    -------
    width_m : float
        Minimum altitude [m] (0 for a point or a segment).
    line_angle_rad : float
        Direction of the sweep lines [rad] (parallel to the flush edge, i.e. perpendicular
        to the minimum-altitude direction), in ``[0, π)``.
    """
    hull = geom.convex_hull
    if hull.geom_type == "Point":
        return 0.0, 0.0
    if hull.geom_type == "LineString":
        c = np.asarray(hull.coords, dtype=float)
        d = c[-1] - c[0]
        return 0.0, float(math.atan2(d[1], d[0]) % math.pi)
    v = np.asarray(hull.exterior.coords, dtype=float)[:-1]
    e = np.roll(v, -1, axis=0) - v
    ln = np.hypot(e[:, 0], e[:, 1])
    ok = ln > GEOM_EPS_M
    e, ln, v0 = e[ok], ln[ok], v[ok]
    u = e / ln[:, None]
    nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
    proj = nrm @ v.T  # (edges, vertices)
    widths = proj.max(axis=1) - proj.min(axis=1)
    k = int(np.argmin(widths))
    del v0
    return float(widths[k]), float(math.atan2(u[k, 1], u[k, 0]) % math.pi)


def width_at(geom: BaseGeometry, line_angle_rad: float) -> float:
    """Width [m] of ``geom`` measured across lines of direction ``line_angle_rad``."""
    pts = _coords(geom)
    n = np.array([-math.sin(line_angle_rad), math.cos(line_angle_rad)])
    p = pts @ n
    return float(p.max() - p.min())


def _coords(geom: BaseGeometry) -> FloatArray:
    return np.asarray(shapely.get_coordinates(geom), dtype=float)


# ------------------------------------------------------------------ sweep lines
def sweep_lines(geom: BaseGeometry, footprint_m: float,
                line_angle_rad: float | None = None) -> FloatArray:
    """Sweep lines that let an ``f × f`` footprint cover ``geom`` (ch. 5.3.1).

    Parameters
    ----------
    geom : shapely geometry
        Polygon (convex or not), segment or point [m].
    footprint_m : float
        Footprint side ``f`` = line spacing [m].
    line_angle_rad : float, optional
        Line direction [rad]; default the minimum-altitude one (:func:`min_altitude`).

    Returns
    -------
    (k, 2, 2) array
        Start and end point of each line [m], all pointing along ``line_angle_rad``, ordered
        across the polygon. A piece of the polygon in a strip shorter than ``f`` gives a
        zero-length line at its middle.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> sweep_lines(box(0, 0, 100, 40), 25.0).round(3).tolist()
    [[[12.5, 7.5], [87.5, 7.5]], [[12.5, 32.5], [87.5, 32.5]]]
    """
    f = check_positive("footprint_m", footprint_m)
    if line_angle_rad is None:
        _, line_angle_rad = min_altitude(geom)
    th = float(line_angle_rad)
    u = np.array([math.cos(th), math.sin(th)])
    n = np.array([-math.sin(th), math.cos(th)])
    pts = _coords(geom)
    pn = pts @ n
    pu = pts @ u
    a, b = float(pn.min()), float(pn.max())
    width = b - a
    k = max(1, math.ceil(width / f - 1e-9))
    centres = a + 0.5 * width + (np.arange(k) - 0.5 * (k - 1)) * f
    umin, umax = float(pu.min()) - f, float(pu.max()) + f
    out: list[FloatArray] = []
    for c in centres:
        lo, hi = c - 0.5 * f, c + 0.5 * f
        band = Polygon([umin * u + lo * n, umax * u + lo * n, umax * u + hi * n,
                        umin * u + hi * n])
        piece = geom.intersection(band) if geom.geom_type == "Polygon" else geom
        for u0, u1 in _pieces_extent(piece, u, n, lo, hi):
            if u1 - u0 >= f:
                s0, s1 = u0 + 0.5 * f, u1 - 0.5 * f
            else:
                s0 = s1 = 0.5 * (u0 + u1)
            out.append(np.stack([s0 * u + c * n, s1 * u + c * n]))
    if not out:
        return np.empty((0, 2, 2))
    return np.asarray(out, dtype=float)


def _pieces_extent(piece: BaseGeometry, u: FloatArray, n: FloatArray, lo: float,
                   hi: float) -> list[tuple[float, float]]:
    """Along-line extents of the parts of ``piece`` (overlapping extents merged)."""
    if piece.is_empty:
        return []
    parts = list(piece.geoms) if hasattr(piece, "geoms") else [piece]
    ext: list[tuple[float, float]] = []
    for g in parts:
        c = _coords(g)
        pn = c @ n
        inside = (pn >= lo - GEOM_EPS_M) & (pn <= hi + GEOM_EPS_M)
        if not inside.any():
            continue
        pu = c[inside] @ u
        ext.append((float(pu.min()), float(pu.max())))
    ext.sort()
    merged: list[tuple[float, float]] = []
    for e0, e1 in ext:
        if merged and e0 <= merged[-1][1] + GEOM_EPS_M:
            merged[-1] = (merged[-1][0], max(merged[-1][1], e1))
        else:
            merged.append((e0, e1))
    return merged


def footprint_covers(lines: FloatArray, footprint_m: float, x_m: FloatArray,
                     y_m: FloatArray, angles_rad: FloatArray | None = None,
                     tol_m: float = 1e-6) -> NDArray[np.bool_]:
    """Which points the ``f × f`` footprint swept along each line covers.

    The footprint is aligned with the line; flying a line from ``p`` to ``q`` covers the
    rectangle ``[−f/2, |pq| + f/2] × [−f/2, f/2]`` in the line's frame ("within f/2 of
    the line", ch. 5.3.1). Vectorised over lines × points.

    Parameters
    ----------
    lines : (n, 2, 2) array
        Start and end of each line [m].
    footprint_m : float
        Footprint side ``f`` [m].
    x_m, y_m : (k,) arrays
        Points [m].
    angles_rad : (n,) array, optional
        Direction of each line [rad]; needed for zero-length lines (default: from the
        segment, +x for a zero-length one).
    tol_m : float
        Slack on the rectangle's sides [m].

    Returns
    -------
    (n, k) bool
    """
    L = np.asarray(lines, dtype=float).reshape(-1, 2, 2)
    half = 0.5 * float(footprint_m) + tol_m
    p0 = L[:, 0, :]
    d = L[:, 1, :] - p0
    ln = np.hypot(d[:, 0], d[:, 1])
    if angles_rad is None:
        ang = np.where(ln > 0, np.arctan2(d[:, 1], d[:, 0]), 0.0)
    else:
        ang = np.asarray(angles_rad, dtype=float).reshape(-1)
    u = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    # a line flown "backwards" relative to its angle still covers the same rectangle
    along_dir = np.sign(np.sum(d * u, axis=1))
    along_dir = np.where(along_dir == 0, 1.0, along_dir)
    u = u * along_dir[:, None]
    nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
    dx = np.asarray(x_m, dtype=float)[None, :] - p0[:, 0:1]
    dy = np.asarray(y_m, dtype=float)[None, :] - p0[:, 1:2]
    along = dx * u[:, 0:1] + dy * u[:, 1:2]
    across = dx * nrm[:, 0:1] + dy * nrm[:, 1:2]
    inside: NDArray[np.bool_] = (np.abs(across) <= half) & (along >= -half) & \
        (along <= ln[:, None] + half)
    return inside


# ------------------------------------------------------------------ TSP over lines
def tour_cost(order: Sequence[int], flip: Sequence[bool], lines: FloatArray) -> float:
    """Length [m] of the closed tour flying ``lines[order[k]]`` (reversed where ``flip``)."""
    lines = np.asarray(lines, dtype=float).reshape(-1, 2, 2)
    ends = [(lines[i, 1], lines[i, 0]) if fl else (lines[i, 0], lines[i, 1])
            for i, fl in zip(order, flip, strict=True)]
    total = float(np.sum(np.hypot(*(lines[:, 1] - lines[:, 0]).T)))
    for k in range(len(ends)):
        q = ends[k][1]
        p = ends[(k + 1) % len(ends)][0]
        total += float(math.hypot(*(p - q)))
    return total


def _orient(order: Sequence[int], lines: FloatArray) -> tuple[list[bool], float]:
    """Best directions of the lines for a fixed cyclic order (DP over 2 states per line)."""
    m = len(order)
    ends = np.stack([lines[list(order), 0], lines[list(order), 1]], axis=1)  # (m, 2, 2)
    # state 0: flown start→end (exit at end), state 1: flown end→start (exit at start)
    entry = np.stack([ends[:, 0], ends[:, 1]], axis=1)
    exit_ = np.stack([ends[:, 1], ends[:, 0]], axis=1)
    best_total = math.inf
    best_flip: list[bool] = []
    for s0 in (0, 1):
        cost = np.full(2, math.inf)
        cost[s0] = 0.0
        back = np.zeros((m, 2), dtype=np.int64)
        for k in range(1, m):
            step = np.hypot(*(entry[k][None, :, :] - exit_[k - 1][:, None, :]).transpose(2, 0,
                                                                                          1))
            tot = cost[:, None] + step  # (prev state, cur state)
            back[k] = np.argmin(tot, axis=0)
            cost = tot[back[k], [0, 1]]
        close = cost + np.hypot(*(entry[0][s0][None, :] - exit_[m - 1]).T)
        s_last = int(np.argmin(close))
        if close[s_last] < best_total:
            best_total = float(close[s_last])
            st = [0] * m
            st[m - 1] = s_last
            for k in range(m - 1, 0, -1):
                st[k - 1] = int(back[k][st[k]])
            best_flip = [bool(x) for x in st]
    lengths = float(np.sum(np.hypot(*(lines[:, 1] - lines[:, 0]).T)))
    return best_flip, best_total + lengths


def _exact_tour(lines: FloatArray) -> tuple[list[int], list[bool], float]:
    """Held–Karp over (subset, last line, direction); line 0 fixed first, forward or not."""
    m = lines.shape[0]
    # node 2i: line i flown forward (enter p0, exit p1); 2i+1: reversed
    entry = np.empty((2 * m, 2))
    exit_ = np.empty((2 * m, 2))
    entry[0::2], exit_[0::2] = lines[:, 0], lines[:, 1]
    entry[1::2], exit_[1::2] = lines[:, 1], lines[:, 0]
    D = np.hypot(*(entry[None, :, :] - exit_[:, None, :]).transpose(2, 0, 1))  # exit a→entry b
    full = (1 << m) - 1
    INF = math.inf
    dp = np.full((1 << m, 2 * m), INF)
    par = np.full((1 << m, 2 * m), -1, dtype=np.int64)
    # line 0 is first; its direction fixed forward (a closed tour can be reversed: that
    # flips every line, so forward for line 0 loses nothing)
    dp[1, 0] = 0.0
    for mask in range(1, full + 1):
        if not mask & 1:
            continue
        row = dp[mask]
        if not np.isfinite(row).any():
            continue
        for j in range(1, m):
            if mask & (1 << j):
                continue
            nm = mask | (1 << j)
            for node in (2 * j, 2 * j + 1):
                cand = row + D[:, node]
                a = int(np.argmin(cand))
                if cand[a] < dp[nm, node]:
                    dp[nm, node] = cand[a]
                    par[nm, node] = a
    close = dp[full] + D[:, 0]
    last = int(np.argmin(close))
    total = float(close[last])
    order_nodes = []
    mask, node = full, last
    while node >= 0:
        order_nodes.append(node)
        prev = int(par[mask, node])
        mask &= ~(1 << (node // 2))
        node = prev
        if mask == 0:
            break
    order_nodes.reverse()
    order = [nd // 2 for nd in order_nodes]
    flip = [bool(nd % 2) for nd in order_nodes]
    lengths = float(np.sum(np.hypot(*(lines[:, 1] - lines[:, 0]).T)))
    return order, flip, total + lengths


def tour_length(lines: FloatArray, exact_max_lines: int = EXACT_TSP_MAX_LINES
                ) -> tuple[float, list[int], list[bool]]:
    """Shortest closed tour that flies every line once, in either direction [m].

    Tour length = line lengths + straight connections from the end of each line to the start
    of the next, and back to the first. Exact (Held–Karp over subsets × directions) for up
    to ``exact_max_lines`` lines; otherwise the better of the boustrophedon order (lines
    sorted across their common normal) and nearest neighbour, each with the best directions
    of its lines (exact DP for a fixed order) and, up to :data:`TWO_OPT_MAX_LINES` lines,
    improved by 2-opt on the order with exact re-orientation after each move until no move
    shortens the tour.

    Returns
    -------
    length_m : float
    order : list of int
        Line indices in tour order.
    flipped : list of bool
        Whether each line (in tour order) is flown end→start.

    Examples
    --------
    >>> one = np.array([[[0.0, 0.0], [10.0, 0.0]]])
    >>> tour_length(one)[0]
    20.0
    """
    L = np.asarray(lines, dtype=float).reshape(-1, 2, 2)
    m = L.shape[0]
    if m == 0:
        return 0.0, [], []
    if m == 1:
        ln = float(np.hypot(*(L[0, 1] - L[0, 0])))
        return 2.0 * ln, [0], [False]
    if m <= exact_max_lines:
        order, flip, total = _exact_tour(L)
        return total, order, flip
    mid = 0.5 * (L[:, 0] + L[:, 1])
    d = L[:, 1] - L[:, 0]
    ang = np.arctan2(d[:, 1], d[:, 0]) % math.pi
    th = float(np.median(ang))
    nrm = np.array([-math.sin(th), math.cos(th)])
    starts = [list(np.argsort(mid @ nrm, kind="stable"))]
    # nearest neighbour on midpoints
    left = set(range(1, m))
    nn = [0]
    while left:
        last = mid[nn[-1]]
        j = min(left, key=lambda q: (float(np.hypot(*(mid[q] - last))), q))
        nn.append(j)
        left.remove(j)
    starts.append(nn)
    best: tuple[float, list[int], list[bool]] = (math.inf, [], [])
    for order in starts:
        order = [int(o) for o in order]
        flip, cost = _orient(order, L)
        improved = m <= TWO_OPT_MAX_LINES
        while improved:
            improved = False
            for i in range(1, m - 1):
                for j in range(i + 1, m):
                    cand = order[:i] + order[i:j + 1][::-1] + order[j + 1:]
                    cf, cc = _orient(cand, L)
                    if cc < cost - 1e-9:
                        order, flip, cost = cand, cf, cc
                        improved = True
        if cost < best[0]:
            best = (cost, order, flip)
    return best


# ------------------------------------------------------------------ polygons and merging
@dataclass(frozen=True, eq=False)
class HiddenPolygon:
    """One hidden region: its cells, enclosing hull and sweep lines.

    Attributes
    ----------
    cells : (k,) int array
        Raster indices of the hidden cells it stands for.
    geometry : shapely geometry
        The hull of the cell centres (Polygon, or LineString/Point when degenerate).
    width_m : float
        Minimum altitude [m].
    line_angle_rad : float
        Direction of its sweep lines [rad].
    lines : (n, 2, 2) array
        Sweep lines [m].
    tour_m : float
        Closed coverage tour of its lines [m] (:func:`tour_length`).
    merged_from : int
        How many original components it contains.
    """

    cells: IntArray
    geometry: BaseGeometry
    width_m: float
    line_angle_rad: float
    lines: FloatArray
    tour_m: float
    merged_from: int = 1


def make_polygon(cells: IntArray, x_m: FloatArray, y_m: FloatArray, footprint_m: float,
                 hull: str = "convex", concave_ratio: float = 0.3,
                 merged_from: int = 1, geometry: BaseGeometry | None = None) -> HiddenPolygon:
    """Hull (unless ``geometry`` is given), minimum-altitude sweep lines and tour of cells."""
    if geometry is None:
        pts = np.stack([x_m[cells], y_m[cells]], axis=1)
        geom = hull_of_points(pts, hull, concave_ratio)
    else:
        geom = geometry
    width, ang = min_altitude(geom)
    lines = sweep_lines(geom, footprint_m, ang)
    tour, _, _ = tour_length(lines)
    return HiddenPolygon(cells=np.sort(cells), geometry=geom, width_m=width,
                         line_angle_rad=ang, lines=lines, tour_m=tour, merged_from=merged_from)


def merge_polygons(polys: Sequence[HiddenPolygon], x_m: FloatArray, y_m: FloatArray,
                   footprint_m: float, merge_distance_m: float, hull: str = "convex",
                   concave_ratio: float = 0.3) -> tuple[list[HiddenPolygon], list[float]]:
    """Greedy merge of adjacent polygons while it shortens the total tour (ch. 5.3.1).

    Two polygons are *adjacent* when their hulls are at most ``merge_distance_m`` apart. Of
    all adjacent pairs, the one whose merged hull's tour saves the most,
    ``tour(A) + tour(B) − tour(hull(A ∪ B)) > 0``, is merged; repeat until no pair saves.

    Returns
    -------
    polygons : list of HiddenPolygon
    totals_m : list of float
        Total tour length before the first and after every merge [m] (non-increasing).
    """
    cur = list(polys)
    totals = [float(sum(p.tour_m for p in cur))]
    cache: dict[tuple[int, int], tuple[float, HiddenPolygon]] = {}
    ids = list(range(len(cur)))
    next_id = len(cur)
    while True:
        best_gain, best_pair, best_poly = 1e-9, None, None
        geoms = [p.geometry for p in cur]
        if len(cur) < 2:
            break
        tree = shapely.STRtree(geoms)
        left, right = tree.query(geoms, predicate="dwithin", distance=merge_distance_m)
        for a, b in zip(left.tolist(), right.tolist(), strict=True):
            if a >= b:
                continue
            key = (ids[a], ids[b])
            if key not in cache:
                cells = np.concatenate([cur[a].cells, cur[b].cells])
                m = make_polygon(cells, x_m, y_m, footprint_m, hull, concave_ratio,
                                 cur[a].merged_from + cur[b].merged_from)
                cache[key] = (cur[a].tour_m + cur[b].tour_m - m.tour_m, m)
            gain, cand = cache[key]
            if gain > best_gain:
                best_gain, best_pair, best_poly = gain, (a, b), cand
        if best_pair is None or best_poly is None:
            break
        a, b = best_pair
        cur = [p for k, p in enumerate(cur) if k not in (a, b)] + [best_poly]
        ids = [q for k, q in enumerate(ids) if k not in (a, b)] + [next_id]
        next_id += 1
        totals.append(float(sum(p.tour_m for p in cur)))
    return cur, totals


@dataclass(frozen=True, eq=False)
class SweepSet:
    """The hidden polygons of a world and their sweep lines.

    Attributes
    ----------
    polygons : list of HiddenPolygon
        After merging (if enabled), ordered by their earliest close time.
    components : list of (k,) int arrays
        The connected components before merging.
    totals_m : list of float
        Total coverage tour length before/after each merge [m].
    footprint_m : float
    """

    polygons: list[HiddenPolygon]
    components: list[IntArray]
    totals_m: list[float]
    footprint_m: float

    @property
    def lines(self) -> FloatArray:
        """All sweep lines, polygon by polygon, ``(n, 2, 2)`` [m]."""
        if not self.polygons:
            return np.empty((0, 2, 2))
        return np.concatenate([p.lines for p in self.polygons], axis=0)

    @property
    def line_angles_rad(self) -> FloatArray:
        """Direction of each line of :attr:`lines` [rad]."""
        return np.repeat([p.line_angle_rad for p in self.polygons],
                         [p.lines.shape[0] for p in self.polygons]).astype(float)

    @property
    def line_polygon(self) -> IntArray:
        """Polygon index of each line of :attr:`lines`."""
        return np.repeat(np.arange(len(self.polygons)),
                         [p.lines.shape[0] for p in self.polygons]).astype(np.int64)


def build_sweeps(hidden: HiddenCells, footprint_m: float = SELECTIVE_FOOTPRINT_M, *, hull: str = "convex",
                 concave_ratio: float = 0.3, merge: bool = True,
                 merge_distance_m: float | None = None, connectivity: int = 8) -> SweepSet:
    """Components → hulls → minimum-altitude sweep lines → greedy merge.

    Parameters
    ----------
    hidden : HiddenCells
    footprint_m : float
        Footprint side ``f`` [m].
    hull : {'convex', 'concave'}
    concave_ratio : float
        ``ratio`` of :func:`shapely.concave_hull` (0 = most concave, 1 = convex).
    merge : bool
        Apply the greedy merge.
    merge_distance_m : float, optional
        Adjacency distance [m]; default ``f``.
    connectivity : {4, 8}
    """
    f = check_positive("footprint_m", footprint_m)
    check_choice("hull", hull, HULLS)
    if not (0.0 <= concave_ratio <= 1.0):
        raise ParameterError(f"concave_ratio must be in [0, 1], got {concave_ratio!r}")
    comps = hidden_components(hidden, connectivity)
    x, y = hidden.raster.x, hidden.raster.y
    polys = [make_polygon(c, x, y, f, hull, concave_ratio) for c in comps]
    totals = [float(sum(p.tour_m for p in polys))]
    if merge and len(polys) > 1:
        dist = f if merge_distance_m is None else float(merge_distance_m)
        if not (dist >= 0 and math.isfinite(dist)):
            raise ParameterError(f"merge_distance_m must be >= 0, got {merge_distance_m!r}")
        polys, totals = merge_polygons(polys, x, y, f, dist, hull, concave_ratio)
    tc = hidden.t_close_s
    polys.sort(key=lambda p: (float(tc[p.cells].min()), int(p.cells[0])))
    return SweepSet(polygons=polys, components=comps, totals_m=totals, footprint_m=f)
