"""How much shorter could one arc's tooth pairs of the trimmed plan be? (timing ignored)

``docs/planners.md`` ("Session 5"). The trimmed planner credits each lateral band only to the
*last* swath that spanned it. This measures what that costs on r200: take the planner's plan,
keep every other segment fixed, and move the four tips of one arc's two tooth pairs towards the
rim (the connection between the tips of a pair stays a straight line, so it may become a
diagonal) as long as every 2 m cell is still inside *some* swath — of any traversal or transit
(shapely: each segment buffered by f/2 with square caps, the heading-aligned footprint swept).
Coordinate descent over the four cuts (single and pairwise moves, steps 40 → 5 m).

    .venv/bin/python benchmarks/trimmed_tip_slack.py

Session 5 (r200, trim step f/6): the arc's pairs 1 022 m → 822 m with every cell still seen —
a bound on what union-aware depth choices could save, not a plan (no deadline is checked, and
the other arcs are left as they are). About 30 s.
"""

from __future__ import annotations

import itertools

import numpy as np
import shapely

from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.plans.trimmed import TrimmedPlanner
from aheadcover.simulation.raster import rasterize

#: Commitment indices of one arc of r200's plan: in-tooth, connection, out-tooth, rim transit,
#: in-tooth, connection, out-tooth (the periodic part, s ≈ 920–1170 m).
_ARC = (16, 17, 18, 19, 20, 21, 22)


def _swath(points: np.ndarray, half_f: float) -> shapely.Geometry:
    return shapely.LineString(points).buffer(half_f, cap_style="square", join_style="mitre")


def main() -> None:
    c = planner_corridor("r200")
    half_f = 0.5 * c.footprint_m
    pl = TrimmedPlanner()
    com = pl.commitments(c)
    assert [com[i].label for i in _ARC] == ["traversal", "transit"] * 3 + ["traversal"]
    ras = rasterize(c, 2.0)
    x, y = ras.x, ras.y
    cover = np.array([shapely.contains_xy(_swath(m.segment.position(m.segment.sample(1.0)),
                                                 half_f), x, y) for m in com], dtype=np.int16)
    assert cover.sum(0).min() > 0, "the plan itself leaves a cell unseen"
    i1, _c1, o1, rim, i2, _c2, o2 = _ARC
    others = cover.sum(0) - cover[list(_ARC)].sum(0) + cover[rim]

    def ends(k: int) -> tuple[np.ndarray, np.ndarray]:
        g = com[k].segment
        return g.position(np.array([0.0]))[0], g.position(np.array([g.total_length]))[0]

    (a1, t1), (t2, b2), (a3, t3), (t4, b4) = ends(i1), ends(o1), ends(i2), ends(o2)
    tips = [t1, t2, t3, t4]
    rims = [a1, b2, a3, b4]
    dirs = [(r - t) / np.linalg.norm(r - t) for r, t in zip(rims, tips, strict=True)]

    def layout(cuts: list[float]) -> tuple[float, list[np.ndarray]]:
        tp = [t + cut * d for t, cut, d in zip(tips, cuts, dirs, strict=True)]
        paths = [np.array([a1, tp[0], tp[1], b2]), np.array([a3, tp[2], tp[3], b4])]
        return float(sum(np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in paths)), paths

    def covers(cuts: list[float]) -> bool:
        _length, paths = layout(cuts)
        seen = others + sum(shapely.contains_xy(_swath(p, half_f), x, y) for p in paths)
        return bool(seen.min() > 0)

    cuts = [0.0] * 4
    base = layout(cuts)[0]
    for step in (40.0, 20.0, 10.0, 5.0):
        improved = True
        while improved:
            improved = False
            moves = [{i: s} for i in range(4) for s in (step, -step)]
            moves += [{i: si, j: sj} for i, j in itertools.combinations(range(4), 2)
                      for si, sj in itertools.product((step, -step), repeat=2)]
            for mv in moves:
                trial = [max(0.0, cut + mv.get(i, 0.0)) for i, cut in enumerate(cuts)]
                if layout(trial)[0] < layout(cuts)[0] - 1e-6 and covers(trial):
                    cuts, improved = trial, True
        print(f"step {step:4.0f} m: tip cuts {cuts} m, pairs {layout(cuts)[0]:.0f} m "
              f"(plan's: {base:.0f} m)", flush=True)


if __name__ == "__main__":
    main()
