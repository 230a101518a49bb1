"""What a live run did, from its ``.tlog`` or from memory, and how well it covered the corridor.

A run's log begins with a STATUSTEXT of ours (system 255), written to the log only: ``aheadcover
rate=R t0=T`` — the link clock's rate and the Unix time of link time 0 — so that link times can
be recovered from the log's Unix timestamps. :func:`read_tlog` extracts the GV's and the UAV's
GLOBAL_POSITION_INT (by system id: give the two vehicles different ones, as MAVLink expects)
and what we sent; :func:`score_run` simulates what the UAV flew against the deadline the GV
actually made, on the project's own simulator.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.live.mavlink.endpoint import GCS_COMPONENT_ID, GCS_SYSTEM_ID, mavlink2
from aheadcover.live.mavlink.tlog import Tlog
from aheadcover.live.replay import scored_raster, track_motion
from aheadcover.live.track import Fixes
from aheadcover.live.uav import Trajectory, trajectory_plan
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import CoverageResult, simulate

FloatArray = NDArray[np.float64]

_HEADER = re.compile(r"^aheadcover rate=([0-9.eE+-]+) t0=([0-9.eE+-]+)$")


def write_header(tlog: Tlog, clock_rate: float, t0_unix_s: float) -> None:
    """Log (only) the link clock: ``aheadcover rate=R t0=T``."""
    with mavlink2() as mavutil:
        link = mavutil.mavlink.MAVLink(None, srcSystem=GCS_SYSTEM_ID, srcComponent=GCS_COMPONENT_ID)
        text = f"aheadcover rate={clock_rate:.6g} t0={t0_unix_s:.6f}"
        msg = mavutil.mavlink.MAVLink_statustext_message(6, text.encode())
        msg.pack(link)
    tlog.write(msg, t0_unix_s)


@dataclass(frozen=True)
class RunRecord:
    """Positions of a run in link time: ``(n, 3)`` arrays ``t_s, x_m, y_m`` of the GV and UAV."""

    gv: FloatArray
    uav: FloatArray
    setpoints: int
    uploads: int
    clock_rate: float


def read_tlog(path: str | Path, frame: LocalFrame, gv_system: int, uav_system: int) -> RunRecord:
    """The GV's and the UAV's positions and what we sent, from a live run's ``.tlog``."""
    p = Path(path)
    if not p.is_file():
        raise FileFormatError(f"{p}: no such telemetry log")
    if gv_system == uav_system:
        raise ParameterError("the GV and the UAV have the same system id: their positions "
                             "cannot be told apart in one log")
    with mavlink2() as mavutil:
        log = mavutil.mavlink_connection(str(p), dialect="common")
    rate, t0 = math.nan, math.nan
    rows: dict[int, list[tuple[float, float, float]]] = {gv_system: [], uav_system: []}
    sent = uploads = 0
    try:
        while (m := log.recv_match()) is not None:
            kind, src = m.get_type(), m.get_srcSystem()
            if kind == "STATUSTEXT" and src == GCS_SYSTEM_ID and math.isnan(rate):
                h = _HEADER.match(_text(m.text))
                if h:
                    rate, t0 = float(h.group(1)), float(h.group(2))
            elif kind == "GLOBAL_POSITION_INT" and src in rows:
                rows[src].append((m._timestamp, m.lon * 1e-7, m.lat * 1e-7))
            elif src == GCS_SYSTEM_ID and kind == "SET_POSITION_TARGET_GLOBAL_INT":
                sent += 1
            elif src == GCS_SYSTEM_ID and kind == "MISSION_COUNT":
                uploads += 1
    finally:
        log.close()
    if math.isnan(rate):
        raise FileFormatError(f"{p}: not the log of an aheadcover live run (no clock record)")
    out = []
    for sysid in (gv_system, uav_system):
        a = np.asarray(rows[sysid], dtype=float).reshape(-1, 3)
        xy = frame.lonlat_to_xy(a[:, 1:3]) if len(a) else np.zeros((0, 2))
        out.append(np.column_stack([rate * (a[:, 0] - t0), xy]))
    return RunRecord(out[0], out[1], sent, uploads, rate)


def _text(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("utf-8", "replace")
    return str(raw).rstrip("\x00")


def _increasing(a: FloatArray) -> FloatArray:
    """Rows with strictly increasing times (the first of equal times kept)."""
    a = np.asarray(a, dtype=float).reshape(-1, 3)
    if len(a) == 0:
        return a
    a = a[np.argsort(a[:, 0], kind="stable")]
    keep = np.concatenate([[True], np.diff(a[:, 0]) > 1e-9])
    out: FloatArray = a[keep]
    return out


def uav_trajectory(uav: FloatArray) -> Trajectory:
    """The UAV's positions ``t, x, y`` as a trajectory (heading and speed from the steps)."""
    a = _increasing(uav)
    if len(a) < 2:
        raise ParameterError("the UAV reported fewer than two positions: nothing to score")
    d = np.diff(a[:, 1:3], axis=0)
    dt = np.diff(a[:, 0])
    h = np.arctan2(d[:, 1], d[:, 0])
    v = np.hypot(d[:, 0], d[:, 1]) / dt
    return Trajectory(a[:, 0], a[:, 1], a[:, 2], np.append(h, h[-1]), np.append(v, v[-1]))


def score_run(corridor: Corridor, gv_route: Route, gv: FloatArray, uav: FloatArray,
              cell_m: float) -> CoverageResult:
    """What the UAV's positions saw in time of the corridor, against the GV's actual progress.

    ``gv`` and ``uav`` are ``(n, 3)`` rows ``t_s, x_m, y_m`` in link time (a
    :class:`RunRecord`'s, or what :class:`~aheadcover.live.mavlink.runner.LiveLink` kept);
    ``gv_route`` is the route the GV drove (the corridor's route behind ``d_map`` of it).
    """
    g = _increasing(gv)
    if len(g) < 2:
        raise ParameterError("the GV reported fewer than two positions: nothing to score")
    motion = track_motion(gv_route, Fixes(g[:, 0], g[:, 1], g[:, 2]))
    raster = scored_raster(rasterize(corridor, cell_m), motion)
    return simulate(trajectory_plan(uav_trajectory(uav)), raster)
