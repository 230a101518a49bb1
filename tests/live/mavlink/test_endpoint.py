"""The MAVLink endpoint: connection strings, loopback exchange, identity, pacing, bad data."""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mav

from aheadcover.errors import ParameterError
from aheadcover.live.mavlink.endpoint import (
    GCS_COMPONENT_ID,
    GCS_SYSTEM_ID,
    HEARTBEAT_PERIOD_S,
    Endpoint,
    check_connection,
)
from aheadcover.live.mavlink.tlog import Tlog
from live.mavlink.vehicle import free_udp_port, wait_until


@pytest.fixture
def endpoints() -> Iterator[Any]:
    """``make(conn, name)`` → an Endpoint, closed after the test."""
    made: list[Endpoint] = []

    def make(conn: str, name: str = "link", tlog: Tlog | None = None) -> Endpoint:
        ep = Endpoint(conn, name, tlog)
        made.append(ep)
        return ep

    yield make
    for ep in made:
        ep.close()


@pytest.fixture
def raw() -> Iterator[socket.socket]:
    """A plain UDP socket bound to 127.0.0.1 (its port: ``getsockname()[1]``)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2.0)
    yield s
    s.close()


def _poll_until(ep: Endpoint, n: int, timeout_s: float = 2.0, **kw: Any) -> list[Any]:
    got: list[Any] = []
    wait_until(lambda: got.extend(ep.poll(**kw)) or len(got) >= n, timeout_s)
    return got


def _frame(msg: Any, system: int = 42, component: int = 1, seq: int = 0) -> bytes:
    m = mav.MAVLink(None, srcSystem=system, srcComponent=component)
    m.seq = seq
    return bytes(msg.pack(m))


def _pos(boot_ms: int) -> Any:
    return mav.MAVLink_global_position_int_message(boot_ms, 473977419, 85455938, 0, 0, 0, 0, 0,
                                                   0)


# ---------------------------------------------------------------------- connection strings
@pytest.mark.parametrize("conn", [
    "udpin:0.0.0.0:14540", "udpin:127.0.0.1:14550", "udpout:127.0.0.1:14540",
    "udp:localhost:1", "tcp:127.0.0.1:5760", "tcpin:0.0.0.0:65535", "/dev/ttyUSB0,57600",
    "/dev/ttyACM0", "COM3,115200"])
def test_check_connection_accepts_the_link_strings(conn):
    assert check_connection(conn, "--uav") == conn


@pytest.mark.parametrize("conn", [
    "garbage", "", "udpin:127.0.0.1", "udpin:127.0.0.1:", "udpout:14540",
    "udpin:127.0.0.1:0", "udpin:127.0.0.1:70000", "tcp:127.0.0.1:65536",
    "udpin:127.0.0.1:123456", "http://x", "http://127.0.0.1:80", "serial:/dev/ttyUSB0",
    "udpin:127.0.0.1:14540 ", "/dev/ttyUSB0,fast", "udpin:127.0.0.1:-1"])
def test_check_connection_rejects_with_one_line_naming_the_option(conn):
    with pytest.raises(ParameterError) as info:
        check_connection(conn, "--gv")
    text = str(info.value)
    assert text.startswith("--gv: ") and "\n" not in text
    assert repr(conn) in text


@pytest.mark.parametrize("port", [0, 70000, 65536])
def test_check_connection_names_an_out_of_range_port(port):
    with pytest.raises(ParameterError, match=rf"^--uav: port {port} is outside 1"):
        check_connection(f"udpout:127.0.0.1:{port}", "--uav")


def test_an_endpoint_with_a_bad_string_raises_before_opening_anything():
    with pytest.raises(ParameterError, match=r"^UAV link: "):
        Endpoint("udpin:127.0.0.1:0", "UAV link")


def test_a_port_taken_by_another_socket_is_a_one_line_parameter_error(raw):
    port = raw.getsockname()[1]   # bound without SO_REUSEADDR: pymavlink cannot bind it
    with pytest.raises(ParameterError) as info:
        Endpoint(f"udpin:127.0.0.1:{port}", "GV link")
    assert str(info.value).startswith("GV link: cannot open") and "\n" not in str(info.value)


# ---------------------------------------------------------------------- exchange
def test_two_endpoints_over_loopback_exchange_messages_both_ways(endpoints):
    port = free_udp_port()
    a = endpoints(f"udpin:127.0.0.1:{port}", "A")
    b = endpoints(f"udpout:127.0.0.1:{port}", "B")
    m = b.mav
    assert b.send(m.MAVLink_gps_raw_int_message(111, 3, 473977419, 85455938, 488000, 90, 110,
                                                500, 4500, 12))
    got = _poll_until(a, 1)
    assert [g.get_type() for g in got] == ["GPS_RAW_INT"]
    g = got[0]
    assert (g.time_usec, g.fix_type, g.lat, g.lon, g.satellites_visible) == (
        111, 3, 473977419, 85455938, 12)
    assert (g.get_srcSystem(), g.get_srcComponent()) == (GCS_SYSTEM_ID, GCS_COMPONENT_ID)
    assert (a.received, b.sent) == (1, 1)
    # udpin answers whoever sent to it
    assert a.send(m.MAVLink_global_position_int_message(77, 1, 2, 3, 4, 5, 6, 7, 8))
    back = _poll_until(b, 1)
    assert [(x.get_type(), x.time_boot_ms, x.hdg) for x in back] == [
        ("GLOBAL_POSITION_INT", 77, 8)]
    assert (b.received, a.sent) == (1, 1)


def test_udpin_sends_to_every_peer_it_has_heard(endpoints):
    port = free_udp_port()
    ep = endpoints(f"udpin:127.0.0.1:{port}")
    peers = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    try:
        for s in peers:
            s.bind(("127.0.0.1", 0))
            s.settimeout(0.2)
            s.sendto(_frame(_pos(1)), ("127.0.0.1", port))
            time.sleep(0.02)
            ep.poll()
        ep.heartbeat(now_s=0.0)
        assert peers[1].recvfrom(4096)[0][0] == 0xFD          # the last sender gets it
        assert peers[0].recvfrom(4096)[0][0] == 0xFD          # and so does the earlier one
    finally:
        for s in peers:
            s.close()


def test_sent_messages_are_mavlink2_from_system_255_component_190(endpoints, raw):
    port = raw.getsockname()[1]
    ep = endpoints(f"udpout:127.0.0.1:{port}")
    ep.heartbeat(now_s=0.0)
    ep.send(ep.mav.MAVLink_global_position_int_message(5, 6, 7, 8, 9, 10, 11, 12, 13))
    frames = [raw.recvfrom(4096)[0] for _ in range(2)]
    for data in frames:
        assert data[0] == 0xFD                          # MAVLink 2 start-of-frame
        assert (data[5], data[6]) == (255, 190)         # system, component
        assert len(data) == 10 + data[1] + 2            # unsigned frame of its payload length
    msg_ids = [int.from_bytes(d[7:10], "little") for d in frames]
    assert msg_ids == [0, 33]                           # HEARTBEAT, GLOBAL_POSITION_INT
    assert frames[1][4] == (frames[0][4] + 1) % 256     # sequence numbers count up
    hb = mav.MAVLink(None).parse_buffer(frames[0])[0]
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID)


def test_heartbeat_is_sent_at_most_once_per_period(endpoints, raw):
    port = raw.getsockname()[1]
    ep = endpoints(f"udpout:127.0.0.1:{port}")
    sent_at = []
    for now in [10.0, 10.0, 10.5, 10.999, 10.0 + HEARTBEAT_PERIOD_S, 11.2, 11.9, 12.0, 12.5]:
        before = ep.sent
        ep.heartbeat(now_s=now)
        if ep.sent > before:
            sent_at.append(now)
    assert sent_at == [10.0, 11.0, 12.0]
    raw.settimeout(0.5)
    frames = [raw.recvfrom(4096)[0] for _ in range(3)]
    assert all(int.from_bytes(f[7:10], "little") == 0 for f in frames)
    raw.settimeout(0.05)
    with pytest.raises(TimeoutError):
        raw.recvfrom(4096)


def test_poll_returns_at_most_max_messages_and_the_rest_next_time(endpoints, raw):
    port = free_udp_port()
    ep = endpoints(f"udpin:127.0.0.1:{port}")
    for k in range(10):
        raw.sendto(_frame(_pos(1000 + k), seq=k), ("127.0.0.1", port))
    time.sleep(0.05)
    first = ep.poll(max_messages=3)
    assert [m.time_boot_ms for m in first] == [1000, 1001, 1002]
    second = ep.poll(max_messages=4)
    assert [m.time_boot_ms for m in second] == [1003, 1004, 1005, 1006]
    rest = _poll_until(ep, 3)
    assert [m.time_boot_ms for m in rest] == [1007, 1008, 1009]
    assert ep.poll() == [] and ep.received == 10
    assert all(m.get_srcSystem() == 42 for m in first + second + rest)


def test_bad_data_is_counted_and_not_returned(endpoints, raw):
    port = free_udp_port()
    ep = endpoints(f"udpin:127.0.0.1:{port}")
    good = _frame(_pos(5))
    corrupt = bytearray(_frame(_pos(6)))
    corrupt[-1] ^= 0xFF                                 # a wrong checksum
    for data in [b"\x00\x01\x02 not mavlink", good, b"garbage!", bytes(corrupt), b"\x55" * 30]:
        raw.sendto(data, ("127.0.0.1", port))
    got: list[Any] = []
    assert wait_until(lambda: got.extend(ep.poll()) or (ep.bad >= 3 and got), 2.0)
    time.sleep(0.05)
    got.extend(ep.poll())
    assert [(m.get_type(), m.time_boot_ms) for m in got] == [("GLOBAL_POSITION_INT", 5)]
    assert ep.received == 1
    assert ep.bad >= 4                      # the three garbage runs and the bad checksum
    assert all(m.get_type() != "BAD_DATA" for m in got)


def test_a_flood_of_bad_data_does_not_hold_poll_beyond_max_messages(endpoints, raw):
    port = free_udp_port()
    ep = endpoints(f"udpin:127.0.0.1:{port}")
    for _ in range(100):
        raw.sendto(b"not mavlink at all", ("127.0.0.1", port))
    time.sleep(0.05)
    assert ep.poll(max_messages=5) == []
    assert ep.bad <= 5                      # at most max_messages reads per poll


def test_messages_in_and_out_go_to_the_tlog(mavutil, endpoints, raw, tmp_path):
    port = free_udp_port()
    path = tmp_path / "ep.tlog"
    log = Tlog(path)
    ep = endpoints(f"udpin:127.0.0.1:{port}", "GV link", log)
    raw.sendto(_frame(_pos(1234), system=3), ("127.0.0.1", port))
    raw.sendto(b"junk", ("127.0.0.1", port))
    assert len(_poll_until(ep, 1)) == 1
    ep.send(ep.mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))   # back to the raw socket
    assert raw.recvfrom(4096)[0][0] == 0xFD
    log.close()
    conn = mavutil.mavlink_connection(str(path))
    got = []
    while (m := conn.recv_match()) is not None:
        got.append(m)
    conn.close()
    assert [(m.get_type(), m.get_srcSystem()) for m in got] == [
        ("GLOBAL_POSITION_INT", 3), ("HEARTBEAT", 255)]
    assert got[0].time_boot_ms == 1234


def test_after_close_poll_is_empty_and_send_is_false(endpoints, raw):
    port = free_udp_port()
    ep = endpoints(f"udpin:127.0.0.1:{port}")
    raw.sendto(_frame(_pos(1)), ("127.0.0.1", port))
    time.sleep(0.05)
    ep.close()
    ep.close()                                          # idempotent
    assert ep.poll() == []
    assert ep.send(ep.mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)) is False
    ep.heartbeat(now_s=1e9)
    assert (ep.sent, ep.received) == (0, 0)


@pytest.mark.parametrize("env", [None, "0", "yes"])
def test_making_an_endpoint_leaves_mavlink20_and_the_dialect_as_they_were(env):
    from pymavlink import mavutil

    saved_env, saved_dialect = os.environ.get("MAVLINK20"), mavutil.current_dialect
    try:
        if env is None:
            os.environ.pop("MAVLINK20", None)
        else:
            os.environ["MAVLINK20"] = env
        mavutil.set_dialect("ardupilotmega")
        module = mavutil.mavlink
        ep = Endpoint(f"udpin:127.0.0.1:{free_udp_port()}", "A")
        try:
            assert os.environ.get("MAVLINK20") == env
            assert mavutil.current_dialect == "ardupilotmega"
            assert mavutil.mavlink is module
            assert ep.mav.WIRE_PROTOCOL_VERSION == "2.0"
            assert ep.mav.__name__ == "pymavlink.dialects.v20.common"
        finally:
            ep.close()
    finally:
        if saved_env is None:
            os.environ.pop("MAVLINK20", None)
        else:
            os.environ["MAVLINK20"] = saved_env
        mavutil.set_dialect(saved_dialect)


def test_sending_from_a_thread_while_new_peers_arrive_is_safe() -> None:
    """The setpoint thread sends while the loop reads; a udpin read adds each new peer to the
    set a send walks (pymavlink's ``mavudp.clients``): an unguarded pair fails with 'Set changed
    size during iteration' (seen once in a full run, a UAV endpoint restarting)."""
    import threading

    port = free_udp_port()
    ep = Endpoint(f"udpin:127.0.0.1:{port}", "UAV link")
    stop = threading.Event()
    errors: list[BaseException] = []

    def sender() -> None:
        msg = ep.mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
        while not stop.is_set():
            try:
                ep.send(msg)
            except BaseException as exc:  # the failure under test
                errors.append(exc)
                return

    th = threading.Thread(target=sender, daemon=True)
    th.start()
    frame = _frame(_pos(1))
    end = time.monotonic() + 1.5
    try:
        while time.monotonic() < end and not errors:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # a new peer each time
                s.sendto(frame, ("127.0.0.1", port))
            ep.poll()
    finally:
        stop.set()
        th.join(2.0)
        ep.close()
    assert not errors, errors[0]
    assert ep.received > 10
