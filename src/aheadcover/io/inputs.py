"""Reading input files with limits: a regular file, at most so many bytes, one-line errors.

Every reader of a user's file goes through :func:`read_input_bytes` / :func:`read_input_text`,
so that ``/dev/zero``, a FIFO, a directory or a multi-gigabyte file is refused before it is
read, instead of growing the process until the kernel kills it (issue 16, item 4).

The cap is :data:`MAX_INPUT_BYTES` (256 MiB: a day of 10 Hz GPS fixes in GPX is about
100 MB; the largest OPTW benchmark files are under 1 MB), or the environment variable
``AHEADCOVER_MAX_INPUT_BYTES`` for a larger one.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

from aheadcover.errors import FileFormatError

__all__ = ["MAX_INPUT_BYTES", "input_limit_bytes", "read_input_bytes", "read_input_text"]

#: Default largest input file [bytes].
MAX_INPUT_BYTES = 256 * 1024**2
_ENV = "AHEADCOVER_MAX_INPUT_BYTES"


def input_limit_bytes() -> int:
    """The input size cap: ``$AHEADCOVER_MAX_INPUT_BYTES`` if set, else :data:`MAX_INPUT_BYTES`."""
    raw = os.environ.get(_ENV)
    if raw is None or not raw.strip():
        return MAX_INPUT_BYTES
    try:
        value = int(raw)
    except ValueError:
        raise FileFormatError(f"{_ENV} must be a whole number of bytes, got {raw!r}") from None
    if value < 1:
        raise FileFormatError(f"{_ENV} must be >= 1, got {raw!r}")
    return value


def _size(n: int) -> str:
    return f"{n / 1024**2:,.1f} MiB" if n >= 1024**2 else f"{n:,} bytes"


def read_input_bytes(path: str | os.PathLike[str], what: str) -> bytes:
    """The bytes of the regular file ``path``, at most :func:`input_limit_bytes` of them.

    ``what`` names the file in messages ("route", "world", …).

    Raises
    ------
    FileFormatError
        If the file is missing, is not a regular file (a device, FIFO, socket or folder),
        is larger than the cap (checked before reading, and again while reading, for a file
        that grows), or cannot be read.
    """
    p = Path(path)
    cap = input_limit_bytes()
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block
    except FileNotFoundError:
        raise FileFormatError(f"{what} file not found: {p}") from None
    except IsADirectoryError:
        raise FileFormatError(f"{what} file {p} is a folder, not a file") from None
    except OSError as exc:
        raise FileFormatError(f"cannot read {what} file {p}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise FileFormatError(f"{what} file {p} is a folder, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise FileFormatError(f"{what} file {p} is not a regular file (a device, pipe or "
                                  "socket); give a file")
        if st.st_size > cap:
            raise FileFormatError(f"{what} file {p} is {_size(st.st_size)}, over the limit of "
                                  f"{_size(cap)} (raise it with {_ENV})")
        with os.fdopen(fd, "rb", closefd=True) as f:
            fd = -1
            data = f.read(cap + 1)
    except OSError as exc:
        raise FileFormatError(f"cannot read {what} file {p}: {exc.strerror or exc}") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > cap:
        raise FileFormatError(f"{what} file {p} grew past the limit of {_size(cap)} while it "
                              f"was read (raise it with {_ENV})")
    return data


def read_input_text(path: str | os.PathLike[str], what: str) -> str:
    """:func:`read_input_bytes` decoded as UTF-8 (a leading byte-order mark is dropped)."""
    data = read_input_bytes(path, what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{what} file {path} is not UTF-8 text (byte {exc.start})") from None


def has_bool(value: object, depth: int = 0) -> bool:
    """Whether a parsed JSON/TOML value holds a boolean in its (nested) lists.

    ``true`` is not the number 1: ``np.asarray([[true, 0]], dtype=float)`` would read it as one,
    so readers of coordinates refuse booleans first (issue 16, item 7).
    """
    if isinstance(value, bool):
        return True
    if isinstance(value, list | tuple) and depth < 64:
        return any(has_bool(v, depth + 1) for v in value)
    return False


#: Deepest nesting of lists and objects accepted in an input document (ours need at most 6).
MAX_NESTING = 64


def _parse(loads: Any, text: str, where: str) -> Any:
    try:
        obj = loads(text)
    except RecursionError:
        raise FileFormatError(f"{where}: nested too deeply (at most {MAX_NESTING} levels)") from None
    check_nesting(obj, where)
    return obj


def parse_json(text: str, where: str) -> Any:
    """``json.loads`` of an input, refusing documents nested deeper than :data:`MAX_NESTING`.

    A deeply nested document (``[[[[…]]]]``) made ``json.loads`` raise RecursionError, an
    internal error; now it is a one-line :class:`FileFormatError`. Syntax errors propagate as
    ``json.JSONDecodeError`` for the caller's own message.
    """
    import json

    return _parse(json.loads, text, where)


def parse_toml(text: str, where: str) -> dict[str, Any]:
    """``tomllib.loads`` with the nesting limit of :func:`parse_json`."""
    import tomllib

    out: dict[str, Any] = _parse(tomllib.loads, text, where)
    return out


def check_nesting(obj: object, where: str, max_depth: int = MAX_NESTING) -> None:
    """Raise :class:`FileFormatError` if ``obj`` nests lists/dicts deeper than ``max_depth``."""
    stack: list[tuple[object, int]] = [(obj, 0)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict):
            children = list(value.values())
        elif isinstance(value, list):
            children = value
        else:
            continue
        if depth >= max_depth:
            raise FileFormatError(f"{where}: nested too deeply (at most {max_depth} levels)")
        stack.extend((c, depth + 1) for c in children)
