"""Figures of chapter 3: coverage against speed (Fig. 3.6) and coverage maps (Fig. 3.7/3.8)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from aheadcover.plotting.coverage import plot_coverage, save_figure
from aheadcover.simulation.simulate import CoverageResult

#: Okabe–Ito colours, one per route type, with distinct markers.
STYLE = {"straight": ("#000000", "o"), "r200": ("#D55E00", "s"), "r400": ("#E69F00", "^"),
         "r600": ("#009E73", "v"), "r800": ("#56B4E9", "D"), "r1000": ("#0072B2", "P"),
         "random": ("#CC79A7", "X"), "spiral": ("#999999", "*")}


def plot_fig_3_6(rows: Sequence[dict[str, Any]], path: str | Path | None = None,
                 close: bool = False) -> Any:
    """Per cent of cells seen in time against UAV speed, one line per route type.

    ``close``: release the figure once written.
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.5), constrained_layout=True)
    routes = list(dict.fromkeys(r["route"] for r in rows))
    for name in routes:
        pts = sorted((r["uav_speed_mps"], 100 * r["coverage_fraction"]) for r in rows
                     if r["route"] == name)
        color, marker = STYLE.get(name, ("#333333", "."))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=color, marker=marker, ms=3.5,
                lw=1.2, label=name)
    ax.set_xlabel("UAV speed [m/s]")
    ax.set_ylabel("cells seen before they expire [%]")
    ax.set_title("Coverage against UAV speed (Conformal; v_gv = 5 m/s, w = 400 m, f = 100 m)",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="lower right")
    if path is not None:
        save_figure(fig, path, dpi=150)
    if close:
        plt.close(fig)
    return fig


def plot_min_speed_histogram(speeds: Sequence[float], thesis_mps: float,
                             path: str | Path) -> None:
    """Histogram of the minimum Conformal speeds of random routes (``min-speed-random`` sweep).

    The thesis's one random route is marked.
    """
    fig, ax = plt.subplots(figsize=(6.0, 4.0), constrained_layout=True)
    ax.hist(speeds, bins=min(30, max(5, len(speeds) // 5)), color="#4477aa")
    ax.axvline(thesis_mps, color="#cc3311", lw=1.2, label="thesis, one random route")
    ax.set_xlabel("minimum Conformal UAV speed [m/s]")
    ax.set_ylabel("random routes")
    ax.set_title(f"{len(speeds)} random routes (curvature ≤ 2/w)", fontsize=9)
    ax.legend(fontsize=8)
    save_figure(fig, path, dpi=150)
    plt.close(fig)


def plot_coverage_grid(results: Sequence[CoverageResult], ncols: int,
                       labels: Sequence[str] | None = None,
                       path: str | Path | None = None) -> Any:
    """Coverage maps (dark = seen in time, light = expired, orange = never seen) in a grid."""
    n = len(results)
    nrows = (n + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.9 * nrows),
                             constrained_layout=True, squeeze=False)
    names = list(labels) if labels is not None else [""] * n
    for ax, res, label in zip(axes.ravel(), results, names, strict=False):
        s = res.summary()
        plot_coverage(res, ax=ax, show_plan=False,
                      title=f"{label + ', ' if label else ''}{s['uav_speed_mps']:g} m/s: "
                            f"{100 * s['coverage_fraction']:.1f} % seen in time")
        ax.legend().remove()
    fig.suptitle("dark: seen in time · light: expired · orange: never seen", fontsize=9)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if path is not None:
        save_figure(fig, path, dpi=130)
    return fig
