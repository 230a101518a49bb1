"""``aheadcover live``: bad input, the help, and one dry run (a replayed GV, a fake UAV over
MAVLink on 127.0.0.1) checked from the vehicle's side, the JSON lines and the tlog."""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import math
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d
import pytest

from aheadcover.cli.main import main
from aheadcover.live.mavlink.runner import EXIT_CODES
from live.mavlink.vehicle import FakeVehicle, free_udp_port

ORIGIN = "47.3977419,8.5455938,488"
LAT0, LON0, ALT0 = 47.3977419, 8.5455938, 488.0
WIDTH, FOOTPRINT, ROUTE_END = 200.0, 50.0, 600.0
CORRIDOR = ["--width", "200", "--footprint", "50", "--gv-speed", "5", "--uav-speed", "20"]


def _route(d: Path) -> Path:
    p = d / "route.csv"
    p.write_text("x_m,y_m\n0,0\n600,0\n")
    return p


def _track(d: Path) -> Path:
    """The GV driving the route at 5 m/s, one fix a second."""
    p = d / "track.csv"
    rows = [f"{t},{5.0 * t:.1f},0.0" for t in range(int(ROUTE_END / 5.0) + 1)]
    p.write_text("t_s,x_m,y_m\n" + "\n".join(rows) + "\n")
    return p


def _xy(lat_int: int, lon_int: int) -> tuple[float, float]:
    e, n, _ = pymap3d.geodetic2enu(lat_int * 1e-7, lon_int * 1e-7, ALT0, LAT0, LON0, ALT0)
    return float(e), float(n)


def _to_route_m(x: float, y: float) -> float:
    """Distance of (x, y) to the route, the segment (0, 0)–(600, 0)."""
    return math.hypot(x - min(max(x, 0.0), ROUTE_END), y)


# ---------------------------------------------------------------------- bad input
def _one_line_error(capsys: Any, argv: list[str]) -> str:
    code = main(argv)
    out = capsys.readouterr()
    assert code == 2, (code, out.err)
    assert "Traceback" not in out.err and "internal error" not in out.err
    lines = out.err.strip().splitlines()
    assert len(lines) == 1, out.err
    assert lines[0].startswith("aheadcover: error: ") or ": error: " in lines[0]
    return lines[0]


@pytest.mark.parametrize("case, expect", [
    ("bad-gv", "--gv"), ("bad-uav", "--uav"), ("uav-port-0", "--uav"),
    ("setpoint-rate", "--setpoint-rate"), ("no-origin", "--origin"),
    ("missing-route", "nowhere.csv"), ("missing-replay", "nothing.csv"),
    ("bad-origin", "origin"), ("unwritable-tlog", "telemetry log"),
])
def test_bad_input_is_one_line_and_exit_status_2(tmp_path, capsys, case, expect):
    route, track = _route(tmp_path), _track(tmp_path)
    uav = f"udpin:127.0.0.1:{free_udp_port()}"
    args = {"--route": str(route), "--origin": ORIGIN, "--gv": f"replay:{track}", "--uav": uav}
    extra: list[str] = []
    if case == "bad-gv":
        args["--gv"] = "udpin:127.0.0.1"
    elif case == "bad-uav":
        args["--uav"] = "http://x"
    elif case == "uav-port-0":
        args["--uav"] = "udpout:127.0.0.1:0"
    elif case == "setpoint-rate":
        extra = ["--setpoint-rate", "2"]
    elif case == "no-origin":
        del args["--origin"]
    elif case == "missing-route":
        args["--route"] = str(tmp_path / "nowhere.csv")
    elif case == "missing-replay":
        args["--gv"] = f"replay:{tmp_path / 'nothing.csv'}"
    elif case == "bad-origin":
        args["--origin"] = "47.3,north"
    elif case == "unwritable-tlog":
        extra = ["--tlog", str(tmp_path / "no" / "dir" / "run.tlog")]
    argv = ["live", *[a for kv in args.items() for a in kv], *CORRIDOR, *extra]
    t0 = time.monotonic()
    line = _one_line_error(capsys, argv)
    assert expect in line
    assert time.monotonic() - t0 < 5.0


def test_help_names_every_exit_status_of_a_run(capsys):
    assert main(["live", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert set(EXIT_CODES.values()) == {0, 3, 4, 5, 6, 130}
    for phrase in ("0 finished", "3 --max-duration", "4 GV lost", "5 UAV lost",
                   "6 a mission upload failed", "130 Ctrl-C"):
        assert phrase in text, phrase


def test_help_names_exit_status_2_for_bad_input(capsys):
    main(["live", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "2 bad input" in text or "2 for bad input" in text or "2 invalid" in text


def _no_uav_run(tmp_path: Path, *extra: str) -> list[str]:
    """A run with no vehicle on --uav that ends at --max-duration 2 (0.1 s wall)."""
    return ["live", "--route", str(_route(tmp_path)), "--origin", ORIGIN, "--gv",
            f"replay:{_track(tmp_path)}", "--uav", f"udpin:127.0.0.1:{free_udp_port()}",
            *CORRIDOR, "--clock-rate", "20", "--max-duration", "2", *extra]


def test_max_duration_ends_the_run_with_exit_status_3_and_a_text_summary(tmp_path, capsys):
    t0 = time.monotonic()
    code = main(_no_uav_run(tmp_path))
    out = capsys.readouterr()
    assert code == EXIT_CODES["max-duration"] == 3, out.err
    assert time.monotonic() - t0 < 5.0
    (line,) = out.out.splitlines()
    assert line.startswith("live run ended: max-duration (GV ok, UAV waiting, ")
    assert "0 setpoints, 0 mission uploads)" in line
    assert "stop: the run ends: max-duration" in out.err
    assert "Traceback" not in out.err


def test_json_prints_the_summary_as_one_json_object(tmp_path, capsys):
    code = main(_no_uav_run(tmp_path, "--json"))
    out = capsys.readouterr()
    assert code == 3
    assert json.loads(out.out)["reason"] == "max-duration"


# ---------------------------------------------------------------------- one dry run
class _UAV:
    """A FakeVehicle (system 2) that is wherever our last setpoint put it, published at 50 Hz
    (before the first setpoint: at the corridor's start, 500 m along the route)."""

    def __init__(self, port: int) -> None:
        self.vehicle = FakeVehicle(port, 2)
        start = pymap3d.enu2geodetic(500.0, 0.0, 0.0, LAT0, LON0, ALT0)
        self._start = (float(start[0]), float(start[1]))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            sps = self.vehicle.setpoints
            if sps:
                lat, lon = sps[-1]["lat_int"] * 1e-7, sps[-1]["lon_int"] * 1e-7
            else:
                lat, lon = self._start
            self.vehicle.publish_position(lat, lon, 100.0)
            time.sleep(0.02)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.vehicle.close()


@dataclass
class DryRun:
    dir: Path
    code: int
    wall_s: float
    t_unix: tuple[float, float]
    stdout: str
    stderr: str
    setpoints: list[dict[str, Any]]
    tlog: Path


@pytest.fixture(scope="module")
def dry_run(tmp_path_factory) -> DryRun:
    d = tmp_path_factory.mktemp("live")
    port = free_udp_port()
    uav = _UAV(port)
    out, err = io.StringIO(), io.StringIO()
    argv = ["live", "--route", str(_route(d)), "--origin", ORIGIN, "--gv",
            f"replay:{_track(d)}", "--uav", f"udpin:127.0.0.1:{port}", *CORRIDOR,
            "--clock-rate", "20", "--setpoint-rate", "20", "--tlog", str(d / "run.tlog"),
            "--json-lines", "--max-duration", "60", "--view-out", str(d / "live.html"),
            "--run-out", str(d / "live.npz")]
    try:
        t0, u0 = time.monotonic(), time.time()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        wall, u1 = time.monotonic() - t0, time.time()
        time.sleep(0.1)                                   # the last datagrams
        setpoints = uav.vehicle.setpoints
    finally:
        uav.close()
    return DryRun(d, code, wall, (u0, u1), out.getvalue(), err.getvalue(), setpoints,
                  d / "run.tlog")


def _lines(run: DryRun) -> list[dict[str, Any]]:
    return [json.loads(line) for line in run.stdout.splitlines()]


def test_the_dry_run_finishes_with_exit_status_0(dry_run):
    assert dry_run.code == 0, dry_run.stderr + dry_run.stdout[-2000:]
    assert dry_run.wall_s < 15.0
    assert dry_run.stderr == ""
    last = _lines(dry_run)[-1]
    assert last["reason"] == "finished"
    assert (last["gv"], last["uav"]) == ("ok", "ok")
    assert last["segments"] >= 1 and last["setpoints"] >= 5 and last["uploads"] == 0


def test_the_json_lines_are_status_event_and_summary_objects(dry_run):
    lines = dry_run.stdout.splitlines()
    assert len(lines) >= 3
    recs = [json.loads(line) for line in lines]        # each line alone is one JSON object
    assert all(isinstance(r, dict) for r in recs)
    assert {r["kind"] for r in recs} <= {"status", "event", "summary"}
    assert {"status", "event"} <= {r["kind"] for r in recs}
    events = [r for r in recs if r["kind"] == "event"]
    assert all(set(r) == {"kind", "t_s", "event", "message"} for r in events)
    names = [r["event"] for r in events]
    assert "uav-link" in names and "uav-joined" in names and names[-1] == "stop"
    assert "system 2" in events[names.index("uav-link")]["message"]
    assert "finished" in events[-1]["message"]
    statuses = [r for r in recs[:-1] if r["kind"] == "status"]
    assert statuses and all({"t_s", "gv", "uav", "mode", "setpoints"} <= set(r) for r in statuses)
    times = [r["t_s"] for r in recs if r["kind"] == "event"]
    assert times == sorted(times)


def test_the_last_json_line_is_the_summary(dry_run):
    recs = _lines(dry_run)
    assert recs[-1]["kind"] == "summary" and recs[-1]["reason"] == "finished"
    assert [r["kind"] for r in recs].count("summary") == 1


def test_the_vehicle_got_our_setpoints_inside_the_corridor(dry_run):
    sps = dry_run.setpoints
    assert len(sps) >= 5
    for sp in sps:
        assert (sp["system_id"], sp["component_id"]) == (255, 190)
        assert (sp["target_system"], sp["coordinate_frame"], sp["type_mask"]) == (2, 6, 2496)
        assert sp["alt"] == pytest.approx(100.0)
        x, y = _xy(sp["lat_int"], sp["lon_int"])
        assert _to_route_m(x, y) <= WIDTH / 2 + FOOTPRINT + 1e-6, (x, y)
        assert math.hypot(sp["vx"], sp["vy"]) <= 1.25 * 20.0 + 1e-3   # the default max speed
    xy = np.array([_xy(sp["lat_int"], sp["lon_int"]) for sp in sps])
    # the UAV swept the corridor: across most of its width, along the last 100 m of the route
    assert xy[:, 1].max() - xy[:, 1].min() > WIDTH / 2
    assert xy[:, 0].min() >= 500.0 - FOOTPRINT and xy[:, 0].max() > 550.0


def test_the_tlog_reads_back_with_our_setpoints_and_the_uavs_positions(dry_run, mavutil):
    conn = mavutil.mavlink_connection(str(dry_run.tlog))
    msgs = []
    while (m := conn.recv_match()) is not None:
        msgs.append(m)
    conn.close()
    assert msgs and all(m.get_type() != "BAD_DATA" for m in msgs)
    ours = [m for m in msgs if m.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"]
    assert ours and all((m.get_srcSystem(), m.get_srcComponent()) == (255, 190) for m in ours)
    assert all((m.target_system, m.type_mask, m.coordinate_frame) == (2, 2496, 6) for m in ours)
    assert len(ours) == _lines(dry_run)[-1]["setpoints"]
    # what the vehicle recorded is what we logged (it may have missed the first few)
    logged = [(m.lat_int, m.lon_int) for m in ours]
    got = [(sp["lat_int"], sp["lon_int"]) for sp in dry_run.setpoints]
    assert got == logged[len(logged) - len(got):]
    positions = [m for m in msgs if m.get_type() == "GLOBAL_POSITION_INT"]
    assert positions and all(m.get_srcSystem() == 2 for m in positions)
    assert any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 255 for m in msgs)
    assert any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 2 for m in msgs)
    stamps = [m._timestamp for m in msgs]
    u0, u1 = dry_run.t_unix
    assert u0 - 1e-3 <= min(stamps) and max(stamps) <= u1 + 1e-3
    # in order, up to the threads' interleaving (see test_tlog's race test)
    assert all(b >= a - 0.01 for a, b in itertools.pairwise(stamps))


def test_the_dry_run_writes_its_view_with_the_vehicle_where_it_drove(dry_run):
    """``--view-out``/``--run-out`` of a live run: the commands scored against the deadline the
    GV's positions gave; the vehicle where the replayed track put it (5 m/s along x)."""
    from aheadcover.viewer.runfile import load_run
    from aheadcover.viewer.scene import cell_states

    last = _lines(dry_run)[-1]
    assert last["view_out"].endswith("live.html") and last["run_out"].endswith("live.npz")
    assert (dry_run.dir / "live.html").stat().st_size == last["view_bytes"]
    scene = load_run(dry_run.dir / "live.npz")
    assert scene.kind == "known" and scene.frame is not None
    gv = scene.arrays["gv_track"]
    assert np.all(np.isfinite(gv[:, 1:]))
    # the track's GV drives x at 5 m/s, d_map = 500 m behind the deadline: it ends 500 m short
    # of the route's end, where the deadline reaches it; between fixes the progress is linear
    x, t = gv[:, 1], gv[:, 0]
    end = ROUTE_END - 500.0
    assert np.all(np.diff(x) >= -1e-9) and np.all(np.abs(gv[:, 2]) < 1e-6)
    assert x[-1] == pytest.approx(end, abs=1e-6) and x[0] <= 10.0
    driving = (x > x[0] + 1.0) & (x < end - 1.0)
    slope = np.polyfit(t[driving], x[driving], 1)[0]
    assert slope == pytest.approx(5.0, rel=0.05)
    end = cell_states(scene, float(scene.meta["t_end_s"]))
    assert np.count_nonzero(end == 2) == 0  # by the end every cell is due


def test_a_live_run_that_gave_nothing_writes_no_view_and_says_so(tmp_path, capsys):
    out = tmp_path / "v.html"
    code = main(_no_uav_run(tmp_path, "--view-out", str(out), "--json"))
    res = capsys.readouterr()
    assert code == 3
    assert "warning: no view or run file written" in res.err and "empty run" in res.err
    assert "empty run" in json.loads(res.out)["view_skipped"] and not out.exists()


def test_a_refined_dry_run_flies_its_setpoints_inside_the_corridor(tmp_path):
    """`live --planner refined`: the refined plan made online (on the bound's schedule) over the
    link, to the end; its setpoints sweep the corridor as the default planner's do."""
    port = free_udp_port()
    uav = _UAV(port)
    out, err = io.StringIO(), io.StringIO()
    argv = ["live", "--route", str(_route(tmp_path)), "--origin", ORIGIN, "--gv",
            f"replay:{_track(tmp_path)}", "--uav", f"udpin:127.0.0.1:{port}", *CORRIDOR,
            "--planner", "refined", "--clock-rate", "5", "--setpoint-rate", "20",
            "--json-lines", "--max-duration", "60"]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        time.sleep(0.1)
        sps = uav.vehicle.setpoints
    finally:
        uav.close()
    assert code == 0, err.getvalue() + out.getvalue()[-2000:]
    last = json.loads(out.getvalue().splitlines()[-1])
    assert last["reason"] == "finished" and last["segments"] >= 1 and len(sps) >= 5
    xy = np.array([_xy(sp["lat_int"], sp["lon_int"]) for sp in sps])
    assert all(_to_route_m(x, y) <= WIDTH / 2 + FOOTPRINT + 1e-6 for x, y in xy)
    # across most of the corridor's width (at link time 5 × the wall clock: at 20 × a loaded
    # machine's planning stalls skipped whole stretches of setpoints, for trimmed too)
    assert xy[:, 1].max() - xy[:, 1].min() > WIDTH / 2
