"""Figures of thesis ch. 5: the environment and the planning results (Fig. 5.4 / 5.5 style).

Uses matplotlib's object API with the Agg canvas (no pyplot, no global backend switch). Every
function returns the :class:`matplotlib.figure.Figure` and writes a PNG only when ``path`` is given.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as MplPolygon
from matplotlib.patches import Rectangle

from aheadcover.io.frame import LocalFrame
from aheadcover.plotting.coverage import save_figure
from aheadcover.plotting.style import BLUE, GREEN, ORANGE, PURPLE, VERMILLION, new_figure
from aheadcover.selective.environment import Environment

__all__ = ["animate_selective_plan", "plot_environment", "plot_selective", "plot_selective_plan"]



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
        save_figure(fig, Path(path), dpi=dpi)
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
        save_figure(fig, Path(path), dpi=dpi)
    return fig


#: Colours of hidden cells in the plan figures: covered in time, missed.
HIDDEN_COVERED = (0.0, 0.447, 0.698, 0.95)
HIDDEN_MISSED = (0.80, 0.47, 0.65, 0.95)


def _hidden_image(hidden: object, covered: np.ndarray, index: np.ndarray) -> np.ndarray:
    """RGBA image of the grid: seen corridor grey, hidden cells covered (blue) / missed."""
    r = hidden.raster  # type: ignore[attr-defined]
    g = r.grid
    img = np.zeros((g.ny, g.nx, 4))
    jj, ii = np.divmod(r.flat, g.nx)
    seen = hidden.in_area & ~hidden.hidden  # type: ignore[attr-defined]
    img[jj[seen], ii[seen]] = (0.70, 0.75, 0.78, 0.45)
    jh, ih = jj[index], ii[index]
    img[jh[covered], ih[covered]] = HIDDEN_COVERED
    img[jh[~covered], ih[~covered]] = HIDDEN_MISSED
    return img


def _extent(hidden: object) -> tuple[float, float, float, float]:
    g = hidden.raster.grid  # type: ignore[attr-defined]
    return (g.x0, g.x0 + g.nx * g.cell_m, g.y0, g.y0 + g.ny * g.cell_m)


def plot_selective_plan(result: object, plan_result: object,
                        path: str | PathLike[str] | None = None, *, zoom: bool = True,
                        dpi: int = 150, frame: LocalFrame | None = None) -> Figure:
    """The flown selective plan (Fig. 5.5 style): cells covered and missed, sweep lines, UAV path.

    Hidden cells covered in time vs missed, the chosen sweep lines (arrows in the direction
    flown) and the UAV path.

    Parameters
    ----------
    result : aheadcover.selective.pipeline.SelectiveResult
    plan_result : aheadcover.selective.plan.SelectivePlanResult
    path : path-like, optional
        Write the figure here (format from the extension).
    zoom : bool
        Limit the axes to the corridor (default) instead of the whole world.
    dpi : int
    frame : LocalFrame, optional
        The WGS84 origin of a world read from lon/lat: longitude and latitude axes too.

    Returns
    -------
    matplotlib.figure.Figure
    """
    env = result.env  # type: ignore[attr-defined]
    hidden = result.hidden  # type: ignore[attr-defined]
    graph = result.graph  # type: ignore[attr-defined]
    pr = plan_result
    cov = pr.coverage  # type: ignore[attr-defined]
    fig = new_figure(9.0, 9.0)
    ax = fig.add_subplot()
    _draw_environment(ax, env)
    index = hidden.hidden_index
    covered = np.asarray(cov.covered)
    ax.imshow(_hidden_image(hidden, covered, index), origin="lower", interpolation="nearest",
              zorder=2, extent=_extent(hidden))
    n_cov = int(covered.sum())
    ax.plot([], [], "s", color=HIDDEN_COVERED, label=f"hidden, covered in time ({n_cov})")
    ax.plot([], [], "s", color=HIDDEN_MISSED,
            label=f"hidden, missed ({hidden.n_hidden - n_cov})")
    rows = pr.plan.sample(1.0)  # type: ignore[attr-defined]
    ax.plot(rows[:, 1], rows[:, 2], color="black", lw=0.8, zorder=9, label="UAV path")
    chosen = [int(v) for v in pr.flight.route[1:-1]]  # type: ignore[attr-defined]
    if chosen:
        a = graph.entry_m[chosen]
        b = graph.exit_m[chosen]
        ax.add_collection(LineCollection(list(np.stack([a, b], axis=1)), colors=VERMILLION, lw=2.2,
                                         zorder=10, label=f"sweep lines flown ({len(chosen)})"))
        d = b - a
        long_ = np.hypot(d[:, 0], d[:, 1]) > 0
        if long_.any():
            ax.quiver(a[long_, 0], a[long_, 1], d[long_, 0], d[long_, 1], angles="xy",
                      scale_units="xy", scale=1.0, color=VERMILLION, width=0.003, zorder=10)
    others = [v for v in range(1, graph.n_vertices - 1, 2)
              if graph.pair[v] not in set(graph.pair[chosen].tolist())]
    if others:
        segs = np.stack([graph.entry_m[others], graph.exit_m[others]], axis=1)
        ax.add_collection(LineCollection(list(segs), colors="#888888", lw=0.8, linestyles="dashed",
                                         zorder=8, label=f"lines not flown ({len(others)})"))
    if zoom and hidden.raster.n_cells:
        r = hidden.raster
        pad = 0.6 * hidden.width_m
        ax.set_xlim(r.x.min() - pad, r.x.max() + pad)
        ax.set_ylim(r.y.min() - pad, r.y.max() + pad)
    s = pr.summary()  # type: ignore[attr-defined]
    ax.set_title(f"{s['method']} ({s['status']}): reward {s['reward']:.0f}, simulated "
                 f"{s['simulated_covered']} of {s['hidden_cells']} hidden cells, UAV "
                 f"{s['uav_distance_m']:,.0f} m", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    fig.set_size_inches(9.0, float(np.clip(9.0 * (y1 - y0) / max(x1 - x0, 1e-9), 3.0, 9.0)) + 1.6)
    if frame is not None:
        from aheadcover.plotting.coverage import add_lonlat_axes

        add_lonlat_axes(ax, frame)
    if path is not None:
        save_figure(fig, Path(path), dpi=dpi)
    return fig


def animate_selective_plan(result: object, plan_result: object, path: str | PathLike[str], *,
                           frames: int = 60, fps: float = 10.0, dpi: int = 80) -> int:
    """GIF of the flight: the UAV, the ground vehicle and its deadline, and the hidden cells.

    The UAV and its footprint, the ground vehicle and its deadline (ch. 5 timing: the vehicle
    at ``P(t)``, the deadline ``d`` ahead), and the hidden cells turning blue when covered in
    time or pink once their close time has passed unseen.

    Returns the number of frames written.
    """
    import io

    from matplotlib.patches import Polygon as Poly
    from PIL import Image

    from aheadcover.errors import check_positive
    from aheadcover.io.atomic import write_bytes_atomic

    n = int(check_positive("frames", frames))
    check_positive("fps", fps)
    env = result.env  # type: ignore[attr-defined]
    hidden = result.hidden  # type: ignore[attr-defined]
    graph = result.graph  # type: ignore[attr-defined]
    route = env.route
    plan = plan_result.plan  # type: ignore[attr-defined]
    cov = plan_result.coverage  # type: ignore[attr-defined]
    index = hidden.hidden_index
    t_close = hidden.t_close_s[index]
    cover = np.asarray(cov.cover_time_s)
    # the sub-raster is in ascending cell order, like hidden_index
    t_end = max(plan.end_time_s, graph.t_max_s)
    fig = new_figure(7.0, 7.0)
    ax = fig.add_subplot()
    _draw_environment(ax, env)
    r = hidden.raster
    pad = 0.6 * hidden.width_m
    ax.set_xlim(r.x.min() - pad, r.x.max() + pad)
    ax.set_ylim(r.y.min() - pad, r.y.max() + pad)
    base = _hidden_image(hidden, np.zeros(index.size, dtype=bool), index)
    jj, ii = np.divmod(r.flat[index], r.grid.nx)
    im = ax.imshow(base, origin="lower", interpolation="nearest", zorder=2, extent=_extent(hidden))
    rows = plan.sample(max(1.0, plan.distance_m / 5000))
    (trail,) = ax.plot([], [], color="black", lw=0.8, zorder=9)
    (gv,) = ax.plot([], [], "o", color=GREEN, ms=7, zorder=11)
    (deadline,) = ax.plot([], [], color=ORANGE, lw=2.0, zorder=10)
    half = 0.5 * graph.footprint_m
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float) * half
    foot = Poly(np.zeros((4, 2)), closed=True, fill=False, ec="black", lw=1.2, zorder=11)
    ax.add_patch(foot)
    title = ax.set_title("")
    pending = (0.85, 0.85, 0.85, 0.9)
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=HIDDEN_COVERED, label="hidden, covered in time"),
                       Patch(color=HIDDEN_MISSED, label="hidden, closed unseen"),
                       Patch(color=pending, label="hidden, still open"),
                       Patch(color=ORANGE, label="deadline"), Patch(color=GREEN, label="vehicle"),
                       Patch(color="black", label="UAV path, footprint")],
              loc="lower left", fontsize=7, framealpha=0.9)
    from aheadcover.plotting.animation import check_frames_memory

    check_frames_memory(n, (7.0 * dpi) ** 2, 1)
    images = []
    for t in np.linspace(0.0, t_end, n):
        img = base.copy()
        done = cover <= np.minimum(t, t_close + 1e-9)
        missed = (t_close < t) & ~done
        img[jj, ii] = pending
        img[jj[done], ii[done]] = HIDDEN_COVERED
        img[jj[missed], ii[missed]] = HIDDEN_MISSED
        im.set_data(img)
        k = int(np.searchsorted(rows[:, 0], t, side="right"))
        trail.set_data(rows[:k, 1], rows[:k, 2])
        if route is not None:
            s_gv = min(hidden.gv_speed_mps * t, route.length_m)
            gv.set_data([route.position(s_gv)[0]], [route.position(s_gv)[1]])
            s_d = min(s_gv + hidden.d_m, route.length_m)
            p, _, nrm = route.frame(s_d)
            ends = np.stack([p + 0.5 * hidden.width_m * nrm, p - 0.5 * hidden.width_m * nrm])
            deadline.set_data(ends[:, 0], ends[:, 1])
        x, y, h = (float(v) for v in plan.pose_at(float(t)))
        c, s_ = np.cos(h), np.sin(h)
        foot.set_xy(corners @ np.array([[c, s_], [-s_, c]]) + np.array([x, y]))
        title.set_text(f"t = {t:6.1f} s: {int(done.sum())} of {index.size} hidden cells "
                       "covered in time")
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]  # type: ignore[attr-defined]
        images.append(Image.fromarray(buf).convert("P", palette=Image.Palette.ADAPTIVE,
                                                   colors=255))
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=False)
    write_bytes_atomic(Path(path), out.getvalue())
    return len(images)
