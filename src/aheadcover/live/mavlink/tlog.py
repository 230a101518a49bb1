"""The ``.tlog`` of a live link: every MAVLink message in and out, as pymavlink writes them.

A telemetry log is the concatenation of records ``<8-byte big-endian microseconds since the Unix
epoch><the message's bytes on the wire>`` — the format of ``mavutil``'s ``setup_logfile``,
QGroundControl's and MAVProxy's logs, which ``mavutil.mavlink_connection('run.tlog')``,
``mavlogdump.py`` and MAVExplorer read. pymavlink's own logger records only what it receives;
this one records both directions (a received message carries its sender's system id, a sent one
ours), so a log replays the whole conversation.
"""

from __future__ import annotations

import struct
import threading
import time
from pathlib import Path
from typing import Any, BinaryIO

from aheadcover.errors import FileFormatError

#: Records buffered before the log is flushed to disk (also flushed every FLUSH_S).
FLUSH_RECORDS = 256
#: Longest time a record stays in the buffer [s].
FLUSH_S = 1.0


class Tlog:
    """An append-only ``.tlog`` writer; :meth:`close` (or the context manager) flushes it.

    Parameters
    ----------
    path : str or Path
        The file; an existing one is replaced.

    Raises
    ------
    FileFormatError
        When the file cannot be opened for writing.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self._f: BinaryIO | None = self.path.open("wb")
        except OSError as exc:
            raise FileFormatError(f"{self.path}: cannot write the telemetry log "
                                  f"({exc.strerror or exc})") from None
        self._pending = 0
        self._flushed = time.monotonic()
        self._lock = threading.Lock()  # two links and the setpoint thread write to one log
        self.records = 0

    def write(self, msg: Any, t_unix_s: float | None = None) -> None:
        """Append one message (a pymavlink message that has been packed or received)."""
        buf = msg.get_msgbuf()
        with self._lock:
            t = time.time() if t_unix_s is None else t_unix_s  # in the lock: records in order
            if self._f is None or not buf:
                return
            self._f.write(struct.pack(">Q", int(t * 1e6)) + bytes(buf))
            self.records += 1
            self._pending += 1
            now = time.monotonic()
            if self._pending >= FLUSH_RECORDS or now - self._flushed >= FLUSH_S:
                self._f.flush()
                self._pending, self._flushed = 0, now

    def close(self) -> None:
        """Flush and close (idempotent)."""
        with self._lock:
            if self._f is not None:
                self._f.close()
                self._f = None

    def __enter__(self) -> Tlog:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
