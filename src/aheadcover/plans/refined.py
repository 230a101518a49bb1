"""Trimmed plans with tooth tips raised against the union of swaths, online (issue 3).

:class:`~aheadcover.plans.trimmed.TrimmedPlanner` credits each lateral band of the
corridor to the *last* traversal whose swath spans it, so on tight curves its teeth reach
deeper than the union of all swaths needs (``docs/planners.md``, "Session 5": on the r200
route the same teeth with their tips moved towards the rim still see every cell). This
planner flies the trimmed plan and, where the UAV turns at the tip of a *tooth pair*
(a traversal ending inside the corridor, a straight connection, a traversal starting
inside it), decides *at that moment* whether it can turn earlier:

* The UAV flies tooth ``A`` towards its tip. At a point ``dA`` short of the tip (time
  ``t``), it knows the route up to ``s_D(t) + lookahead`` and therefore every segment of
  the trimmed plan whose information lies within that window (indices ``<= J``). It may
  turn there, towards a point ``dB`` short of the tip of tooth ``B``, when every point
  that the old tooth tips and connection saw in time is still seen in time — by the new
  connection and shortened teeth, or by a known segment (before ``A``, or after ``B`` up
  to ``J``) — and a turn deeper down does not look cheaper with what is known at ``t``.
  Going on is always safe: the trimmed plan's own tip is valid.
* *Seen in time* is the simulator's footprint test (:func:`~aheadcover.geometry.footprint.first_contact`)
  on a grid of ``sample_m`` spacing, with margins: a point counts as needing cover
  when the old geometry's footprint *widened* by ``m = sample_m/√2`` reached it, and as
  covered only when a footprint *narrowed* by ``m`` does, by ``time_margin_s`` before its
  expiry; every point of the plane then lies within ``m`` of a grid point, so what the old
  plan saw stays seen. Expiry times come from the corridor's sweep, and only for points
  that a known normal reaches; any other point gets the deadline time of the window's
  end, a lower bound on its true expiry (once the whole route is known, points outside the
  corridor no longer count). The grid covers the old swaths padded by ``f/2·√2``: at a
  turn of the path the heading-aligned square reaches that far.
* The later segments start earlier by the distance the cut saves (up to the slack before
  their own information arrives), which the test uses: it is the UAV's own decision.
* Cuts are ranked by flight length (optionally plus ``debt_weight`` times the area that
  only *later* segments cover, divided by ``f``: a cut that leans on the next teeth leaves
  them less to give; measured no better, so off by default — docs/planners.md, "Session 6").

The connection's information (``info_s``) becomes the window end the decision used, so
:func:`~aheadcover.plans.base.timed_plan`'s rule holds: no segment starts before its
information exists, and the refinement never introduces waiting. Unlike the trimmed
plan, the refined plan depends on the UAV speed (the decision instants and the
deadlines do).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import check_nonnegative, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.footprint import first_contact
from aheadcover.geometry.path import ArcPath
from aheadcover.plans.base import (
    Commitment,
    CorridorPlanner,
    RouteWindow,
    info_time_s,
    timed_plan,
)
from aheadcover.plans.plan import Plan
from aheadcover.plans.trimmed import TrimmedPlanner

FloatArray = NDArray[np.float64]
#: per sample point: needs cover; seen in time by segments before A; by known ones after B
_Need = tuple[NDArray[np.bool_], FloatArray, FloatArray]


def schedule(segments: list[ArcPath], info_s: list[float], corridor: Corridor, speed_mps: float,
             lookahead_m: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Start times, cumulative information and earliest starts of segments flown back to back.

    As :meth:`Plan.from_segments` with :func:`~aheadcover.plans.base.timed_plan`'s earliest
    starts: segment ``i`` starts at the later of the previous end and the time its
    (cumulative) information exists.
    """
    cum = np.maximum.accumulate(np.asarray(info_s, dtype=float))
    earliest = info_time_s(corridor, cum, lookahead_m)
    starts = np.empty(len(segments))
    t = 0.0
    for i, seg in enumerate(segments):
        t = max(t, float(earliest[i]))
        starts[i] = t
        t += seg.total_length / speed_mps
    return starts, cum, earliest


def seen_times(px: FloatArray, py: FloatArray, segments: list[ArcPath], which: range | list[int],
               starts: FloatArray, speed_mps: float, half_m: float) -> FloatArray:
    """Earliest time [s] a square footprint flown along the segments ``which`` contains each point.

    The footprint has half-side ``half_m`` [m]; the segments start at ``starts`` [s]. ``inf``
    where none does.
    """
    best = np.full(px.shape, np.inf)
    if px.size == 0:
        return best
    x_lo, x_hi, y_lo, y_hi = px.min(), px.max(), py.min(), py.max()
    for i in which:
        seg = segments[i]
        t0 = starts[i] + seg.s0 / speed_mps
        for j in range(seg.n_pieces):
            x0, y0, h0 = seg.x0[j], seg.y0[j], seg.heading0[j]
            k, length = seg.curvature[j], seg.length[j]
            reach = length + half_m * np.sqrt(2.0) + 1.0  # covers the swath, caps and arcs
            if (x0 + reach < x_lo or x0 - reach > x_hi or y0 + reach < y_lo
                    or y0 - reach > y_hi):
                continue
            sel = np.flatnonzero((np.abs(px - x0) <= reach) & (np.abs(py - y0) <= reach))
            if sel.size == 0:
                continue
            n = sel.size
            tau = first_contact(px[sel], py[sel], np.full(n, x0), np.full(n, y0), np.full(n, h0),
                                np.full(n, k), np.full(n, length), half_m, speed_mps)
            t = np.where(np.isnan(tau), np.inf, t0[j] + tau)
            best[sel] = np.minimum(best[sel], t)
    return best


#: The decision lag of refined plans flown live [s] (``replay``, ``live``). On Table 3.1's r200
#: (5 m cells, 99.5 %) the minimum speed is 23.83 / 23.91 / 24.10 / 24.22 m/s at a lag of
#: 0 / 1 / 2 / 3 s (trimmed 24.77). Live at that speed on σ = 3 m fixes at 1 Hz, 0 and 1 s lost
#: 0.15–0.5 % of the cells the same plan flown on schedule saw; 2 s nothing, but with 10 % of the
#: fixes dropped too up to 0.07 % on r400, r600, spiral; 3 s nothing there (docs/planners.md,
#: "Refined, live").
LIVE_DECISION_LAG_S = 3.0


def cut_grid(length_m: float, sample_m: float, step_m: float) -> FloatArray:
    """Distances short of a tooth's tip [m] where the UAV may turn, in the order it meets them."""
    max_a = length_m - sample_m
    if max_a <= 0:
        return np.zeros(0)
    return np.arange(np.floor(max_a / step_m) * step_m, -1e-9, -step_m)


def known_on_tooth(corridor: Corridor, start_s: float, length_m: float, da_m: float,
                   speed_mps: float, lookahead_m: float, lag_s: float = 0.0) -> float:
    """Route known [m] ``lag_s`` before a tooth's UAV is ``da_m`` short of the tip.

    The UAV started the tooth at ``start_s`` and flies it at ``speed_mps``.
    """
    t_turn = start_s + (length_m - da_m) / speed_mps - lag_s
    return float(corridor.deadline_s(t_turn)) + lookahead_m


def _ends(seg: ArcPath) -> tuple[FloatArray, FloatArray]:
    return seg.position(np.array([0.0]))[0], seg.position(np.array([seg.total_length]))[0]


def _is_line(seg: ArcPath) -> bool:
    return seg.n_pieces == 1 and float(seg.curvature[0]) == 0.0


@dataclass(frozen=True)
class Cut:
    """How much shorter a tooth pair is flown: ``a_m`` off tooth A's tip, ``b_m`` off B's."""

    connection: int  #: index of the connection segment (A = connection − 1, B = connection + 1)
    a_m: float
    b_m: float
    saved_m: float
    known_m: float  #: route known at the decision instant (the connection's ``info_s``) [m]


class RefinedPlanner(CorridorPlanner):
    """The trimmed plan with tooth-pair tips raised online against the union of swaths.

    Parameters
    ----------
    start_side, trim_step_m, lookahead_m
        As :class:`~aheadcover.plans.trimmed.TrimmedPlanner` (whose plan is refined).
    sample_m : float
        Spacing of the points the coverage test checks [m]; the footprint margin is
        ``sample_m/√2``. Default 1.
    cut_step_m : float
        Spacing of the points along tooth A where the UAV considers turning [m]; default 2.
    time_margin_s : float
        A point counts as covered only this long before its expiry [s]; default 0.1.
    debt_weight : float
        Weight of the area only later segments cover, in metres of flight per ``f`` of
        area, when cuts are ranked; default 0 (length alone: no weight tried did better,
        docs/planners.md, "Session 6").
    decision_lag_s : float
        The UAV decides at each point of tooth A with the route known this long before it
        gets there on schedule [s]; default 0 (offline: the route of the very instant).
        Live (:class:`RefinedRun`), the route arrives with the fixes and in window steps,
        late by up to a fix period and a step (more through a GPS filter), and a decision
        needing the route of the very instant holds the UAV back at every point of every
        tooth: the live commands use :data:`LIVE_DECISION_LAG_S`.

    The plan's :attr:`~aheadcover.plans.plan.Plan.info` holds its ``"cuts"`` (a tuple of
    :class:`Cut`).
    """

    name = "refined"

    def __init__(self, start_side: str = "left", trim_step_m: float | None = None,
                 lookahead_m: float | None = None, sample_m: float = 1.0,
                 cut_step_m: float = 2.0, time_margin_s: float = 0.1,
                 debt_weight: float = 0.0, decision_lag_s: float = 0.0) -> None:
        super().__init__(start_side, lookahead_m)
        self.trimmed = TrimmedPlanner(start_side=start_side, trim_step_m=trim_step_m,
                                      lookahead_m=lookahead_m)
        self.sample_m = check_positive("sample spacing", sample_m)
        self.cut_step_m = check_positive("cut step", cut_step_m)
        self.decision_lag_s = check_nonnegative("decision lag", decision_lag_s)
        self.time_margin_s = check_nonnegative("time margin", time_margin_s)
        self.debt_weight = check_nonnegative("debt weight", debt_weight)

    # ---------------------------------------------------------------- Planner API
    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None,
                       *, base: Sequence[Commitment] | None = None) -> Callable[[float], Plan]:
        """The plan at any speed: the trimmed plan is computed once, the cuts at each speed.

        The cuts depend on the speed (the decision instants and the deadlines do). ``base``:
        :attr:`trimmed`'s commitments over ``corridor``, if the caller has them already.
        """
        if corridor.footprint_m >= corridor.width_m:
            return self.trimmed.plans_by_speed(corridor, progress)
        lookahead = self.default_lookahead_m(corridor)
        if base is None:
            base = self.trimmed.commitments(
                corridor, None if progress is None else (lambda x: progress(0.8 * x)))
        trimmed = list(base)
        cache: dict[Any, tuple[FloatArray, ...]] = {}  # the tooth pairs' geometry, any speed

        def at(uav_speed_mps: float) -> Plan:
            v = check_positive("UAV speed", uav_speed_mps)
            commits, cuts = self.refine(trimmed, corridor, v, progress, cache=cache)
            return timed_plan(commits, corridor, v, lookahead, self.name,
                              info={"cuts": tuple(cuts)})

        return at

    def for_live(self) -> RefinedPlanner:
        """The planner with a decision lag of at least :data:`LIVE_DECISION_LAG_S`.

        Its offline plans are the ones a live session flies with it.
        """
        if self.decision_lag_s >= LIVE_DECISION_LAG_S:
            return self
        out = copy.copy(self)
        out.decision_lag_s = LIVE_DECISION_LAG_S
        return out

    def start_at(self, corridor: Corridor, uav_speed_mps: float) -> RefinedRun:
        """A new online plan over ``corridor`` at ``uav_speed_mps`` [m/s] (:class:`RefinedRun`).

        Unlike a window planner's run, it depends on the UAV speed (the decision instants do).
        """
        return RefinedRun(self, corridor, uav_speed_mps)

    def commitments(self, corridor: Corridor, uav_speed_mps: float,
                    progress: Callable[[float], None] | None = None) -> list[Commitment]:
        """The trimmed planner's commitments with the tooth pairs cut for ``uav_speed_mps``."""
        base = self.trimmed.commitments(
            corridor, None if progress is None else (lambda x: progress(0.8 * x)))
        return self.refine(base, corridor, uav_speed_mps, progress)[0]

    def refine(self, base: Sequence[Commitment], corridor: Corridor, uav_speed_mps: float,
               progress: Callable[[float], None] | None = None, *,
               cache: dict[Any, tuple[FloatArray, ...]] | None = None
               ) -> tuple[list[Commitment], list[Cut]]:
        """``base`` (the trimmed commitments) with its tooth pairs cut, and the cuts made.

        ``cache``: where the tooth pairs' speed-independent geometry is kept between calls.
        """
        v = check_positive("UAV speed", uav_speed_mps)
        lookahead = self.default_lookahead_m(corridor)
        segs = [c.segment for c in base]
        info = [float(c.info_s) for c in base]
        labels = [c.label for c in base]
        cuts: list[Cut] = []
        for c in range(1, len(segs) - 1):
            if progress is not None:
                progress(0.8 + 0.2 * c / len(segs))
            if not (labels[c] == "transit" and labels[c - 1] == labels[c + 1] == "traversal"
                    and _is_line(segs[c - 1]) and _is_line(segs[c]) and _is_line(segs[c + 1])):
                continue
            cut = _ToothPair(self, segs, info, c, corridor, v, lookahead, cache).decide()
            if cut is None:
                continue
            a, b = c - 1, c + 1
            A0, A1 = _ends(segs[a])
            B0, B1 = _ends(segs[b])
            a1 = A1 + cut.a_m * (A0 - A1) / segs[a].total_length
            b0 = B0 + cut.b_m * (B1 - B0) / segs[b].total_length
            segs[a], segs[c], segs[b] = ArcPath.line(A0, a1), ArcPath.line(a1, b0), ArcPath.line(b0, B1)
            info[c] = max(info[c], cut.known_m)
            info[b] = max(info[b], info[c])
            cuts.append(cut)
        if progress is not None:
            progress(1.0)
        return ([Commitment(s, lab, i, cm.route_s)
                 for s, lab, i, cm in zip(segs, labels, info, base, strict=True)], cuts)


class _ToothPair:
    """The decision the UAV makes at the tip of the tooth pair around connection ``c``.

    ``A = c − 1`` and ``B = c + 1`` are the two teeth; :meth:`decide` returns the cut, or None
    (the module docstring gives the rules).
    """

    def __init__(self, planner: RefinedPlanner, segs: list[ArcPath], info: list[float], c: int,
                 corridor: Corridor, v: float, lookahead: float,
                 cache: dict[Any, tuple[FloatArray, ...]] | None = None) -> None:
        self.cache = cache
        self.segs, self.c, self.corridor, self.v, self.lookahead = segs, c, corridor, v, lookahead
        self.f = f = corridor.footprint_m
        self.d = d = planner.sample_m
        self.m = d / np.sqrt(2.0) + 1e-6
        self.h_in, self.h_out = 0.5 * f - self.m, 0.5 * f + self.m
        self.tm = planner.time_margin_s
        self.debt_weight = planner.debt_weight
        self.cut_step_m = planner.cut_step_m
        self.lag_s = planner.decision_lag_s
        self.a, self.b = c - 1, c + 1
        self.starts, self.cum, self.earliest = schedule(segs, info, corridor, v, lookahead)
        self.A0, self.A1 = _ends(segs[self.a])
        self.B0, self.B1 = _ends(segs[self.b])
        self.LA, self.LB = segs[self.a].total_length, segs[self.b].total_length
        # from each tip towards the rim
        self.uA, self.uB = (self.A0 - self.A1) / self.LA, (self.B1 - self.B0) / self.LB
        self.max_a, self.max_b = self.LA - d, self.LB - d
        self.info = info
        # the points along A where the UAV may turn, from the rim: shallow cuts come first
        self.grid = cut_grid(self.LA, d, self.cut_step_m)
        self.base_cost = self.cost(0.0, 0.0)
        self.states: dict[int, tuple[FloatArray, FloatArray, FloatArray, float]] = {}
        self._before: tuple[FloatArray, FloatArray] | None = None
        self._after: dict[int, tuple[FloatArray, FloatArray, float]] = {}
        self.scores: dict[tuple[int, float], tuple[float, float | None]] = {}

    def decide(self) -> Cut | None:
        """The cut made at this tooth pair, or None (the UAV flies the trimmed tips)."""
        if not self.decidable():
            return None
        for i in range(len(self.grid)):
            cut = self.decide_at(i)
            if cut is not None:
                return cut
        return None

    def decidable(self) -> bool:
        """Whether any cut is possible (both teeth long enough, points to check)."""
        return self.max_a > 0 and self.max_b > 0 and self._sample()

    def sync(self) -> None:
        """Take in segments appended to the plan since (a run made online grows it)."""
        if len(self.starts) != len(self.segs):
            self.starts, self.cum, self.earliest = schedule(self.segs, self.info, self.corridor,
                                                            self.v, self.lookahead)

    def decide_at(self, i: int) -> Cut | None:
        """The cut the UAV makes at grid point ``i`` of A, if it turns there (else None).

        It knows the route up to :func:`known_at` ``(i)`` (and the segments made from it).
        """
        L = self.corridor.length_m
        da = float(self.grid[i])
        known = self.known_at(i)
        st = self._state(np.inf if known >= L else known)
        if st is None:
            return None
        J, E, S, slack = st
        score, db = self._best_for(J, da, E, S, slack)
        if db is None:
            return None
        # a turn deeper down that looks cheaper with what is known now: fly on (the first one
        # found decides; all are scored only when the turn here is taken)
        if any(self._best_for(J, float(x), E, S, slack)[0] < score - 1e-9
               for x in self.grid[i + 1:]):
            return None
        return Cut(self.c, da, db, self.base_cost - self.cost(da, db), min(known, L))

    def known_at(self, i: int) -> float:
        """Route known [m] when the UAV, on schedule, reaches grid point ``i`` of A."""
        return known_on_tooth(self.corridor, float(self.starts[self.a]), self.LA,
                              float(self.grid[i]), self.v, self.lookahead, self.lag_s)

    def _sample(self) -> bool:
        """The grid points a cut could uncover, with their old seen times and expiries.

        Grid points around the three old swaths (a heading-aligned square reaches ``h·√2``
        from its centre at a corner of the path). False if there are none.
        """
        segs, a, c, b = self.segs, self.a, self.c, self.b
        h_in, v = self.h_in, self.v
        key = (tuple(float(q) for i in (a, c, b) for e in _ends(segs[i]) for q in e),
               self.d, self.h_out)
        geo = self.cache.get(key) if self.cache is not None else None
        if geo is None:
            geo = self._geometry()
            if self.cache is not None:
                self.cache[key] = geo
        if geo[0].size == 0:
            return False
        X, Y, self.in_c, alA, acA, alB, acB, self.s_star = geo
        self.X, self.Y = X, Y
        self.alA, self.acA, self.alB, self.acB = alA, acA, alB, acB
        self.t_old = seen_times(X, Y, segs, [a, c, b], self.starts, v, self.h_out)
        self.expiry = self.corridor.time_of_deadline_at(self.s_star)  # inf outside the corridor
        # tooth A (flown rim -> tip) and B (tip -> rim), narrowed, as closed forms
        self.tA = self.starts[a] + (self.LA - np.minimum(self.LA, alA + h_in)) / v
        self.okA = (acA <= h_in) & (alA <= self.LA + h_in)
        self.okB = (acB <= h_in) & (alB <= self.LB + h_in)
        return True

    def _geometry(self) -> tuple[FloatArray, ...]:
        """The sample points and what of them depends on the pair's geometry alone.

        ``X, Y``, in the old connection's swath, along/across A's tip and B's, and the
        corridor's sweep ``s*`` (the same at every UAV speed: :meth:`_sample` caches it).
        """
        segs, a, c, b, d, m, f = self.segs, self.a, self.c, self.b, self.d, self.m, self.f
        h_out = self.h_out
        pts = np.concatenate([segs[i].position(segs[i].sample(2.0)) for i in (a, c, b)])
        pad = h_out * np.sqrt(2.0) + d
        lo = np.floor((pts.min(0) - pad) / d) * d
        hi = np.ceil((pts.max(0) + pad) / d) * d
        gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 0.5 * d, d), np.arange(lo[1], hi[1] + 0.5 * d, d))
        X, Y = gx.ravel(), gy.ravel()

        def frame(P: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
            rx, ry = X - P[0], Y - P[1]
            return rx * u[0] + ry * u[1], np.abs(-rx * u[1] + ry * u[0])

        alA, acA = frame(self.A1, self.uA)
        alB, acB = frame(self.B0, self.uB)
        # seen at all by the old connection (its timing does not matter here)
        in_c = np.isfinite(seen_times(X, Y, segs, [c], np.zeros(len(segs)), 1.0, h_out))
        keep = (in_c | ((acA <= h_out) & (alA >= -h_out) & (alA <= self.max_a - 0.5 * f + m))
                | ((acB <= h_out) & (alB >= -h_out) & (alB <= self.max_b - 0.5 * f + m)))
        X, Y, alA, acA, alB, acB, in_c = (q[keep] for q in (X, Y, alA, acA, alB, acB, in_c))
        s_star = (self.corridor.sweep(np.column_stack([X, Y]))[0] if X.size
                  else np.zeros(0))
        return X, Y, in_c, alA, acA, alB, acB, s_star

    def conn_len(self, da: float, db: float) -> float:
        """Length of the connection from ``da`` short of A's tip to ``db`` short of B's [m]."""
        return float(np.hypot(*((self.B0 + db * self.uB) - (self.A1 + da * self.uA))))

    def cost(self, da: float, db: float) -> float:
        """Flight over the pair with the cut ``(da, db)`` [m]."""
        return (self.LA - da) + (self.LB - db) + self.conn_len(da, db)

    def _state(self, known: float) -> tuple[int, FloatArray, _Need, float] | None:
        """What the UAV knows with the route known up to ``known`` [m].

        The last known segment, the expiries, the points needing cover, and the slack of the
        later segments.
        """
        J = int(np.searchsorted(self.cum, known + 1e-9, side="right")) - 1
        if J < self.b:
            return None
        X, Y, segs, starts, v = self.X, self.Y, self.segs, self.starts, self.v
        # unknown points expire no earlier than the window's end; once the whole route is
        # known, points outside the corridor (s* = inf) never matter
        if known >= self.corridor.length_m:
            E = np.where(np.isfinite(self.s_star), self.expiry, -np.inf)
        else:
            E = np.where(self.s_star <= known, self.expiry,
                         float(self.corridor.time_of_deadline_at(np.array(known))))
        if J not in self.states:
            if self._before is None:  # the segments before A: the same for every J
                before = range(self.a)
                self._before = (seen_times(X, Y, segs, before, starts, v, self.h_out),
                                seen_times(X, Y, segs, before, starts, v, self.h_in))
            # the known segments after B, from the largest J seen below this one on
            lower = [j for j in self._after if j < J]
            j0 = max(lower, default=self.b)
            if j0 > self.b:
                a_out, a_in, slack = self._after[j0]
            else:
                a_out, a_in, slack = np.full(X.shape, np.inf), np.full(X.shape, np.inf), np.inf
            new = range(j0 + 1, J + 1)
            a_out = np.minimum(a_out, seen_times(X, Y, segs, new, starts, v, self.h_out))
            a_in = np.minimum(a_in, seen_times(X, Y, segs, new, starts, v, self.h_in))
            slack = min([slack, *(float(starts[j] - self.earliest[j]) for j in new)])
            self._after[J] = (a_out, a_in, slack)
            b_out, b_in = self._before
            self.states[J] = (np.minimum(b_out, a_out), b_in, a_in, float(slack))
        t_out, t_bef, t_aft, slack = self.states[J]
        needed = np.minimum(self.t_old, t_out) <= E + self.tm
        return J, E, (needed, t_bef, t_aft), slack

    def _check(self, da: float, db: float, E: FloatArray, S: _Need,
               slack: float) -> tuple[bool, int]:
        """Does the cut keep every needed point seen in time; how many only later segments see."""
        f, m, h_in, h_out, v = self.f, self.m, self.h_in, self.h_out, self.v
        alA, acA, alB, acB = self.alA, self.acA, self.alB, self.acB
        needed, t_bef, t_aft = S
        shift = min(max(0.0, self.base_cost - self.cost(da, db)) / v, slack)
        zone = (self.in_c | ((acA <= h_out) & (alA >= -h_out) & (alA <= da - 0.5 * f + m))
                | ((acB <= h_out) & (alB >= -h_out) & (alB <= db - 0.5 * f + m)))
        due = E - self.tm
        by_before = t_bef <= due
        by_after = t_aft - shift <= due
        req = np.flatnonzero(needed & zone & ~by_before & ~by_after)
        debt = int(np.count_nonzero(needed & zone & ~by_before & by_after))
        if req.size == 0:
            return True, debt
        t_c = self.starts[self.a] + (self.LA - da) / v
        lc = self.conn_len(da, db)
        t_b = t_c + lc / v
        seen = self.okA[req] & (alA[req] >= da - h_in) & (self.tA[req] <= due[req])
        seen |= self.okB[req] & (alB[req] >= db - h_in) & (
            t_b + (np.maximum(db, alB[req] - h_in) - db) / v <= due[req])
        rest = req[~seen]
        if rest.size == 0:
            return True, debt
        if lc < 1e-6:
            return False, debt
        a1, b0 = self.A1 + da * self.uA, self.B0 + db * self.uB
        n = rest.size
        tau = first_contact(self.X[rest], self.Y[rest], np.full(n, a1[0]), np.full(n, a1[1]),
                            np.full(n, np.arctan2(b0[1] - a1[1], b0[0] - a1[0])),
                            np.zeros(n), np.full(n, lc), h_in, v)
        return bool(np.all(~np.isnan(tau) & (t_c + tau <= due[rest]))), debt

    def _best_for(self, J: int, da: float, E: FloatArray, S: _Need,
                  slack: float) -> tuple[float, float | None]:
        """Score and the largest passing cut of B (cost falls with it; bisection)."""
        key = (J, da)
        if key in self.scores:
            return self.scores[key]
        d, max_b = self.d, self.max_b
        db: float | None = None
        if self._check(da, 0.0, E, S, slack)[0]:
            if self._check(da, max_b, E, S, slack)[0]:
                db = max_b
            else:
                lo_, hi_ = 0.0, max_b
                while hi_ - lo_ > d:
                    mid = 0.5 * (lo_ + hi_)
                    if self._check(da, mid, E, S, slack)[0]:
                        lo_ = mid
                    else:
                        hi_ = mid
                db = lo_
        if db is None or self.cost(da, db) >= self.base_cost - 1e-6:
            self.scores[key] = (np.inf, None)
        else:
            debt = self._check(da, db, E, S, slack)[1] if self.debt_weight > 0 else 0
            self.scores[key] = (self.cost(da, db) + self.debt_weight * debt * d * d / self.f, db)
        return self.scores[key]


class RefinedRun:
    """The refined plan made online, at one UAV speed: an :class:`~aheadcover.plans.base.OnlineRun`.

    The trimmed run makes its commitments as the window advances; this run passes them on,
    except tooth ``A`` of a tooth pair (line traversal, line connection, line traversal),
    which it gives in pieces between the grid points where the UAV may turn
    (:func:`cut_grid`). The piece after grid point ``i`` needs the route known when the UAV
    *on the schedule of* ``corridor`` reaches that point, less the planner's
    ``decision_lag_s`` (:func:`known_on_tooth`): the decision there
    (:meth:`_ToothPair.decide_at`) is made with that knowledge and no more —
    turn (the shortened connection and tooth ``B``) or fly on. Driven over the corridor by
    :func:`~aheadcover.plans.base.collect_commitments`, the run therefore gives the offline
    :meth:`RefinedPlanner.refine` plan, A's pieces joined; run live
    (:class:`~aheadcover.live.session.LiveSession`, with ``corridor`` at the GV's speed
    bound), a UAV that reaches a grid point before the route it needs is known waits there,
    which delays it no more than the deadline is delayed from the bound's schedule.
    """

    def __init__(self, planner: RefinedPlanner, corridor: Corridor, uav_speed_mps: float) -> None:
        self.planner, self.corridor = planner, corridor
        self.v = check_positive("UAV speed", uav_speed_mps)
        self.lookahead = planner.default_lookahead_m(corridor)
        self._base = planner.trimmed.start(corridor)
        self.step_m: float = self._base.step_m
        self.segs: list[ArcPath] = []
        self.info: list[float] = []
        self.labels: list[str] = []
        self.route_s: list[float | None] = []
        self.cuts: list[Cut] = []
        self._next = 0  # the first segment not given on in full
        self._tooth: _Tooth | None = None  # tooth A being given in pieces

    def update(self, window: RouteWindow) -> list[Commitment]:
        """New commitments for the current window (pieces of tooth A included)."""
        for cm in self._base.update(window):
            self.segs.append(cm.segment)
            self.info.append(float(cm.info_s))
            self.labels.append(cm.label)
            self.route_s.append(cm.route_s)
        known = np.inf if window.is_complete else window.known_m
        out: list[Commitment] = []
        while self._next < len(self.segs):
            i = self._next
            if self._tooth is None:
                if not (self.labels[i] == "traversal" and _is_line(self.segs[i])
                        and self.corridor.footprint_m < self.corridor.width_m):
                    out.append(self._commit(i, self.segs[i], self.info[i]))
                    self._next += 1
                    continue
                self._tooth = _Tooth(self, i)
            done = self._tooth.advance(known, window.is_complete, out)
            if not done:
                break
            self._tooth = None
        return out

    def _commit(self, i: int, seg: ArcPath, info: float) -> Commitment:
        return Commitment(seg, self.labels[i], info, self.route_s[i])


class _Tooth:
    """Tooth A of a possible tooth pair, given in pieces as the decisions at its grid points fall."""

    def __init__(self, run: RefinedRun, a: int) -> None:
        self.run, self.a = run, a
        seg = run.segs[a]
        self.A0, self.A1 = _ends(seg)
        self.LA = seg.total_length
        self.grid = cut_grid(self.LA, run.planner.sample_m, run.planner.cut_step_m)
        starts, _, _ = schedule(run.segs[:a + 1], run.info[:a + 1], run.corridor, run.v,
                                run.lookahead)
        self.start_s = float(starts[a])
        self.i = -1  # the grid point the next piece starts at (-1: A's first piece not given)
        self.pair: _ToothPair | None = None
        self.plain = False  # known not to be a tooth pair: the rest of A goes as it is

    def _point(self, i: int) -> FloatArray:
        return np.asarray(self.A1 + float(self.grid[i]) * (self.A0 - self.A1) / self.LA)

    def _known(self, i: int) -> float:
        r = self.run
        return known_on_tooth(r.corridor, self.start_s, self.LA, float(self.grid[i]), r.v,
                              r.lookahead, r.planner.decision_lag_s)

    def _classify(self, complete: bool) -> None:
        """Once the connection and B are made: a tooth pair (and its decision), or not."""
        r, a = self.run, self.a
        if self.plain or self.pair is not None:
            return
        if len(r.segs) <= a + 2 and complete:  # A is among the last two: no pair follows
            self.plain = True
            return
        if len(r.segs) <= a + 1:
            return
        c = a + 1
        if not (r.labels[c] == "transit" and _is_line(r.segs[c])) or self.grid.size == 0:
            self.plain = True
            return
        if len(r.segs) <= c + 1:
            return
        if not (r.labels[c + 1] == "traversal" and _is_line(r.segs[c + 1])):
            self.plain = True
            return
        pair = _ToothPair(r.planner, r.segs, r.info, c, r.corridor, r.v, r.lookahead)
        if pair.decidable():
            self.pair = pair
        else:
            self.plain = True

    def advance(self, known: float, complete: bool, out: list[Commitment]) -> bool:
        """Give what ``known`` allows; True once A (and a cut pair's connection) is given."""
        r, a = self.run, self.a
        if self.grid.size == 0:
            self.plain = True
        if self.i < 0 and self.grid.size:  # A up to its first grid point needs A's own info
            out.append(r._commit(a, ArcPath.line(self.A0, self._point(0)), r.info[a]))
            self.i = 0
        while True:
            self._classify(complete)
            if self.plain:
                break
            k = self.i
            need = self._known(k)
            if not (complete or known + 1e-9 >= min(need, r.corridor.length_m)):
                return False
            cut = None
            if self.pair is not None:  # else B is not made yet: no cut can lean on it here
                self.pair.sync()
                cut = self.pair.decide_at(k)
            if cut is not None:
                self._apply(cut, out)
                return True
            info_k = max(r.info[a], min(need, r.corridor.length_m))
            end = self.A1 if k + 1 >= self.grid.size else self._point(k + 1)
            p0 = self._point(k)
            if float(np.hypot(*(end - p0))) > 1e-9:
                out.append(r._commit(a, ArcPath.line(p0, end), info_k))
            if k + 1 >= self.grid.size:  # at the tip, no cut: the trimmed pair as it is
                self.i = k + 1
                self._finish_plain(out, given_to_tip=True)
                return True
            self.i = k + 1
        self._finish_plain(out, given_to_tip=False)
        return True

    def _finish_plain(self, out: list[Commitment], *, given_to_tip: bool) -> None:
        """A's rest as it is (no pair, or no cut); the segments after it go on by themselves."""
        r, a = self.run, self.a
        if not given_to_tip:
            p0 = self.A0 if self.i < 0 else self._point(self.i)
            if self.i < 0 or float(np.hypot(*(self.A1 - p0))) > 1e-9:
                out.append(r._commit(a, ArcPath.line(p0, self.A1), r.info[a]))
        r._next = a + 1

    def _apply(self, cut: Cut, out: list[Commitment]) -> None:
        """Turn at the grid point: the connection and B shortened, as :meth:`RefinedPlanner.refine`."""
        r, a = self.run, self.a
        c, b = a + 1, a + 2
        B0, B1 = _ends(r.segs[b])
        a1 = self.A1 + cut.a_m * (self.A0 - self.A1) / self.LA
        b0 = B0 + cut.b_m * (B1 - B0) / r.segs[b].total_length
        r.segs[a], r.segs[c], r.segs[b] = (ArcPath.line(self.A0, a1), ArcPath.line(a1, b0),
                                           ArcPath.line(b0, B1))
        r.info[c] = max(r.info[c], cut.known_m)
        r.info[b] = max(r.info[b], r.info[c])
        r.cuts.append(cut)
        out.append(r._commit(c, r.segs[c], r.info[c]))
        r._next = b  # the shortened B may itself be the A of the next pair
