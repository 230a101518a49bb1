"""Memory a step will need, checked against a limit before it allocates (docs/quality.md, "Limits").

Every step whose memory grows with its input (a corridor raster, an OPTW pre-solve, a MILP, a
visibility sampling) calls :func:`check_memory` with an estimate of the *extra* bytes its peak
holds, counted from the arrays it allocates (byte counts measured in
``benchmarks/resources/bench_memory.py``). The check adds the process's resident memory at that
moment and refuses, before any large allocation, when the sum exceeds the limit: one line that
names the input driving the need and what would fit.

The limit is ``--max-memory`` on the command line (or :func:`memory_limit` in the library, or
the environment variable ``AHEADCOVER_MAX_MEMORY``); by default :data:`DEFAULT_FRACTION` of what
the machine has available when the first check runs (the kernel's ``MemAvailable``, capped by a
cgroup limit and by the address space an ``RLIMIT_AS``/``RLIMIT_DATA`` leaves), plus what the
process already holds.

Setting ``AHEADCOVER_RESOURCE_LOG=FILE`` appends one JSON line per check (the benchmark compares
them with the measured peak).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import resource
from collections.abc import Iterator
from contextvars import ContextVar
from dataclasses import dataclass

from aheadcover.errors import ParameterError

#: Share of the available memory a run may use by default.
DEFAULT_FRACTION = 0.8
#: Environment variable with a memory limit (same syntax as ``--max-memory``).
ENV_MAX_MEMORY = "AHEADCOVER_MAX_MEMORY"
#: Environment variable naming a file to which every check appends a JSON line.
ENV_RESOURCE_LOG = "AHEADCOVER_RESOURCE_LOG"
#: Smallest limit accepted: the interpreter and the libraries alone hold about 200 MB.
MIN_LIMIT_BYTES = 64 * 1024**2
#: Largest limit accepted (1 PiB).
MAX_LIMIT_BYTES = 1024**5
#: Memory the compiled (numba) kernels take the first time a process runs them [bytes],
#: measured: 42 MiB loading them from numba's cache. Counted by the steps that run them.
JIT_BYTES = 48 * 1024**2

_limit: ContextVar[int | None] = ContextVar("aheadcover_memory_limit", default=None)
_UNITS = {"": 1, "B": 1, "K": 1024, "KB": 1000, "KIB": 1024, "M": 1024**2, "MB": 1000**2,
          "MIB": 1024**2, "G": 1024**3, "GB": 1000**3, "GIB": 1024**3, "T": 1024**4,
          "TB": 1000**4, "TIB": 1024**4}


class ResourceLimitError(ParameterError):
    """A step would need more memory than the limit allows (exit status 2)."""


@dataclass(frozen=True)
class MemoryCheck:
    """One check: what it was for, the process's memory then, the extra need, the limit."""

    what: str
    rss_bytes: int
    need_bytes: int
    limit_bytes: int

    @property
    def total_bytes(self) -> int:
        """The process's memory plus the extra need [bytes]."""
        return self.rss_bytes + self.need_bytes


def parse_size(text: str) -> int:
    """Bytes of ``'4G'``, ``'512 MiB'``, ``'2.5GB'`` or ``'1000000'`` (K/M/G/T are binary)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    unit = m.group(2).upper() if m else ""
    if m is None or unit not in _UNITS:
        raise ParameterError(f"memory size must be a number with an optional unit (B, K, M, G, "
                             f"T, MB, GiB, ...), got {text!r}")
    value = float(m.group(1)) * _UNITS[unit]
    if not MIN_LIMIT_BYTES <= value <= MAX_LIMIT_BYTES:
        raise ParameterError(f"memory limit must be between {mib(MIN_LIMIT_BYTES)} and 1 PiB, "
                             f"got {text!r}")
    return int(value)


def mib(n: float) -> str:
    """``n`` bytes as a short text (MiB below 10 GiB, else GiB)."""
    return f"{n / 1024**2:,.0f} MiB" if n < 10 * 1024**3 else f"{n / 1024**3:,.1f} GiB"


def process_rss_bytes() -> int:
    """Resident memory of this process now [bytes] (its peak so far where /proc is missing)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return int(peak if os.uname().sysname == "Darwin" else peak * 1024)


def _cgroup_limit_bytes() -> int | None:
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            with open(path, encoding="ascii") as f:
                text = f.read().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 2**60:
            return int(text)
    return None


def available_memory_bytes() -> int:
    """Memory the machine can give a new allocation now [bytes].

    ``MemAvailable``, capped by a cgroup limit; the physical memory where /proc/meminfo is
    missing.
    """
    avail: int | None = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError):
            avail = 4 * 1024**3
    cg = _cgroup_limit_bytes()
    if cg is not None:
        avail = min(avail, max(0, cg - process_rss_bytes()))
    room = _address_space_room_bytes()
    if room is not None:
        avail = min(avail, room)
    return int(avail)


def _address_space_room_bytes() -> int | None:
    """Address space left under ``RLIMIT_AS`` / ``RLIMIT_DATA`` [bytes], None without such a limit.

    Such limits come from ``ulimit -v`` and batch systems; every new array takes as much of
    the address space as of resident memory.
    """
    rooms = []
    for lim in (resource.RLIMIT_AS, getattr(resource, "RLIMIT_DATA", None)):
        if lim is None:
            continue
        soft = resource.getrlimit(lim)[0]
        if soft == resource.RLIM_INFINITY or soft <= 0:
            continue
        try:
            with open("/proc/self/statm", encoding="ascii") as f:
                vms = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, IndexError):
            vms = process_rss_bytes()
        rooms.append(max(0, soft - vms))
    return min(rooms) if rooms else None


def default_memory_limit() -> int:
    """The limit when none is set [bytes].

    ``AHEADCOVER_MAX_MEMORY``, else what the process holds plus :data:`DEFAULT_FRACTION` of
    the available memory.
    """
    env = os.environ.get(ENV_MAX_MEMORY)
    if env:
        return parse_size(env)
    return process_rss_bytes() + int(DEFAULT_FRACTION * available_memory_bytes())


def current_memory_limit() -> int:
    """The limit in force (set by :func:`memory_limit`, else the default, fixed at first use)."""
    limit = _limit.get()
    if limit is None:
        limit = default_memory_limit()
        _limit.set(limit)
    return limit


@contextlib.contextmanager
def memory_limit(limit_bytes: int | None) -> Iterator[int]:
    """Run the block with a memory limit of ``limit_bytes`` (``None``: the default)."""
    value = default_memory_limit() if limit_bytes is None else int(limit_bytes)
    token = _limit.set(value)
    try:
        yield value
    finally:
        _limit.reset(token)


def check_memory(what: str, need_bytes: float, driver: str, advice: str,
                 limit_bytes: int | None = None) -> MemoryCheck:
    """Refuse ``what`` if the process's memory now plus ``need_bytes`` exceeds the limit.

    Parameters
    ----------
    what : str
        The step, as the message names it ("a 0.5 m raster of this corridor").
    need_bytes : float
        Extra bytes the step's peak holds beyond what the process holds now.
    driver : str
        The input sizes behind the need ("20,421,810 grid cells, 8,101,429 corridor cells").
    advice : str
        What would fit ("use a cell of at least 0.8 m").
    limit_bytes : int, optional
        Overrides the limit in force.

    Raises
    ------
    ResourceLimitError
    """
    limit = current_memory_limit() if limit_bytes is None else int(limit_bytes)
    chk = MemoryCheck(what, process_rss_bytes(), int(need_bytes), limit)
    log = os.environ.get(ENV_RESOURCE_LOG)
    if log:
        with contextlib.suppress(OSError), open(log, "a", encoding="utf-8") as f:
            f.write(json.dumps({"what": what, "rss_bytes": chk.rss_bytes,
                                "need_bytes": chk.need_bytes, "total_bytes": chk.total_bytes,
                                "limit_bytes": limit}) + "\n")
    if chk.total_bytes > limit:
        raise ResourceLimitError(
            f"{what} needs about {mib(chk.total_bytes)} ({driver}), over the memory limit of "
            f"{mib(limit)} (--max-memory); {advice}")
    return chk
