"""One MAVLink connection of the live link: non-blocking reads, logged sends, our heartbeat.

A thin layer over pymavlink's ``mavutil.mavlink_connection`` (MAVLink 2, the ``common``
dialect). Connection strings are pymavlink's: ``udpin:HOST:PORT`` (listen; what we send goes to
every peer heard on it — what a ground station uses for PX4 SITL's 14540 / 14550), ``udpout:HOST:PORT``,
``tcp:HOST:PORT``, ``tcpin:HOST:PORT``, or a serial device ``/dev/ttyUSB0[,BAUD]`` (default
57600, the usual telemetry-radio rate). Every message read or sent goes to the link's
:class:`~aheadcover.live.mavlink.tlog.Tlog`. Nothing here blocks: :meth:`Endpoint.poll` returns
what has arrived, at most ``max_messages`` of it, so a flood cannot stall the caller's loop.
"""

from __future__ import annotations

import os
import re
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from aheadcover.errors import ParameterError
from aheadcover.live.mavlink.tlog import Tlog

#: Our MAVLink identity: a ground-control station (MAV_COMP_ID_MISSIONPLANNER).
GCS_SYSTEM_ID, GCS_COMPONENT_ID = 255, 190
#: Seconds between our HEARTBEATs on each link.
HEARTBEAT_PERIOD_S = 1.0
#: Default baud rate of a serial device.
DEFAULT_BAUD = 57600
#: Most messages one :meth:`Endpoint.poll` returns.
MAX_POLL = 2000

_NET = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):([^:\s]*):(\d{1,5})$")
_SERIAL = re.compile(r"^(/dev/[^\s,]+|COM\d+)(?:,(\d+))?$")


def check_connection(conn: str, what: str) -> str:
    """``conn`` if it is a connection string this link opens, else a one-line ParameterError."""
    m = _NET.match(conn)
    if m:
        port = int(m.group(3))
        if not 0 < port < 65536:
            raise ParameterError(f"{what}: port {port} is outside 1–65535 in {conn!r}")
        return conn
    if _SERIAL.match(conn):
        return conn
    raise ParameterError(f"{what}: {conn!r} is not a MAVLink connection (udpin:HOST:PORT, "
                         "udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or a serial "
                         "device such as /dev/ttyUSB0,57600)")


@contextmanager
def mavlink2() -> Iterator[Any]:
    """The ``mavutil`` of pymavlink set to MAVLink 2 and the common dialect, then put back.

    pymavlink chooses the wire protocol from the environment (``MAVLINK20``) and keeps one
    current dialect for the whole process; a connection keeps the ones it was made with, so
    they are set only while it is made and the rest of the process is left as it was.
    """
    from pymavlink import mavutil

    env, dialect = os.environ.get("MAVLINK20"), mavutil.current_dialect
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("common")
    try:
        yield mavutil
    finally:
        if env is None:
            del os.environ["MAVLINK20"]
        else:
            os.environ["MAVLINK20"] = env
        mavutil.set_dialect(dialect)


class Endpoint:
    """A MAVLink connection: :meth:`poll` what arrived, :meth:`send`, :meth:`heartbeat`.

    Parameters
    ----------
    conn : str
        A connection string (:func:`check_connection`).
    name : str
        What the link is, for messages (``'GV link'``, ``'UAV link'``).
    tlog : Tlog, optional
        Where every message in and out is logged.
    """

    def __init__(self, conn: str, name: str, tlog: Tlog | None = None) -> None:
        check_connection(conn, name)
        self.name, self.conn_str, self.tlog = name, conn, tlog
        device, baud = conn, DEFAULT_BAUD
        ms = _SERIAL.match(conn)
        if ms:
            device, baud = ms.group(1), int(ms.group(2) or DEFAULT_BAUD)
        with mavlink2() as mavutil:
            try:
                self._conn = mavutil.mavlink_connection(
                    device, baud=baud, source_system=GCS_SYSTEM_ID,
                    source_component=GCS_COMPONENT_ID, dialect="common", autoreconnect=True)
            except (OSError, ValueError) as exc:
                raise ParameterError(f"{name}: cannot open {conn!r} ({exc})") from None
            self._mav = mavutil.mavlink
        self._next_heartbeat = 0.0
        self._lock = threading.Lock()  # the setpoint thread sends while the loop reads
        self.sent = 0
        self.received = 0
        self.bad = 0
        self.send_errors = 0
        self.last_error: str | None = None

    @property
    def mav(self) -> Any:
        """The pymavlink dialect module (message classes and enums)."""
        return self._mav

    def poll(self, max_messages: int = MAX_POLL) -> list[Any]:
        """The messages that have arrived: at most ``max_messages`` reads (BAD_DATA skipped, counted)."""
        out: list[Any] = []
        for _ in range(max_messages):  # reads, not messages: a flood of garbage is bounded too
            if self._conn is None:
                break
            try:
                with self._lock:  # recv changes what send reads (udpin's set of peers)
                    msg = self._conn.recv_msg()
            except (OSError, ValueError) as exc:  # a closed TCP peer, a serial glitch
                self.last_error = str(exc)
                break
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                self.bad += 1
                continue
            self.received += 1
            if self.tlog is not None:
                self.tlog.write(msg)
            out.append(msg)
        return out

    def send(self, msg: Any) -> bool:
        """Pack ``msg`` with our identity and send it; False (and counted) if the link refused."""
        with self._lock:
            if self._conn is None:
                return False
            try:
                self._conn.mav.send(msg)
            except (OSError, ValueError) as exc:
                self.send_errors += 1
                self.last_error = str(exc)
                return False
            self.sent += 1
            if self.tlog is not None:
                self.tlog.write(msg)
            return True

    def heartbeat(self, now_s: float | None = None) -> None:
        """Send our GCS HEARTBEAT if :data:`HEARTBEAT_PERIOD_S` has passed since the last."""
        now = time.monotonic() if now_s is None else now_s
        if now < self._next_heartbeat:
            return
        self._next_heartbeat = now + HEARTBEAT_PERIOD_S
        m = self._mav
        self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0,
                                              m.MAV_STATE_ACTIVE, 3))

    def close(self) -> None:
        """Close the connection (idempotent)."""
        lock = getattr(self, "_lock", None)
        if lock is None:  # __init__ failed before the connection existed
            return
        with lock:
            conn, self._conn = getattr(self, "_conn", None), None
        if conn is not None:
            try:
                conn.close()
            except OSError:
                pass
