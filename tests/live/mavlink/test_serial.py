"""A serial MAVLink link (a telemetry radio), on a pseudo-terminal pair: pyserial opens its
device end, the test plays the radio on the other."""

from __future__ import annotations

import os
import time

import pytest

from aheadcover.errors import ParameterError
from aheadcover.live.mavlink.endpoint import Endpoint, mavlink2


def test_messages_cross_a_serial_device_both_ways() -> None:
    master, slave = os.openpty()
    name = os.ttyname(slave)
    ep = Endpoint(f"{name},57600", "GV link")
    try:
        with mavlink2() as mavutil:
            radio = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
            pos = mavutil.mavlink.MAVLink_global_position_int_message(
                1234, 473977419, 85455938, 500_000, 20_000, 0, 0, 0, 0)
            os.write(master, bytes(pos.pack(radio)))
        got = []
        end = time.monotonic() + 3.0
        while not got and time.monotonic() < end:
            got = ep.poll()
            time.sleep(0.01)
        assert [(m.get_type(), m.get_srcSystem(), m.lat, m.time_boot_ms) for m in got] == [
            ("GLOBAL_POSITION_INT", 1, 473977419, 1234)]
        ep.heartbeat(now_s=0.0)
        data = b""
        end = time.monotonic() + 3.0
        while len(data) < 12 and time.monotonic() < end:
            data += os.read(master, 1024)
        assert data[0] == 0xFD and data[5] == 255  # MAVLink 2, from system 255
    finally:
        ep.close()
        os.close(master)
        os.close(slave)


def test_a_missing_serial_device_is_a_one_line_error() -> None:
    with pytest.raises(ParameterError, match="cannot open") as err:
        Endpoint("/dev/ttyUSB_aheadcover_missing,57600", "UAV link")
    assert "\n" not in str(err.value)
