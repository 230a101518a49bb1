"""Figures of thesis ch. 4: the possible deadlines (Fig. 4.1 and Fig. 4.2).

Uses matplotlib's object API with the Agg canvas (no pyplot, no global backend switch). Every
function returns the :class:`matplotlib.figure.Figure` and writes a PNG only when ``path`` is given.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from aheadcover.defaults import (
    DEADLINE_WIDTH_M,
    PREDICTIVE_D_MAP_M,
    PREDICTIVE_GV_SPEED_MPS,
    PREDICTIVE_RHO_M,
)
from aheadcover.kinematics.reachable import (
    DeadlineBoundary,
    deadline_boundary,
    deadline_endpoints,
    sample_random_paths,
    shifted_deadline_sets,
)
from aheadcover.plotting.coverage import save_figure
from aheadcover.plotting.style import BLUE, GREEN, ORANGE, PURPLE, VERMILLION, new_figure
from aheadcover.theory.predictive import r_lower, r_upper

__all__ = ["plot_sampled_deadlines", "plot_shifted_deadlines"]



def _turning_circles(ax: Axes, rho_m: float) -> None:
    for cx in (-rho_m, rho_m):
        ax.add_patch(Circle((cx, 0.0), rho_m, fill=False, color=BLUE, lw=1.0))


def _closed(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points, points[:1]], axis=0)


def _shifted_panel(ax: Axes, b: DeadlineBoundary, base: np.ndarray, t: float, rho_m: float,
                   gv_speed_mps: float, n_moves: int, show_union: bool, lim: float,
                   cm: Any) -> None:
    """One panel of Fig. 4.1: the boundary carried along the GV's moves of ``t`` seconds."""
    move = gv_speed_mps * t
    poses, shifted = shifted_deadline_sets(base, rho_m, gv_speed_mps, t, n_moves=n_moves)
    phi_max = move / rho_m
    frac = (
        0.5 + 0.5 * (np.pi / 2 - poses[:, 2]) / phi_max
        if phi_max > 0
        else np.full(len(poses), 0.5)
    )
    for k in range(poses.shape[0]):
        ax.plot(*_closed(shifted[k]).T, color=cm(frac[k]), lw=0.6)
    ax.plot(*_closed(base).T, color="black", lw=1.0, label="boundary before the move")
    union = None
    if show_union:
        union = deadline_boundary(
            b.length_m + move, b.width_m, b.rho_m, estimate_tolerance=False
        )
        ax.plot(
            *union.polyline().T,
            "--",
            color=VERMILLION,
            lw=1.0,
            label="union over all moves = boundary for $d_{map}+v_{gv}t_{mov}$",
        )
    _turning_circles(ax, rho_m)
    ax.plot(poses[:, 0], poses[:, 1], ".", color=VERMILLION, ms=2, label="GV after the move")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_title(
        f"$t_{{mov}}$ = {t:g} s (GV moves {move:.3g} m, turns up to "
        f"{np.degrees(phi_max):.3g}°)",
        fontsize=10,
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if move < 0.05 * b.max_radius_m:
        _zoom_inset(ax, base, shifted, frac, union, move, cm)


def _zoom_inset(ax: Axes, base: np.ndarray, shifted: np.ndarray, frac: np.ndarray,
                union: DeadlineBoundary | None, move: float, cm: Any) -> None:
    """An inset magnifying the top of the boundary, scaled to the move ``v_gv t_mov``."""
    half = max(4.0 * move, 0.2)
    top = base[np.argmax(base[:, 1])]
    ins = ax.inset_axes((0.3, 0.1, 0.4, 0.32))
    for k in range(len(shifted)):
        ins.plot(*shifted[k].T, color=cm(frac[k]), lw=0.8)
    ins.plot(*base.T, color="black", lw=1.2)
    if union is not None:
        ins.plot(*union.polyline().T, "--", color=VERMILLION, lw=1.0)
    ins.set_xlim(top[0] - half, top[0] + half)
    ins.set_ylim(top[1] - 0.6 * half, top[1] + 1.4 * half)
    ins.set_aspect("equal")
    ins.tick_params(labelsize=6)
    ins.set_title("top of the boundary, zoomed [m]", fontsize=7)
    ax.indicate_inset_zoom(ins, edgecolor="0.5")


def plot_shifted_deadlines(
    d_map_m: float = PREDICTIVE_D_MAP_M,
    width_m: float = DEADLINE_WIDTH_M,
    rho_m: float = PREDICTIVE_RHO_M,
    gv_speed_mps: float = PREDICTIVE_GV_SPEED_MPS,
    t_mov_s: Sequence[float] = (0.01, 0.1, 1.0, 10.0),
    *,
    boundary: DeadlineBoundary | None = None,
    n_moves: int = 11,
    show_union: bool = True,
    path: str | PathLike[str] | None = None,
) -> Figure:
    """Fig. 4.1: the boundary of the possible deadlines after the GV moves for ``t_mov``.

    One panel per ``t_mov``: the numeric outer boundary of the deadline set for the GV at the origin
    with heading pi/2 (black), the same boundary carried along ``n_moves`` GV moves of length
    ``v_gv t_mov`` (turn-then-straight from the hardest left to the hardest right turn; colour =
    turn as a fraction of the largest turn ``v_gv t_mov / rho``), the GV's minimum-turning circles
    (blue) and, with ``show_union``, the boundary of the union over *all* moves, which is the
    deadline set for the horizon ``d_map + v_gv t_mov`` (dashed). For small moves an inset magnifies
    the top of the boundary with a window scaled to ``v_gv t_mov``.

    Parameters
    ----------
    d_map_m, width_m, rho_m : float
        Map distance, deadline width and GV turning radius [m]. (The thesis does not give ``rho``
        for Fig. 4.1; 20 m reproduces its worked example, see ``docs/thesis-notes.md``, chapter 4.)
    gv_speed_mps : float
        GV speed [m/s] (5.66 m/s as in ch. 4.4).
    t_mov_s : sequence of float
        Movement times [s], one panel each.
    boundary : DeadlineBoundary, optional
        Precomputed boundary for these ``d_map``, ``w``, ``rho``.
    n_moves : int
        GV moves drawn per panel.
    show_union : bool
        Draw the boundary for the horizon ``d_map + v_gv t_mov``.
    path : str or path-like, optional
        Write a PNG there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    b = boundary if boundary is not None else deadline_boundary(d_map_m, width_m, rho_m)
    ok = np.isfinite(b.radius_m)
    base = b.argmax_points_m[ok]
    n = len(t_mov_s)
    ncols = 2 if n > 1 else 1
    nrows = int(np.ceil(n / ncols))
    fig = new_figure(5.2 * ncols + 1.0, 5.4 * nrows)
    axes = np.atleast_1d(fig.subplots(nrows, ncols)).ravel()
    lim = 1.12 * b.max_radius_m
    cm = colormaps["cividis"]
    for ax, t in zip(axes, t_mov_s, strict=False):
        _shifted_panel(ax, b, base, t, rho_m, gv_speed_mps, n_moves, show_union, lim, cm)
    for ax in axes[n:]:
        ax.set_visible(False)
    sm = ScalarMappable(norm=Normalize(-1.0, 1.0), cmap=cm)
    fig.colorbar(
        sm,
        ax=list(axes[:n]),
        shrink=0.6,
        label="GV turn during $t_{mov}$ / largest turn (−1 left, +1 right)",
    )
    axes[0].legend(loc="upper left", fontsize=6)
    fig.suptitle(
        f"Possible deadlines shifted by $t_{{mov}}$ ($d_{{map}}$={d_map_m:g} m, w={width_m:g} m, "
        f"$\\rho$={rho_m:g} m, $v_{{gv}}$={gv_speed_mps:g} m/s); blue: minimum turning circles"
    )
    if path is not None:
        save_figure(fig, path, dpi=150)
    return fig


def _draw_bounds(ax: Axes, d_map_m: float, width_m: float, rho_m: float,
                 boundary: DeadlineBoundary | None, show_boundary: bool) -> float:
    """The arcs of the lower (4.4) and upper (4.7) bound, and the numeric boundary; ``r_D_bar``."""
    a = np.linspace(0.0, np.pi, 400)
    r_lo = r_lower(d_map_m, width_m, rho_m)
    r_up = r_upper(d_map_m, width_m)
    for r, style, label in ((r_lo, "k-", f"lower bound $r_D$ = {r_lo:.1f} m (4.4)"),
                            (r_up, "k--", f"upper bound $r_{{\\bar D}}$ = {r_up:.1f} m (4.7)")):
        ax.plot(r * np.cos(a), r * np.sin(a), style, lw=1.4, label=label)
    if show_boundary:
        b = boundary if boundary is not None else deadline_boundary(d_map_m, width_m, rho_m)
        ax.plot(
            *b.polyline().T,
            color=PURPLE,
            lw=1.2,
            label=(
                f"numeric boundary (forward min {b.forward_min_radius_m:.1f} m, "
                f"max {b.max_radius_m:.1f} m)"
            ),
        )
    return r_up


def plot_sampled_deadlines(
    d_map_m: float = PREDICTIVE_D_MAP_M,
    width_m: float = DEADLINE_WIDTH_M,
    rho_m: float = PREDICTIVE_RHO_M,
    *,
    n_paths: int = 5000,
    n_sample_paths: int = 10,
    n_segments: int = 4,
    per_path_limit: bool = True,
    seed: int | np.random.Generator | None = 0,
    boundary: DeadlineBoundary | None = None,
    show_boundary: bool = True,
    path: str | PathLike[str] | None = None,
) -> Figure:
    """Fig. 4.2: deadlines of random GV paths with the lower and upper bound arcs.

    Left and right deadline ends of ``n_paths`` random curvature-bounded paths
    (:func:`~aheadcover.kinematics.reachable.sample_random_paths`) in two colour-blind-safe colours,
    ``n_sample_paths`` of the paths, the arcs of radius ``r_D`` (4.4) and ``r_D_bar`` (4.7) in black
    and, optionally, the numeric outer boundary of the deadline set.

    Parameters
    ----------
    d_map_m, width_m, rho_m : float
        Map distance, deadline width and GV turning radius [m].
    n_paths : int
        Number of random paths (5000 in the thesis).
    n_sample_paths : int
        How many of them to draw.
    n_segments, per_path_limit
        Passed to :func:`~aheadcover.kinematics.reachable.sample_random_paths` (the thesis does not
        say how its paths were drawn; the defaults spread the end points over the whole set).
    seed : int or numpy.random.Generator or None
    boundary : DeadlineBoundary, optional
        Precomputed numeric boundary.
    show_boundary : bool
        Draw the numeric boundary.
    path : str or path-like, optional
        Write a PNG there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rp = sample_random_paths(
        n_paths,
        d_map_m,
        rho_m,
        seed,
        n_segments=n_segments,
        per_path_limit=per_path_limit,
        n_path_points=200,
    )
    left, right = deadline_endpoints(rp.end_poses, width_m)
    fig = new_figure(7.5, 8.4)
    ax = fig.add_subplot()
    ax.plot(left[:, 0], left[:, 1], ".", ms=1.5, color=ORANGE, label="left deadline ends")
    ax.plot(right[:, 0], right[:, 1], ".", ms=1.5, color=BLUE, label="right deadline ends")
    assert rp.paths is not None
    for k in range(min(n_sample_paths, n_paths)):
        ax.plot(*rp.paths[k].T, color=GREEN, lw=1.0, label="sample GV paths" if k == 0 else None)
    r_up = _draw_bounds(ax, d_map_m, width_m, rho_m, boundary, show_boundary)
    _turning_circles(ax, rho_m)
    lim = 1.05 * r_up
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"Deadlines of {n_paths} random GV paths ($d_{{map}}$={d_map_m:g} m, w={width_m:g} m, "
        f"$\\rho$={rho_m:g} m)"
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=2, fontsize=8, markerscale=6)
    if path is not None:
        save_figure(fig, path, dpi=150)
    return fig
