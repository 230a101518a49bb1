"""The ``.tlog`` writer: what it writes is what pymavlink's own log reader reads back."""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mav

from aheadcover.errors import FileFormatError
from aheadcover.live.mavlink import tlog as tlog_mod
from aheadcover.live.mavlink.tlog import FLUSH_RECORDS, Tlog
from live.mavlink.vehicle import free_udp_port

T0 = 1_700_000_000.0


def _read_back(mavutil: Any, path: Path) -> list[Any]:
    """Every message pymavlink's log reader finds in ``path``, in order."""
    conn = mavutil.mavlink_connection(str(path))
    out = []
    try:
        while True:
            msg = conn.recv_match()
            if msg is None:
                return out
            out.append(msg)
    finally:
        conn.close()


def _records(path: Path) -> list[tuple[int, bytes]]:
    """Split a tlog by hand: (µs, message bytes) per record (MAVLink 2 frames only)."""
    data, out, k = path.read_bytes(), [], 0
    while k < len(data):
        (us,) = struct.unpack(">Q", data[k:k + 8])
        assert data[k + 8] == 0xFD, "not a MAVLink 2 frame after the timestamp"
        n = 10 + data[k + 9] + 2 + (13 if data[k + 10] & 1 else 0)
        out.append((us, data[k + 8:k + 8 + n]))
        k += 8 + n
    return out


def _packed(msg: Any, system: int, component: int = 1) -> Any:
    msg.pack(mav.MAVLink(None, srcSystem=system, srcComponent=component))
    return msg


def test_packed_messages_read_back_with_types_fields_order_and_timestamps(mavutil, tmp_path):
    path = tmp_path / "a.tlog"
    msgs = [
        _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 255, 190),
        _packed(mav.MAVLink_global_position_int_message(123456, 473977419, 85455938, 488123,
                                                        100250, -150, 200, 3, 27000), 1),
        _packed(mav.MAVLink_gps_raw_int_message(987654321, 3, 473977420, 85455939, 488000, 90,
                                                110, 500, 4500, 12), 1),
        _packed(mav.MAVLink_set_position_target_global_int_message(
            4242, 2, 1, 6, 2496, 473977500, 85456000, 100.0, 1.5, -2.5, 0.0, 0.0, 0.0, 0.0,
            1.25, 0.0), 255, 190),
    ]
    stamps = [T0 + 0.000001, T0 + 0.123457, T0 + 1.5, T0 + 86400.999999]
    with Tlog(path) as log:
        for m, t in zip(msgs, stamps, strict=True):
            log.write(m, t)
        assert log.records == 4
    got = _read_back(mavutil, path)
    assert [g.get_type() for g in got] == [m.get_type() for m in msgs]
    for g, m, t in zip(got, msgs, stamps, strict=True):
        assert g.to_dict() == m.to_dict()
        assert g.get_srcSystem() == m.get_srcSystem()
        assert g.get_srcComponent() == m.get_srcComponent()
        assert g._timestamp == pytest.approx(t, abs=0.6e-6)
    # the raw records: 8-byte big-endian µs, then exactly the bytes on the wire
    recs = _records(path)
    assert [us for us, _ in recs] == [round(t * 1e6) for t in stamps]
    assert [b for _, b in recs] == [bytes(m.get_msgbuf()) for m in msgs]


def test_sent_and_received_messages_over_loopback_are_logged_in_order(mavutil, tmp_path):
    port = free_udp_port()
    rx = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=9,
                                    source_component=1)
    tx = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                    source_component=190)
    path = tmp_path / "link.tlog"
    try:
        with Tlog(path) as log:
            sent = tx.mav.heartbeat_encode(6, 8, 0, 0, 4)
            tx.mav.send(sent)
            log.write(sent, T0 + 1.0)
            got = rx.recv_match(type="HEARTBEAT", blocking=True, timeout=2.0)
            assert got is not None
            log.write(got, T0 + 2.0)
            reply = rx.mav.global_position_int_encode(5000, 470000000, 80000000, 1, 2, 3, 4, 5,
                                                      6)
            rx.mav.send(reply)          # udpin answers its last sender
            log.write(reply, T0 + 3.0)
            back = tx.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=2.0)
            assert back is not None
            log.write(back, T0 + 4.0)
    finally:
        rx.close()
        tx.close()
    got_back = _read_back(mavutil, path)
    assert [(m.get_type(), m.get_srcSystem(), round(m._timestamp - T0, 6)) for m in got_back] == [
        ("HEARTBEAT", 255, 1.0), ("HEARTBEAT", 255, 2.0),
        ("GLOBAL_POSITION_INT", 9, 3.0), ("GLOBAL_POSITION_INT", 9, 4.0)]
    assert got_back[2].to_dict() == got_back[3].to_dict() == reply.to_dict()
    assert got_back[0].type == 6 and got_back[0].autopilot == 8


def test_without_a_time_the_wall_clock_is_recorded(mavutil, tmp_path):
    path = tmp_path / "now.tlog"
    before = time.time()
    with Tlog(path) as log:
        log.write(_packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 255, 190))
    after = time.time()
    (msg,) = _read_back(mavutil, path)
    assert before - 1e-6 <= msg._timestamp <= after + 1e-6


def test_an_unpacked_message_is_not_written(tmp_path):
    path = tmp_path / "empty.tlog"
    with Tlog(path) as log:
        log.write(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), T0)  # never packed: no bytes
        assert log.records == 0
    assert path.read_bytes() == b""


def test_close_is_idempotent_and_later_writes_are_ignored(tmp_path):
    path = tmp_path / "c.tlog"
    log = Tlog(path)
    msg = _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 255, 190)
    log.write(msg, T0)
    log.close()
    size = path.stat().st_size
    assert size == 8 + len(msg.get_msgbuf())
    log.close()
    log.write(msg, T0 + 1)       # after close: nothing, no error
    log.close()
    assert path.stat().st_size == size and log.records == 1


def test_an_existing_file_is_replaced(tmp_path):
    path = tmp_path / "old.tlog"
    path.write_bytes(b"old junk that is not a tlog" * 10)
    with Tlog(path):
        pass
    assert path.read_bytes() == b""


def test_records_reach_the_disk_after_flush_records_without_close(tmp_path, monkeypatch):
    monkeypatch.setattr(tlog_mod, "FLUSH_S", 1e9)   # only the record count flushes
    path = tmp_path / "f.tlog"
    msg = _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 255, 190)
    rec = 8 + len(msg.get_msgbuf())
    log = Tlog(path)
    try:
        for k in range(FLUSH_RECORDS - 1):
            log.write(msg, T0 + k)
        assert path.stat().st_size < (FLUSH_RECORDS - 1) * rec   # still (partly) buffered
        log.write(msg, T0 + FLUSH_RECORDS)
        assert path.stat().st_size == FLUSH_RECORDS * rec
    finally:
        log.close()


def test_records_reach_the_disk_after_flush_s_without_close(tmp_path, monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(tlog_mod.time, "monotonic", lambda: clock[0])
    path = tmp_path / "t.tlog"
    msg = _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 255, 190)
    rec = 8 + len(msg.get_msgbuf())
    log = Tlog(path)
    try:
        log.write(msg, T0)
        assert path.stat().st_size == 0               # buffered
        clock[0] += tlog_mod.FLUSH_S
        log.write(msg, T0 + 1)
        assert path.stat().st_size == 2 * rec
    finally:
        log.close()


@pytest.mark.parametrize("where", ["directory", "missing-parent"])
def test_an_unwritable_path_is_a_one_line_file_format_error(tmp_path, where):
    path = tmp_path if where == "directory" else tmp_path / "no" / "such" / "dir" / "x.tlog"
    with pytest.raises(FileFormatError) as info:
        Tlog(path)
    text = str(info.value)
    assert "\n" not in text
    assert str(path) in text and "telemetry log" in text


def test_records_from_two_threads_are_in_time_order(mavutil, tmp_path, monkeypatch):
    import threading
    import types

    a_reads_clock, b_wrote = threading.Event(), threading.Event()

    def fake_time() -> float:
        if threading.current_thread().name == "A":   # A reads the clock, then is preempted
            a_reads_clock.set()
            b_wrote.wait(0.3)
            return T0 + 1.0
        return T0 + 2.0

    monkeypatch.setattr(tlog_mod, "time", types.SimpleNamespace(time=fake_time,
                                                                monotonic=time.monotonic))
    path = tmp_path / "threads.tlog"
    log = Tlog(path)
    msg_a = _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 1)
    msg_b = _packed(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 2)
    a = threading.Thread(target=log.write, args=(msg_a,), name="A")
    b = threading.Thread(target=lambda: (log.write(msg_b), b_wrote.set()), name="B")
    a.start()
    assert a_reads_clock.wait(2.0)
    b.start()
    a.join(2.0)
    b.join(2.0)
    log.close()
    stamps = [m._timestamp for m in _read_back(mavutil, path)]
    assert len(stamps) == 2
    assert stamps == sorted(stamps)
