"""A UAV plan: a geometric path flown at constant speed, with waits.

Single-integrator model (thesis ch. 3.2): the UAV flies every piece of its path
at ``speed_mps`` and may hover between pieces. A plan is therefore an
:class:`ArcPath` (lines and arcs, corners allowed) plus the start time of each
piece; a gap between a piece's end and the next start is a wait at that point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.path import ArcPath, advance

FloatArray = NDArray[np.float64]

#: Labels of plan pieces.
LABELS = ("traversal", "transit", "approach", "sweep", "route")


@dataclass(frozen=True, eq=False)
class Plan:
    """Timed UAV path.

    Attributes
    ----------
    path : ArcPath
        The geometry flown, piece by piece.
    speed_mps : float
        Flight speed on every piece [m/s].
    start_time_s : (n,) array
        Start time of each piece [s]; ``start[i+1] >= start[i] + length[i]/speed``.
    labels : tuple of str
        What each piece is (``'traversal'``, ``'transit'``, …).
    planner : str
        Name of the planner that made it.
    info : mapping
        What the planner reports about this plan (e.g. the refined planner's ``"cuts"``);
        empty for most planners. The plan keeps its own copy (a plain dict, so plans pickle).
    """

    path: ArcPath
    speed_mps: float
    start_time_s: FloatArray
    labels: tuple[str, ...]
    planner: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        v = check_positive("UAV speed", self.speed_mps)
        object.__setattr__(self, "speed_mps", v)
        st = np.ascontiguousarray(self.start_time_s, dtype=float)
        if st.shape != (self.path.n_pieces,) or len(self.labels) != self.path.n_pieces:
            raise ParameterError("a plan needs one start time and one label per piece")
        ends = st + self.path.length / v
        if np.any(~np.isfinite(st)) or np.any(st[1:] < ends[:-1] - 1e-9 * max(1.0, ends[-1])):
            raise ParameterError("plan pieces overlap in time")
        st.setflags(write=False)
        object.__setattr__(self, "start_time_s", st)
        object.__setattr__(self, "info", dict(self.info))  # a copy: the plan owns it

    @classmethod
    def from_segments(
        cls,
        segments: Sequence[ArcPath],
        labels: Sequence[str],
        speed_mps: float,
        earliest_start_s: Sequence[float] | None = None,
        planner: str = "",
        info: Mapping[str, Any] | None = None,
    ) -> Plan:
        """Fly ``segments`` back to back, each starting no earlier than its earliest start.

        The UAV waits (hovers) where it has to. ``labels[i]`` labels every piece of
        ``segments[i]``.
        """
        if not segments:
            raise ParameterError("a plan needs at least one segment")
        v = check_positive("UAV speed", speed_mps)
        earliest = list(earliest_start_s) if earliest_start_s is not None else [0.0] * len(segments)
        starts: list[FloatArray] = []
        labs: list[str] = []
        t = 0.0
        for seg, lab, e in zip(segments, labels, earliest, strict=True):
            t = max(t, float(e))
            dur = seg.length / v
            starts.append(t + np.concatenate([[0.0], np.cumsum(dur)[:-1]]))
            t += float(dur.sum())
            labs.extend([lab] * seg.n_pieces)
        return cls(ArcPath.from_pieces(segments), v, np.concatenate(starts), tuple(labs), planner,
                   {} if info is None else info)

    # ------------------------------------------------------------------ summary
    @property
    def end_time_s(self) -> float:
        """Time the last piece ends [s]."""
        return float(self.start_time_s[-1] + self.path.length[-1] / self.speed_mps)

    @property
    def distance_m(self) -> float:
        """Distance flown [m]."""
        return self.path.total_length

    @property
    def wait_s(self) -> float:
        """Total time spent hovering between pieces (including before the first) [s].

        Round-off below a nanosecond per second of flight counts as no wait (it printed as
        "waited -0.0 s").
        """
        w = float(self.end_time_s - self.distance_m / self.speed_mps)
        return 0.0 if abs(w) <= 1e-9 * max(1.0, self.end_time_s) else w

    def piece_end_time_s(self) -> FloatArray:
        """Time each piece ends [s]."""
        return self.start_time_s + self.path.length / self.speed_mps

    def distance_flown_by(self, t: ArrayLike) -> FloatArray:
        """Arc length flown by time ``t`` [m] (vectorised)."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.start_time_s, t, side="right") - 1, 0,
                    self.path.n_pieces - 1)
        local = np.clip((t - self.start_time_s[i]) * self.speed_mps, 0.0, self.path.length[i])
        before = t < self.start_time_s[0]
        return np.where(before, 0.0, self.path.s0[i] + local)

    def pose_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """UAV position and heading at time ``t`` [s]; it hovers at the ends."""
        s = self.distance_flown_by(t)
        return self.path.pose(np.minimum(s, self.path.total_length))

    def sample(self, max_spacing_m: float = 0.5) -> FloatArray:
        """Rows ``(t_s, x_m, y_m, heading_rad)`` every ``max_spacing_m`` of flight or closer.

        Every piece's start and end are rows, so waits appear as two rows at the
        same place, and corners as two rows (one per heading) at the same time.
        """
        check_positive("sample spacing", max_spacing_m)
        n_sub = np.maximum(1, np.ceil(self.path.length / max_spacing_m).astype(np.int64))
        piece = np.repeat(np.arange(self.path.n_pieces), n_sub + 1)
        k = np.arange(int((n_sub + 1).sum())) - np.repeat(np.cumsum(n_sub + 1) - (n_sub + 1),
                                                           n_sub + 1)
        frac = k / n_sub[piece]
        ds = self.path.length[piece] * frac
        x, y, h = advance(self.path.x0[piece], self.path.y0[piece], self.path.heading0[piece],
                          self.path.curvature[piece], ds)
        t = self.start_time_s[piece] + ds / self.speed_mps
        return np.stack([t, x, y, np.angle(np.exp(1j * h))], axis=-1)

    def summary(self) -> dict[str, float | str | int]:
        """Plain values: planner, UAV speed [m/s], distance [m], duration and wait [s], pieces."""
        return {
            "planner": self.planner,
            "uav_speed_mps": self.speed_mps,
            "uav_distance_m": self.distance_m,
            "duration_s": self.end_time_s,
            "wait_s": self.wait_s,
            "pieces": self.path.n_pieces,
        }

    def __repr__(self) -> str:
        return (f"Plan(planner={self.planner!r}, distance_m={self.distance_m:.1f}, "
                f"speed_mps={self.speed_mps:g}, end_time_s={self.end_time_s:.1f}, "
                f"wait_s={self.wait_s:.1f})")



@dataclass(frozen=True, eq=False)
class TeamPlan:
    """Plans of several UAVs flown together (thesis 6.2.1).

    A cell counts as seen as soon as any of them sees it. Exposes the summary figures of
    :class:`Plan`.
    """

    plans: tuple[Plan, ...]
    planner: str = ""

    def __post_init__(self) -> None:
        if not self.plans:
            raise ParameterError("a team needs at least one plan")

    @property
    def speed_mps(self) -> float:
        """Speed of the fastest UAV [m/s]."""
        return max(p.speed_mps for p in self.plans)

    @property
    def distance_m(self) -> float:
        """Distance flown by the UAV that flies farthest [m]."""
        return max(p.distance_m for p in self.plans)

    @property
    def total_distance_m(self) -> float:
        """Distance flown by all the UAVs together [m]."""
        return sum(p.distance_m for p in self.plans)

    @property
    def wait_s(self) -> float:
        """Longest total hover time of any UAV [s]."""
        return max(p.wait_s for p in self.plans)

    @property
    def end_time_s(self) -> float:
        """Time the last UAV's plan ends [s]."""
        return max(p.end_time_s for p in self.plans)
