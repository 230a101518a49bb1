"""Figures of chapter 5.5 (Fig. 5.6–5.11, Table 5.1).

Per vertex bin, mean and 95 % CI per method (Fig. 5.6–5.11), the simulated / reward ratio
(Fig. 5.8) and Table 5.1 beside the thesis's numbers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from aheadcover.plotting.coverage import save_figure

#: Okabe–Ito colour and marker per method.
STYLE = {"optimal": ("#000000", "o"), "exact-dnc": ("#D55E00", "s"),
         "dnc30": ("#0072B2", "^"), "dnc50": ("#009E73", "D")}
LABELS = {"optimal": "Optimal", "exact-dnc": "ExactDnC", "dnc30": "DnC30", "dnc50": "DnC50"}
_ORDER = tuple(STYLE)


def _methods(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    present = {str(r["method"]) for r in rows}
    return [m for m in _ORDER if m in present] + sorted(present - set(_ORDER))


def _draw_binned(ax: Any, rows: Sequence[Mapping[str, Any]], dodge: float = 1.2) -> float:
    """Draw the method series; returns the floor the CIs were clipped at.

    The floor is 0 for data that cannot be negative, else -inf.
    """
    ms = _methods(rows)
    means = [r["mean"] for r in rows if r["mean"] is not None]
    floor = 0.0 if means and min(means) >= 0 else -float("inf")  # counts, times, distances
    for k, m in enumerate(ms):
        pts = sorted((r["vertices"], r["mean"], r["ci_lo"], r["ci_hi"]) for r in rows
                     if r["method"] == m and r["mean"] is not None)
        if not pts:
            continue
        off = (k - (len(ms) - 1) / 2) * dodge  # side by side, so the CIs do not hide each other
        x = [p[0] + off for p in pts]
        y = [p[1] for p in pts]
        err = [[p[1] - max(p[2], floor) for p in pts], [p[3] - p[1] for p in pts]]
        color, marker = STYLE.get(m, ("#666666", "."))
        ax.errorbar(x, y, yerr=err, color=color, marker=marker, ms=4, lw=1.2, capsize=2.5,
                    label=LABELS.get(m, m))
    return floor


def plot_binned(rows: Sequence[Mapping[str, Any]], *, ylabel: str, title: str,
                path: str | Path | None = None, logy: bool = False, hline: float | None = None,
                thesis: Mapping[str, Sequence[tuple[float, float]]] | None = None) -> str | None:
    """Mean and 95 % CI per method against the vertex count of the full graph.

    ``rows``: :func:`aheadcover.experiments.chapter5.binned` output. ``hline``: a dashed
    reference line (the time budget, ratio 1). ``thesis``: per method ``(vertices, value)``
    points of the thesis, drawn as hollow markers. Returns the path written (or None).
    """
    fig, ax = plt.subplots(figsize=(7.0, 4.5), constrained_layout=True)
    floor = _draw_binned(ax, rows)
    if thesis:
        for m, pts in thesis.items():
            color, marker = STYLE.get(m, ("#666666", "."))
            ax.plot([p[0] for p in pts], [p[1] for p in pts], ls=":", lw=0.8, color=color,
                    marker=marker, mfc="none", ms=5, label=f"{LABELS.get(m, m)} (thesis)")
    if hline is not None:
        ax.axhline(hline, color="#999999", ls="--", lw=1.0)
    if logy:  # the CI's lower end may be 0: start the axis below the smallest point
        ax.set_yscale("log")
        pos = [float(r["mean"]) for r in rows if r["mean"] is not None and r["mean"] > 0]
        pos += [float(p[1]) for pts in (thesis or {}).values() for p in pts if p[1] > 0]
        if pos:
            ax.set_ylim(0.5 * min(pos), 2.0 * max(pos))
    elif floor == 0.0:
        ax.set_ylim(bottom=0)
    ax.set_xlabel("vertices in the full graph G [-] (bins of 20)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if thesis else 1)
    return _save(fig, path)


def _save(fig: Any, path: str | Path | None) -> str | None:
    if path is None:
        plt.close(fig)
        return None
    save_figure(fig, path, dpi=140)
    plt.close(fig)
    return str(path)


def plot_fig_5_8(rows: Sequence[Mapping[str, Any]],
                 ratios: Mapping[str, Sequence[float | None]],
                 path: str | Path | None = None) -> str | None:
    """Fig. 5.8: simulated covered cells per vertex bin and the simulated / MILP reward ratio.

    Left: simulated covered cells per vertex bin. Right: the distribution of simulated / MILP
    reward per method; the band is the thesis's ±20 %.
    """
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.3), constrained_layout=True,
                                 gridspec_kw={"width_ratios": [3, 2]})
    _draw_binned(ax, rows)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("vertices in the full graph G [-] (bins of 20)")
    ax.set_ylabel("hidden cells covered in simulation [cells]")
    ax.set_title("Fig. 5.8: simulated coverage", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    data = [[float(x) for x in ratios.get(m, []) if x is not None] for m in _ORDER]
    keep = [i for i, d in enumerate(data) if d]
    if keep:
        bx.boxplot([data[i] for i in keep], tick_labels=[LABELS[_ORDER[i]] for i in keep],
                   whis=(5, 95))
    bx.axhspan(0.8, 1.2, color="#56B4E9", alpha=0.15, label="within 20 % (thesis)")
    bx.axhline(1.0, color="#999999", ls="--", lw=1.0)
    bx.set_ylabel("simulated covered / MILP reward [-]")
    bx.set_title("per trial (whiskers 5-95 %)", fontsize=9)
    bx.grid(alpha=0.3, axis="y")
    bx.legend(fontsize=7, loc="lower right")
    return _save(fig, path)


def plot_table_5_1(table: Sequence[Mapping[str, Any]], path: str | Path | None = None,
                   time_limit_s: float | None = None) -> str | None:
    """Table 5.1 as two panels: max subgraph variables (log) and solve time.

    Ours (solid) against the thesis (hollow, dotted; Gurobi, ``t_total = 1000 s``).
    ``time_limit_s``: our ``t_total`` [s], drawn as a dashed line.
    """
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.3), constrained_layout=True)
    for m in _ORDER:
        color, marker = STYLE[m]
        for a, key, unit in ((ax, "vars", ""), (bx, "time_s", "")):
            ours = [(r["vertices"], r[f"{m}_{key}"]) for r in table if r.get(f"{m}_{key}") is not None]
            th = [(r["vertices"], r[f"{m}_{key}_thesis"]) for r in table
                  if r.get(f"{m}_{key}_thesis") is not None]
            if ours:
                a.plot(*zip(*ours, strict=True), color=color, marker=marker, lw=1.2, ms=4,
                       label=f"{LABELS[m]}{unit}")
            if th:
                a.plot(*zip(*th, strict=True), color=color, marker=marker, mfc="none", ls=":",
                       lw=0.8, ms=5, label=f"{LABELS[m]} (thesis)")
    ax.set_yscale("log")
    ax.set_ylabel("max. variables in a subgraph [-]")
    # times span 0 (thesis, small graphs) to 1000 s: a symmetric log scale keeps both visible
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_ylabel("solve time [s] (log above 1 s)")
    for a in (ax, bx):
        a.set_xlabel("vertices in the full graph G [-] (bin centre)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=2)
    if time_limit_s is not None:
        bx.axhline(time_limit_s, color="#999999", ls="--", lw=1.0)
    ax.set_title("Table 5.1: Vars (bin means)", fontsize=9)
    bx.set_title("Table 5.1: Time (bin means; thesis: Gurobi, t_total = 1000 s"
                 + (f"; ours: {time_limit_s:g} s)" if time_limit_s else ")"), fontsize=9)
    return _save(fig, path)
