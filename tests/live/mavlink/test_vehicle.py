"""The fake vehicle (MAVSDK as an autopilot) against pymavlink ground stations on 127.0.0.1."""

from __future__ import annotations

import time
from typing import Any

import pytest

from live.mavlink.vehicle import FakeVehicle, connect, free_udp_port, heartbeat, wait_until

ZURICH = (47.3977419, 8.5455938)


def _recv(conn: Any, kind: str, timeout_s: float = 2.0, **match: Any) -> Any:
    """The next ``kind`` message on ``conn`` whose fields equal ``match``; None after timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.05)
        if msg is not None and all(getattr(msg, k) == v for k, v in match.items()):
            return msg
    return None


def _drain(conn: Any, seconds: float) -> list[Any]:
    """Everything ``conn`` receives for ``seconds``."""
    out, deadline = [], time.monotonic() + seconds
    while time.monotonic() < deadline:
        msg = conn.recv_match(blocking=True, timeout=0.02)
        if msg is not None and msg.get_type() != "BAD_DATA":
            out.append(msg)
    return out


def _send_setpoint(conn: Any, target: int, lat: float, lon: float, vx: float = 0.0,
                   vy: float = 0.0, type_mask: int = 0b0000_1111_1100_0000) -> tuple[int, int]:
    lat_int, lon_int = round(lat * 1e7), round(lon * 1e7)
    conn.mav.set_position_target_global_int_send(0, target, 1, 6, type_mask, lat_int, lon_int,
                                                 30.0, vx, vy, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return lat_int, lon_int


def test_free_udp_port_is_bindable():
    import socket

    port = free_udp_port()
    assert 1024 <= port < 65536
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))


def test_published_positions_arrive_as_global_position_int(vehicle_link):
    vehicle, conn = vehicle_link(7)
    lat, lon = ZURICH
    vehicle.publish_position(lat, lon, 12.345, abs_alt_m=500.25, vn_mps=1.5, ve_mps=-2.0,
                             heading_deg=90.0)
    msg = _recv(conn, "GLOBAL_POSITION_INT", lat=round(lat * 1e7))
    assert msg is not None, "no GLOBAL_POSITION_INT with the published latitude"
    assert msg.get_srcSystem() == 7
    assert msg.lon == round(lon * 1e7)
    assert msg.relative_alt == 12345          # mm
    assert msg.alt == 500250                  # mm
    assert (msg.vx, msg.vy, msg.hdg) == (150, -200, 9000)   # cm/s, cdeg

    vehicle.publish_position(lat + 1e-7, lon - 1e-7, 0.0)   # one LSB apart: a distinct message
    msg = _recv(conn, "GLOBAL_POSITION_INT", lat=round(lat * 1e7) + 1)
    assert msg is not None and msg.lon == round(lon * 1e7) - 1 and msg.relative_alt == 0


def test_published_gps_arrives_as_gps_raw_int(vehicle_link):
    vehicle, conn = vehicle_link(7)
    vehicle.publish_gps(3, 47.1, 8.2)
    msg = _recv(conn, "GPS_RAW_INT", lat=471000000)
    assert msg is not None
    assert (msg.fix_type, msg.lon, msg.satellites_visible) == (3, 82000000, 10)
    vehicle.publish_gps(0, 47.2, 8.3)
    msg = _recv(conn, "GPS_RAW_INT", lat=472000000)
    assert msg is not None and msg.fix_type == 0


def test_a_setpoint_arrives_in_setpoints(vehicle_link):
    vehicle, conn = vehicle_link(7)
    lat_int, lon_int = _send_setpoint(conn, 7, 47.3980001, 8.5460002, vx=3.25, vy=-1.5,
                                      type_mask=0b0000_1101_1100_0111)
    assert wait_until(lambda: vehicle.setpoints, 2.0)
    (sp,) = vehicle.setpoints
    assert (sp["lat_int"], sp["lon_int"]) == (lat_int, lon_int)
    assert (sp["vx"], sp["vy"]) == (3.25, -1.5)
    assert sp["type_mask"] == 0b0000_1101_1100_0111
    assert sp["coordinate_frame"] == 6
    assert sp["system_id"] == 255 and sp["target_system"] == 7
    assert sp["rx_monotonic_s"] <= time.monotonic()
    # the list is a copy: changing it changes nothing in the vehicle
    vehicle.setpoints[0]["lat_int"] = 0
    vehicle.setpoints.clear()
    assert vehicle.setpoints[0]["lat_int"] == lat_int


def test_other_messages_are_kept_by_name(vehicle_link):
    vehicle, conn = vehicle_link(7)
    heartbeat(conn)
    conn.mav.command_long_send(7, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)   # MAV_CMD_COMPONENT_ARM_DISARM
    assert wait_until(lambda: vehicle.messages("COMMAND_LONG"), 2.0)
    assert wait_until(lambda: vehicle.messages("HEARTBEAT"), 2.0)
    (cmd,) = vehicle.messages("COMMAND_LONG")
    assert (cmd["command"], cmd["param1"], cmd["system_id"]) == (400, 1.0, 255)
    assert vehicle.messages("HEARTBEAT")[-1]["type"] == 6   # MAV_TYPE_GCS
    assert vehicle.messages("NO_SUCH_MESSAGE") == []
    assert vehicle.setpoints == []


def test_without_listen_setpoints_nothing_is_recorded(vehicle_link):
    vehicle, conn = vehicle_link(7, listen_setpoints=False)
    _send_setpoint(conn, 7, 47.0, 8.0)
    time.sleep(0.2)
    assert vehicle.setpoints == [] and vehicle.gcs_ids == []


def test_close_is_idempotent_and_stops_the_vehicle(vehicle_link):
    vehicle, conn = vehicle_link(7)
    vehicle.close()
    vehicle.close()
    assert vehicle.closed
    with pytest.raises(RuntimeError):
        vehicle.publish_position(*ZURICH)
    _drain(conn, 0.05)   # what was on its way
    # MAVSDK heartbeats at 1 Hz: a live instance would be heard within 1.3 s
    assert _drain(conn, 1.3) == []


def test_the_vehicle_is_a_context_manager(gcs):
    conn = gcs()
    with FakeVehicle(conn.listen_port, 9, mission_server=False) as vehicle:
        connect(vehicle, conn)
        assert vehicle.gcs_ids == [255]
    assert vehicle.closed
    vehicle.close()


def test_two_vehicles_on_two_ports_do_not_see_each_other(vehicle_link):
    (va, ca), (vb, cb) = vehicle_link(7), vehicle_link(8)
    va.publish_position(10.0, 20.0, 1.0)
    vb.publish_position(-10.0, -20.0, 2.0)
    got_a, got_b = _drain(ca, 0.4), _drain(cb, 0.4)
    assert got_a and got_b
    assert {m.get_srcSystem() for m in got_a} == {7}
    assert {m.get_srcSystem() for m in got_b} == {8}
    assert any(m.get_type() == "GLOBAL_POSITION_INT" and m.lat == 100000000 for m in got_a)
    assert not any(m.get_type() == "GLOBAL_POSITION_INT" and m.lat == -100000000 for m in got_a)

    a = _send_setpoint(ca, 7, 1.0, 2.0)
    b = _send_setpoint(cb, 8, 3.0, 4.0)
    assert wait_until(lambda: va.setpoints and vb.setpoints, 2.0)
    time.sleep(0.1)   # anything crossing over would have arrived by now
    assert [(s["lat_int"], s["lon_int"]) for s in va.setpoints] == [a]
    assert [(s["lat_int"], s["lon_int"]) for s in vb.setpoints] == [b]
