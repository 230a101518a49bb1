"""``aheadcover live`` stopped by Ctrl-C (issue 20): the UAV is left holding, then nothing is sent.

The command runs as a real process (SIGINT is delivered to it, as a terminal would); the UAV is
a MAVSDK vehicle in this process flying the setpoints it receives.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from aheadcover.live.mavlink.record import read_tlog
from aheadcover.live.uav import vehicle_limits
from live.mavlink.sim import Clock, UAVSim
from live.mavlink.test_link_e2e import ZURICH
from live.mavlink.vehicle import free_udp_port, wait_until

ORIGIN = f"{ZURICH.lat0_deg},{ZURICH.lon0_deg},{ZURICH.alt0_m}"


def _inputs(tmp: Path) -> tuple[Path, Path]:
    route = tmp / "road.csv"
    route.write_text("x_m,y_m\n0,0\n1500,0\n")
    t = np.arange(0.0, 400.0, 1.0)
    x = np.clip(5.0 * (t - 20.0), 0.0, 1500.0)
    track = tmp / "gv.csv"
    track.write_text("t_s,x_m,y_m\n" + "".join(f"{a:g},{b:g},0\n" for a, b in zip(t, x, strict=True)))
    return route, track


def test_ctrl_c_leaves_the_uav_holding_and_sends_nothing_more(tmp_path: Path) -> None:
    route, track = _inputs(tmp_path)
    port = free_udp_port()
    clock = Clock(10.0)
    uav = UAVSim(port, ZURICH, clock, vehicle_limits("multirotor", 30.0, max_accel_mps2=100.0),
                 (0.0, -50.0), system_id=2)
    uav.start()
    tlog = tmp_path / "run.tlog"
    cmd = [sys.executable, "-m", "aheadcover", "live", "--route", str(route), "--origin", ORIGIN,
           "--width", "200", "--footprint", "50", "--gv-speed", "5", "--uav-speed", "30",
           "--d-map", "50", "--gv", f"replay:{track}", "--uav", f"udpin:127.0.0.1:{port}",
           "--clock-rate", "10", "--setpoint-rate", "20", "--tlog", str(tlog), "--json-lines"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        vehicle = uav.vehicle
        assert vehicle is not None
        # flying: setpoints with a velocity have arrived
        assert wait_until(lambda: any(np.hypot(sp["vx"], sp["vy"]) > 1.0
                                      for sp in vehicle.setpoints), 20.0)
        time.sleep(1.0)
        t_int = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20.0)
    finally:
        if proc.poll() is None:
            proc.kill()
        n_at_exit = len(uav.vehicle.setpoints) if uav.vehicle else 0
        time.sleep(1.0)
        n_later = len(uav.vehicle.setpoints) if uav.vehicle else 0
        uav.close()
    assert proc.returncode == 130, (proc.returncode, err[-2000:])
    assert "Traceback" not in err
    lines = [json.loads(line) for line in out.splitlines() if line.strip()]
    assert lines[-1]["kind"] == "summary" and lines[-1]["reason"] == "interrupted"
    assert any(d.get("event") == "stop" for d in lines)
    sps = uav.vehicle.setpoints if uav.vehicle else []
    after = [sp for sp in sps if sp["rx_monotonic_s"] > t_int + 0.3]
    assert after, "the final hold was not sent"
    assert all(sp["vx"] == 0 and sp["vy"] == 0 for sp in after)  # only holds after Ctrl-C
    assert len({(sp["lat_int"], sp["lon_int"]) for sp in after}) == 1  # at one point
    assert n_later == n_at_exit  # nothing after the process ended
    rec = read_tlog(tlog, ZURICH, 1, 2)
    assert rec.setpoints >= len(sps) and len(rec.uav) > 10  # all we sent, all it reported
