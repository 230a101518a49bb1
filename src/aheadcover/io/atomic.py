"""Atomic file output: write to a temporary file beside the target, then rename.

A reader of the target sees either the old file or the whole new one; an interrupted write
(an error, Ctrl-C, SIGTERM, a full disk) leaves the old file as it was and no temporary file
behind. A writer killed outright (SIGKILL, a crash of the machine) may leave its temporary file,
never a half-written target. Temporary files are named ``.NAME.aheadcover~HOST~PID~XXXX.tmp``
so that the next write of ``NAME`` can recognise them safely: it removes those of this host
whose process no longer runs, and leaves every other file alone.
"""

from __future__ import annotations

import os
import re
import socket
import tempfile
from collections.abc import Callable
from pathlib import Path

from aheadcover.errors import FileFormatError


def _mode_for(path: Path) -> int:
    """Permissions for the new file: the old file's, else rw-r--r-- (mkstemp makes rw-------)."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        return 0o644


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", socket.gethostname() or "host")


def _temp_prefix(path: Path) -> str:
    return f".{path.name}.aheadcover~{_host()}~{os.getpid()}~"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike[str]) -> list[Path]:
    """Remove temporary files of ``path`` left by killed writers on this host; return them.

    Only files named as this module names them (``.NAME.aheadcover~HOST~PID~…``) with this
    host's name and the id of a process that no longer exists are removed.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    pattern = re.compile(r"\." + re.escape(path.name) + r"\.aheadcover~" + re.escape(_host())
                         + r"~(\d+)~[^/]*$")
    removed: list[Path] = []
    try:
        names = os.listdir(parent)
    except OSError:
        return removed
    for name in names:
        m = pattern.match(name)
        if m and int(m.group(1)) != os.getpid() and not _alive(int(m.group(1))):
            try:
                (parent / name).unlink()
                removed.append(parent / name)
            except OSError:
                pass
    return removed


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old file or the whole new one."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path)
        fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=".tmp", dir=parent)
    except OSError as exc:
        raise FileFormatError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        os.fchmod(fd, _mode_for(path))
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:  # also Ctrl-C: never leave the temporary file behind
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise FileFormatError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` as UTF-8 to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def replace_from_temp(path: str | os.PathLike[str], write: Callable[[Path], None],
                      suffix: str = ".tmp") -> None:
    """Atomically create ``path`` with a writer that needs a file name (e.g. an external tool).

    ``write(tmp)`` must write the whole file at ``tmp`` (a fresh name beside ``path`` ending
    in ``suffix``, so tools that look at the extension see the right one); it is then
    fsynced and renamed over ``path``. If ``write`` raises, ``tmp`` is removed and the
    exception propagates (an :class:`OSError` as :class:`FileFormatError`).
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path)
        fd, name = tempfile.mkstemp(prefix=_temp_prefix(path), suffix=suffix, dir=parent)
        os.close(fd)
    except OSError as exc:
        raise FileFormatError(f"cannot write {path}: {exc.strerror or exc}") from None
    tmp = Path(name)
    try:
        os.chmod(tmp, _mode_for(path))
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise FileFormatError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise
