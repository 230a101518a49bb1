"""Figures of thesis ch. 5: the environment and the planning results (Fig. 5.4 / 5.5 style).

Uses matplotlib's object API with the Agg canvas (no pyplot, no global backend switch). Every
function returns the :class:`matplotlib.figure.Figure` and writes a PNG only when ``path`` is given.
"""

from __future__ import annotations

from os import PathLike

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as MplPolygon
from matplotlib.patches import Rectangle

from aheadcover.plotting.style import BLUE, GREEN, ORANGE, PURPLE, VERMILLION, new_figure
from aheadcover.selective.environment import Environment

__all__ = ["plot_environment", "plot_selective"]



def _draw_environment(ax: Axes, env: Environment) -> None:
    xmin, ymin, xmax, ymax = env.bounds_m
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, ec="black",
                           lw=0.8))
    patches = [MplPolygon(a, closed=True) for a in env.obstacle_arrays()]
    ax.add_collection(PatchCollection(patches, fc="#3a3a3a", ec="black", lw=0.4, zorder=3))
    if env.route is not None:
        pts = env.route.sample(2.0)
        ax.plot(pts[:, 0], pts[:, 1], color=BLUE, lw=1.4, zorder=5, label="GV route")
    ax.plot(*env.start_m, "o", color=GREEN, ms=7, zorder=6, label="start")
    ax.plot(*env.finish_m, "s", color=VERMILLION, ms=7, zorder=6, label="finish")
    ax.set_aspect("equal")
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_environment(env: Environment, path: str | PathLike[str] | None = None, *,
                     dpi: int = 150) -> Figure:
    """The world: obstacles, start, finish and (if present) the route (Fig. 5.4 style)."""
    fig = new_figure(7.0, 7.0)
    ax = fig.add_subplot()
    _draw_environment(ax, env)
    ax.set_title(f"{env.n_obstacles} obstacles, start–finish {env.start_finish_distance_m:.0f} m")
    ax.legend(loc="upper right", fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


def plot_selective(result: object, path: str | PathLike[str] | None = None, *,
                   n_views: int = 4, zoom: bool = False, dpi: int = 150) -> Figure:
    """Obstacles, route, sample views, corridor, hidden cells, hulls and sweep lines.

    Parameters
    ----------
    result : aheadcover.selective.pipeline.SelectiveResult
        The pipeline's output.
    path : path-like, optional
        Write a PNG here.
    n_views : int
        Number of visibility polygons V(t) to draw, evenly spaced in time (0 for none).
    zoom : bool
        Limit the axes to the corridor instead of the whole world.
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
    """
    env = result.env  # type: ignore[attr-defined]
    hidden = result.hidden  # type: ignore[attr-defined]
    sweeps = result.sweeps  # type: ignore[attr-defined]
    lines = result.lines  # type: ignore[attr-defined]
    graph = result.graph  # type: ignore[attr-defined]
    fig = new_figure(9.0, 9.0)
    ax = fig.add_subplot()
    _draw_environment(ax, env)
    vis = hidden.visibility
    if n_views > 0 and vis.n_samples:
        picks = np.unique(np.linspace(0, vis.n_samples - 1, n_views + 2).round().astype(int)[1:-1])
        for k, i in enumerate(picks):
            poly = vis.polygons[i]
            xy = np.asarray(poly.exterior.coords)
            ax.add_patch(MplPolygon(xy, closed=True, fc=ORANGE, ec=ORANGE, alpha=0.10, lw=0.6,
                                    zorder=1, label="V(t) samples (in corridor hull)" if k == 0 else None))
            ax.plot(*vis.positions_m[i], "^", color=ORANGE, ms=6, zorder=6)
    r = hidden.raster
    g = r.grid
    img = np.zeros((g.ny, g.nx, 4))
    jj, ii = np.divmod(r.flat, g.nx)
    seen = hidden.in_area & ~hidden.hidden
    img[jj[seen], ii[seen]] = (0.70, 0.75, 0.78, 0.55)
    h = hidden.hidden
    img[jj[h], ii[h]] = (0.80, 0.47, 0.65, 0.95)
    ax.imshow(img, origin="lower", interpolation="nearest", zorder=2,
              extent=(g.x0, g.x0 + g.nx * g.cell_m, g.y0, g.y0 + g.ny * g.cell_m))
    ax.plot([], [], "s", color=(0.70, 0.75, 0.78), label="corridor A(T), seen")
    ax.plot([], [], "s", color=PURPLE, label=f"hidden cells ({hidden.n_hidden})")
    for k, p in enumerate(sweeps.polygons):
        g = p.geometry
        if g.geom_type == "Polygon":
            xy = np.asarray(g.exterior.coords)
            ax.plot(xy[:, 0], xy[:, 1], color=GREEN, lw=1.0, zorder=7,
                    label="hulls" if k == 0 else None)
    if lines.n_lines:
        segs = lines.lines
        ax.add_collection(LineCollection(segs, colors=VERMILLION, lw=1.2, zorder=8,
                                         label=f"sweep lines ({lines.n_lines})"))
        zero = lines.length_m == 0
        if zero.any():
            ax.plot(lines.start_m[zero, 0], lines.start_m[zero, 1], ".", color=VERMILLION,
                    ms=4, zorder=8)
    if zoom and r.n_cells:
        pad = 0.6 * hidden.width_m
        ax.set_xlim(r.x.min() - pad, r.x.max() + pad)
        ax.set_ylim(r.y.min() - pad, r.y.max() + pad)
    ax.set_title(f"{env.n_obstacles} obstacles: {hidden.n_hidden} hidden cells "
                 f"({hidden.hidden_area_m2:,.0f} m²), {len(sweeps.polygons)} polygons, "
                 f"{graph.n_vertices} vertices, {graph.n_edges} edges", fontsize=10)
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig
