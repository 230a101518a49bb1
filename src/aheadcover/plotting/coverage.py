"""Coverage figures in the thesis's convention (Fig. 3.7/3.8): dark = seen in time, light = expired.

This package is the only one that imports matplotlib (Agg backend, no screen needed).
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from aheadcover.errors import ParameterError
from aheadcover.io.atomic import write_bytes_atomic
from aheadcover.io.frame import LocalFrame
from aheadcover.plans.plan import Plan, TeamPlan
from aheadcover.plotting.style import MAX_IMAGE_SIDE, block_max
from aheadcover.simulation.simulate import CoverageResult

#: Colour-blind-safe palette (Okabe–Ito) plus the thesis's greys.
COVERED = "#4d4d4d"
EXPIRED = "#c8c8c8"
UNSEEN = "#E69F00"
PLAN = "#0072B2"
ROUTE = "#000000"


def figure_format(path: str | os.PathLike[str], fig: Any = None) -> str:
    """The matplotlib format named by ``path``'s extension (``png`` if it has none).

    Raises :class:`~aheadcover.errors.ParameterError` for an extension matplotlib cannot write.
    """
    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        return "png"
    canvas = fig.canvas if fig is not None else plt.figure().canvas
    supported = canvas.get_supported_filetypes()
    if fig is None:
        plt.close(canvas.figure)
    if suffix not in supported:
        raise ParameterError(f"cannot write a figure as .{suffix} ({path}); use one of "
                             + ", ".join(f".{k}" for k in sorted(supported)))
    return suffix


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = 150) -> None:
    """Save a figure atomically (format from the extension: PNG, SVG, PDF, …), creating its folder.

    The figure is rendered to memory first and then written with
    :func:`~aheadcover.io.atomic.write_bytes_atomic`, so an existing file is replaced only by
    a complete new one.
    """
    fmt = figure_format(path, fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    write_bytes_atomic(path, buf.getvalue())


#: Blue, green, purple, sky (Okabe-Ito), then wine and indigo (Tol): none near UNSEEN's orange.
UAV_COLOURS = ("#0072B2", "#009E73", "#CC79A7", "#56B4E9", "#882255", "#332288")


def uav_plans(plan: Plan | TeamPlan) -> tuple[Plan, ...]:
    """The single-UAV plans of ``plan``: itself, or each UAV of a team."""
    return plan.plans if isinstance(plan, TeamPlan) else (plan,)


def uav_colour(k: int, n: int) -> str:
    """Colour of UAV ``k`` of ``n`` (the plan colour when there is one UAV)."""
    return PLAN if n == 1 else UAV_COLOURS[k % len(UAV_COLOURS)]


def coverage_image(result: CoverageResult, max_side: int = MAX_IMAGE_SIDE
                   ) -> tuple[np.ma.MaskedArray, int]:
    """Grid image of codes (0 covered in time, 1 expired, 2 never seen), and ``k``.

    Codes: 0 covered in time, 1 expired (seen late), 2 never seen; masked outside; reduced to
    at most ``max_side`` pixels a side (each pixel the worst code of its k×k cells), and ``k``.
    """
    ras = result.raster
    img = np.full(ras.grid.size, -1, dtype=np.int8)
    code = np.where(result.covered, 0, np.where(result.expired, 1, 2)).astype(np.int8)
    img[ras.flat] = code
    small, k = block_max(img.reshape(ras.grid.ny, ras.grid.nx), max_side)
    return np.ma.masked_less(small, 0), k


def plot_coverage(result: CoverageResult, ax: Any = None, path: str | Path | None = None,
                  show_plan: bool = True, title: str | None = None,
                  frame: LocalFrame | None = None) -> Any:
    """Draw corridor cells (dark covered, light expired, orange unseen), route and plan.

    Returns the matplotlib Figure; writes it to ``path`` (PNG/SVG by extension) if given. With
    the run's WGS84 ``frame`` the top and right axes give longitude and latitude
    (:func:`add_lonlat_axes`).
    """
    ras = result.raster
    g = ras.grid
    if ax is None:
        w = g.nx * g.cell_m
        h = g.ny * g.cell_m
        aspect = h / max(w, 1e-9)
        fig, ax = plt.subplots(figsize=(8.0, float(np.clip(8.0 * aspect, 3.0, 10.0)) + 0.6),
                               constrained_layout=True)
    else:
        fig = ax.figure
    img, k = coverage_image(result)
    extent = (g.x0, g.x0 + img.shape[1] * k * g.cell_m, g.y0, g.y0 + img.shape[0] * k * g.cell_m)
    ax.imshow(img, origin="lower", extent=extent, cmap=ListedColormap([COVERED, EXPIRED, UNSEEN]),
              vmin=0, vmax=2, interpolation="nearest")
    route = ras.corridor.route
    pts = route.sample(max(1.0, route.length_m / 2000))
    ax.plot(pts[:, 0], pts[:, 1], color=ROUTE, lw=0.8, ls="-", label="route")
    if show_plan:
        for k, plan in enumerate(plans := uav_plans(result.plan)):
            rows = plan.sample(max(1.0, plan.distance_m / 20000))
            ax.plot(rows[:, 1], rows[:, 2], color=uav_colour(k, len(plans)), lw=0.7, ls="--",
                    label="UAV plan" if len(plans) == 1 else f"UAV {k + 1}")
    ax.plot(*route.position(0.0), marker="o", color=ROUTE, ms=5, ls="none")
    s = result.summary()
    handles = [Patch(color=COVERED, label=f"seen in time ({s['cells_covered']:,} cells)"),
               Patch(color=EXPIRED, label=f"expired ({s['cells_expired']:,})"),
               Patch(color=UNSEEN, label=f"never seen ({s['cells_unseen']:,})")]
    h2, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + h2, loc="best", fontsize=8, framealpha=0.9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(title or (f"{s['planner']} at {s['uav_speed_mps']:.3g} m/s: "
                           f"{100 * s['coverage_fraction']:.2f} % covered in time"), fontsize=10)
    if frame is not None:
        add_lonlat_axes(ax, frame)
    if path is not None:
        save_figure(fig, path, dpi=150)
    return fig


def add_lonlat_axes(ax: Any, frame: LocalFrame) -> None:
    """Longitude on the top axis and latitude on the right one, from the local frame ``frame``.

    The local frame is the tangent plane at the origin, so over a few tens of kilometres a
    meridian is a vertical line to within the line width: the top axis reads the longitude
    along the plot's middle row, the right one the latitude along its middle column.
    """
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    ym, xm = 0.5 * (y0 + y1), 0.5 * (x0 + x1)

    def lon(x: Any) -> Any:
        x = np.asarray(x, dtype=float)
        return frame.xy_to_lonlat(np.stack([x.ravel(), np.full(x.size, ym)], -1))[:, 0].reshape(
            x.shape)

    def x_of(lo: Any) -> Any:
        lo = np.asarray(lo, dtype=float)
        la = frame.xy_to_lonlat(np.array([[xm, ym]]))[0, 1]
        return frame.lonlat_to_xy(np.stack([lo.ravel(), np.full(lo.size, la)], -1))[:, 0].reshape(
            lo.shape)

    def lat(y: Any) -> Any:
        y = np.asarray(y, dtype=float)
        return frame.xy_to_lonlat(np.stack([np.full(y.size, xm), y.ravel()], -1))[:, 1].reshape(
            y.shape)

    def y_of(la: Any) -> Any:
        la = np.asarray(la, dtype=float)
        lo = frame.xy_to_lonlat(np.array([[xm, ym]]))[0, 0]
        return frame.lonlat_to_xy(np.stack([np.full(la.size, lo), la.ravel()], -1))[:, 1].reshape(
            la.shape)

    top = ax.secondary_xaxis("top", functions=(lon, x_of))
    top.set_xlabel("longitude [°]", fontsize=8)
    right = ax.secondary_yaxis("right", functions=(lat, y_of))
    right.set_ylabel("latitude [°]", fontsize=8)
    for sec in (top, right):
        sec.tick_params(labelsize=7)


def plot_speed_curve(evaluations: list[tuple[float, float]], lower_mps: float, upper_mps: float,
                     path: str | Path | None = None, label: str = "", connect: bool = True) -> Any:
    """Coverage fraction against UAV speed with the bounds w/f·v and 2w/f·v as lines.

    ``connect=False`` draws the points only (e.g. the irregular speeds of a bisection).
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    ev = sorted(evaluations)
    ax.plot([v for v, _ in ev], [100 * c for _, c in ev], marker="o", ms=3, color=PLAN,
            ls="-" if connect else "none", label=label or "simulated")
    ax.axvline(lower_mps, color="#009E73", ls=":", label=f"w/f·v_gv = {lower_mps:.3g} m/s")
    ax.axvline(upper_mps, color="#D55E00", ls=":", label=f"2w/f·v_gv = {upper_mps:.3g} m/s")
    ax.set_xlabel("UAV speed [m/s]")
    ax.set_ylabel("cells seen in time [%]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    if path is not None:
        save_figure(fig, path, dpi=150)
    return fig
