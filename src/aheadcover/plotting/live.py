"""Figure of a live replay: the live session's coverage beside the fixed schedule's, the margin.

Drawing only: :func:`plot_replay` takes a :class:`~aheadcover.live.replay.ReplayResult` and
draws the two coverage maps (both scored against the *actual* deadline) and, when the replay
took the session's risk, the margin and the cells at risk over time.
:func:`plot_unknown_replay` draws a replay with the route unknown (the arc policy): what the UAV
flew, beside what it was commanded when a UAV model flew it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from aheadcover.io.frame import LocalFrame
from aheadcover.live.replay import ReplayResult, UnknownReplayResult
from aheadcover.plotting.coverage import plot_coverage, save_figure

__all__ = ["plot_replay", "plot_unknown_replay"]


def plot_replay(result: ReplayResult, path: str | Path | None = None,
                frame: LocalFrame | None = None) -> Any:
    """Draw a replay (see the module docstring); write it to ``path`` if given. The Figure.

    With the run's WGS84 ``frame`` the maps carry longitude and latitude.
    """
    with_risk = bool(result.risk)
    fig = plt.figure(figsize=(13.0, 8.5 if with_risk else 6.0), constrained_layout=True)
    grid = fig.add_gridspec(2 if with_risk else 1, 2, height_ratios=[3, 1] if with_risk else [1])
    live, fixed = result.summary(), result.fixed.summary()
    plot_coverage(result.live, ax=fig.add_subplot(grid[0, 0]), frame=frame, title=(
        f"live: {100 * live['coverage_fraction']:.2f} % in time, UAV at most "
        f"{live['max_uav_gv_distance_m']:.0f} m from the GV"))
    plot_coverage(result.fixed, ax=fig.add_subplot(grid[0, 1]), frame=frame, title=(
        f"fixed schedule: {100 * fixed['coverage_fraction']:.2f} % in time, at most "
        f"{result.fixed_max_uav_gv_distance_m:.0f} m"))
    if with_risk:
        ax = fig.add_subplot(grid[1, :])
        t = np.array([r.t_s for r in result.risk])
        margin = np.array([r.margin_s for r in result.risk])
        ax.plot(t, np.where(np.isfinite(margin), margin, np.nan), color="#1b6ca8", lw=1.2,
                label="margin [s]")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("margin [s]")
        ax2 = ax.twinx()
        ax2.step(t, [r.cells_at_risk for r in result.risk], where="post", color="#d95f02",
                 lw=1.0, label="cells at risk")
        ax2.step(t, [r.cells_lost for r in result.risk], where="post", color="#7570b3", lw=1.0,
                 label="cells lost")
        ax2.set_ylabel("cells")
        most = max((max(r.cells_at_risk, r.cells_lost) for r in result.risk), default=0)
        ax2.set_ylim(0.0, max(1.05 * most, 1.0))  # counts: never below 0, whole numbers
        ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
        for e in result.events:
            if e.kind in ("off-route", "jump", "over-speed", "fix-gap", "range-hold"):
                ax.axvline(e.t_s, color="#e7298a", lw=0.6, ls=":")
        ax.set_title("the session's margin over time (dotted: GV off route, jumps, over its "
                     "bound, gaps, range holds)", fontsize=9)
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def plot_unknown_replay(result: UnknownReplayResult, path: str | Path | None = None,
                        frame: LocalFrame | None = None) -> Any:
    """Draw an unknown-route replay; write it to ``path`` if given. The Figure.

    With the run's WGS84 ``frame`` the maps carry longitude and latitude.

    The coverage map of what the UAV flew, and beside it the commanded plan's when a UAV model
    flew the commands (both against the actual deadline; the planner never saw the route).
    """
    panels = [(result.live, "flown" if result.commanded is not None else "live")]
    if result.commanded is not None:
        panels.append((result.commanded, "commanded"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 6.3),
                             constrained_layout=True, squeeze=False)
    for k, (ax, (res, name)) in enumerate(zip(axes[0], panels, strict=True)):
        s = res.summary()
        far = (f", UAV at most {result.max_uav_gv_distance_m:.0f} m from the GV" if k == 0
               else "")
        plot_coverage(res, ax=ax, frame=frame,
                      title=f"{name}: {100 * s['coverage_fraction']:.2f} % in time{far}")
    fig.suptitle("arc policy, route unknown (ch. 4), scored against the actual deadline",
                 fontsize=10)
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig
