"""Where a sweep's trials run: the worker side and the executors (issue 8).

A *trial spec* (:func:`trial_spec`, a plain dict that pickles to any worker) names a trial
function by ``module:qualname``, its parameters, seed and limits. :func:`execute_trial` runs one
on a worker under its wall-clock limit and returns its :class:`TrialRecord` as a dict; it never
raises for a failing trial. An :class:`Executor` takes the specs and yields one record per
trial as the trials finish; :data:`EXECUTORS` finds the executor of an :class:`ExecutorSpec`.
Nothing here knows an experiment: the trial functions are imported by name on the workers.

Executors
---------
``local`` (default)
    ``concurrent.futures.ProcessPoolExecutor`` with ``workers`` processes (forkserver
    start method where available).
``dask``
    An existing Dask distributed scheduler, ``scheduler="tcp://HOST:8786"`` (or
    ``tls://…`` with a :func:`dask_security`), or an existing ``client``.
``dask-local``
    A ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes on
    the loopback interface, closed at the end.
``inline``
    The calling thread, one trial after another (debugging, baselines).

Faults
------
* A trial that raises is stored with status ``error`` and its error text; the sweep goes on.
* A worker process that dies mid-trial: the trial runs again elsewhere. Dask does this
  itself (``distributed.scheduler.allowed-failures``); the local executor rebuilds its
  pool and resubmits the trials that were in flight. A trial whose worker died more than
  ``max_worker_failures`` times is stored as ``crashed``.
* Wall-clock limit: the worker interrupts the trial at the limit (``SIGALRM`` in a process's
  main thread, an asynchronous exception in a Dask worker thread) and the row is stored as
  ``timeout``. Code stuck in C that does not return to the interpreter cannot be interrupted
  so; ``hard_grace_s`` later the local executor kills the worker process and Dask restarts
  the worker (through its nanny), and the row is stored as ``timeout`` all the same.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import functools
import hashlib
import importlib
import multiprocessing
import operator
import os
import queue
import re
import signal
import socket
import sys
import threading
import time
import traceback
import uuid
import warnings
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from aheadcover.errors import (
    InputError,
    ParameterError,
    check_choice,
    check_nonnegative,
    check_positive,
)
from aheadcover.experiments.store import TrialRecord, canonical_json
from aheadcover.experiments.sweeps import Sweep, Trial
from aheadcover.io.jsonvalues import json_safe

__all__ = ["EXECUTORS", "MAX_WORKER_FAILURES", "DaskExecutor", "Executor", "ExecutorSpec",
           "InlineExecutor", "LocalExecutor", "TrialSpec", "TrialTimeout", "check_count",
           "check_scheduler_address", "code_version", "dask_security", "execute_trial",
           "open_executor", "trial_spec", "wall_clock_limit"]

#: Worker deaths a trial survives before it is stored as ``crashed`` (as Dask's default).
MAX_WORKER_FAILURES = 3

#: One trial as the executors send it to a worker (:func:`trial_spec`).
TrialSpec = dict[str, Any]


class TrialTimeout(BaseException):
    """Raised inside a trial at its wall-clock limit.

    A BaseException, so trial code's ``except Exception`` does not swallow it.
    """


# ---------------------------------------------------------------------- worker side
@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """``aheadcover`` version plus a short SHA-256 of its Python sources, e.g. ``0.1.0+1a2b…``."""
    import aheadcover

    root = Path(aheadcover.__file__).parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        try:
            data = f.read_bytes()
        except OSError:  # pragma: no cover - a file removed while we scan
            continue
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(data)
    return f"{aheadcover.__version__}+{h.hexdigest()[:12]}"


@functools.lru_cache(maxsize=64)
def _resolve(ref: str) -> Callable[[Mapping[str, Any], int], Mapping[str, Any]]:
    module, _, qualname = ref.partition(":")
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise InputError(f"trial function {ref} is not callable")
    fn: Callable[[Mapping[str, Any], int], Mapping[str, Any]] = obj
    return fn


def _set_async_exc(thread_id: int, exc: type[BaseException] | None) -> None:
    fn = ctypes.pythonapi.PyThreadState_SetAsyncExc
    fn.argtypes = (ctypes.c_ulong, ctypes.py_object)
    fn.restype = ctypes.c_int
    fn(ctypes.c_ulong(thread_id), ctypes.py_object(exc) if exc is not None else ctypes.py_object())


@contextmanager
def wall_clock_limit(limit_s: float | None) -> Iterator[None]:
    """Raise :class:`TrialTimeout` in the calling thread after ``limit_s`` seconds.

    In a process's main thread this is ``SIGALRM`` (which also interrupts sleeps and
    blocking system calls); in any other thread (a Dask worker thread) an asynchronous
    exception delivered at the next bytecode. Neither interrupts a long call into C;
    the executors' hard limits cover that.

    In a non-main thread that runs under a trace function (coverage, a debugger) the
    soft limit is not armed, with a :class:`RuntimeWarning`: there an asynchronous
    exception livelocks CPython 3.11's evaluation loop (measured: the traced thread spins
    holding the GIL and the whole process hangs), so only the hard limits apply.
    """
    if limit_s is None:
        yield
        return
    limit = float(limit_s)
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
        def on_alarm(signum: int, frame: Any) -> None:
            raise TrialTimeout

        old = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, max(limit, 1e-6))
        try:
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
        return
    if sys.gettrace() is not None:
        warnings.warn("wall-clock limit not armed in a traced thread (coverage or a "
                      "debugger); the executor's hard limit still applies", RuntimeWarning,
                      stacklevel=3)
        yield
        return
    tid = threading.get_ident()
    lock = threading.Lock()
    armed = [True]

    def fire() -> None:
        with lock:
            if armed[0]:
                _set_async_exc(tid, TrialTimeout)

    timer = threading.Timer(limit, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        with lock:
            armed[0] = False
        timer.cancel()
        _set_async_exc(tid, None)  # clear a pending, undelivered TrialTimeout


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _error_text(exc: BaseException, limit: int = 4000) -> str:
    tb = traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-6)
    text = f"{type(exc).__name__}: {exc}\n" + "".join(tb[1:-1])
    return text[:limit]


def trial_spec(sweep: Sweep, t: Trial, task_id: int, time_limit_s: float | None) -> TrialSpec:
    """What a worker needs to run trial ``t`` of ``sweep`` (``task_id`` numbers it in the run)."""
    key = sweep.solver_time_limit_key
    return {"experiment": sweep.name, "trial_ref": sweep.trial_ref, "version": sweep.version,
            "params": t.params, "seed": t.seed, "param_hash": t.param_hash, "task_id": task_id,
            "time_limit_s": time_limit_s, "attempt": 1,
            "solver_time_limit_s": t.params.get(key) if key else None}


def execute_trial(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Run one trial under its wall-clock limit; returns the :class:`TrialRecord` as a dict.

    This is what every executor runs on its workers. It never raises for a failing
    trial: the failure is the record's status and error.
    """
    started_at, t0 = _now(), time.perf_counter()
    limit = spec.get("time_limit_s")
    status, result, error = "ok", None, None
    try:
        fn = _resolve(spec["trial_ref"])
        try:
            with wall_clock_limit(limit):
                out = fn(dict(spec["params"]), int(spec["seed"]))
        except TrialTimeout:
            status, error = "timeout", f"stopped at the wall-clock limit of {limit:g} s"
        else:
            if not isinstance(out, Mapping):
                raise InputError(f"trial returned {type(out).__name__}, not a dict")
            result = json_safe(dict(out))
            canonical_json(result)
    except TrialTimeout:  # delivered just after the trial returned
        status, result, error = "timeout", None, f"stopped at the wall-clock limit of {limit:g} s"
    except Exception as exc:
        status, result, error = "error", None, _error_text(exc)
    return TrialRecord(
        experiment=spec["experiment"], param_hash=spec["param_hash"], seed=int(spec["seed"]),
        params=dict(spec["params"]), status=status, result=result, error=error,
        code_version=f"{code_version()}/{spec['experiment']}@v{spec.get('version', 1)}",
        wall_time_s=time.perf_counter() - t0, time_limit_s=limit,
        solver_time_limit_s=spec.get("solver_time_limit_s"), attempts=int(spec.get("attempt", 1)),
        worker=f"{socket.gethostname()}:{os.getpid()}", started_at=started_at,
        finished_at=_now()).to_dict()


def _synthetic(spec: Mapping[str, Any], status: str, error: str, wall_s: float = 0.0
               ) -> TrialRecord:
    """A record the coordinator writes for a trial whose worker could not report."""
    return TrialRecord(
        experiment=spec["experiment"], param_hash=spec["param_hash"], seed=int(spec["seed"]),
        params=dict(spec["params"]), status=status, error=error,
        code_version=f"{code_version()}/{spec['experiment']}@v{spec.get('version', 1)}",
        wall_time_s=wall_s, time_limit_s=spec.get("time_limit_s"),
        solver_time_limit_s=spec.get("solver_time_limit_s"), attempts=int(spec.get("attempt", 1)),
        worker=None, started_at=None, finished_at=_now())


def _hard_grace(limit: float | None, grace: float | None) -> float:
    if grace is not None:
        return grace
    return max(2.0, 0.25 * (limit or 0.0))


def _cpu_count() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_count(name: str, value: Any, least: int, most: int | None = None) -> int:
    """Return ``value`` as an int if it is an integer (not a bool) in ``[least, most]``.

    Else raise :class:`ParameterError`. For the counts of the run and executor options.
    """
    try:
        n = None if isinstance(value, bool) else operator.index(value)
    except TypeError:
        n = None
    if n is None or n < least or (most is not None and n > most):
        span = f">= {least}" if most is None else f"in {least}..{most}"
        raise ParameterError(f"{name} must be an integer {span}, got {value!r}")
    return n


# ---------------------------------------------------------------------- the executors
@dataclass(frozen=True)
class ExecutorSpec:
    """Where the trials run: an executor of :data:`EXECUTORS` and its settings.

    Parameters
    ----------
    name : {"local", "dask", "dask-local", "inline"}
    workers : int, optional
        Local processes / LocalCluster workers (default: the CPUs available).
    scheduler : str, optional
        Dask scheduler address (``tcp://HOST:8786`` or ``tls://…``) for ``dask``.
    client : distributed.Client, optional
        An existing Dask client (with ``dask``); not closed here.
    security : distributed.security.Security, optional
        TLS settings for the scheduler (:func:`dask_security`).
    max_worker_failures : int
        Worker deaths one trial may cause before it is stored as ``crashed``.
    hard_grace_s : float, optional
        How long past the limit a stuck trial's worker is killed (default max(2 s, limit/4)).
    connect_timeout_s : float
        How long to wait for the Dask scheduler [s].
    """

    name: str = "local"
    workers: int | None = None
    scheduler: str | None = None
    client: Any = None
    security: Any = None
    max_worker_failures: int = MAX_WORKER_FAILURES
    hard_grace_s: float | None = None
    connect_timeout_s: float = 30.0

    def __post_init__(self) -> None:
        check_choice("executor", self.name, tuple(EXECUTORS))
        if self.workers is not None:
            check_count("workers", self.workers, 1)
        check_count("max_worker_failures", self.max_worker_failures, 0)
        if self.hard_grace_s is not None:
            check_nonnegative("hard_grace_s", self.hard_grace_s)
        check_positive("connect_timeout_s", self.connect_timeout_s)
        if self.client is not None and self.name != "dask":
            raise ParameterError("a Dask client can only be given with executor 'dask'")
        if self.name == "dask" and self.client is None:
            if not self.scheduler:
                raise ParameterError("executor 'dask' needs a scheduler address, "
                                     "e.g. tcp://HOST:8786 (or use executor 'dask-local')")
            check_scheduler_address(self.scheduler)


class Executor(ABC):
    """Runs trial specs on workers and yields their records as they finish."""

    #: The executor's name in :data:`EXECUTORS`.
    name: str = "?"
    #: Trials it runs at the same time.
    slots: int = 1

    @abstractmethod
    def run(self, specs: Sequence[TrialSpec]) -> Iterator[TrialRecord]:
        """Run every spec; yield one record per spec, in the order they finish."""

    @abstractmethod
    def close(self, abort: bool = False) -> None:
        """Release the workers (``abort``: the run stopped early, kill what still runs)."""

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """``executor``, ``workers`` and what else the run's summary reports about it."""


class InlineExecutor(Executor):
    """The calling thread, one trial after another."""

    name = "inline"

    def __init__(self, spec: ExecutorSpec) -> None:
        pass

    def run(self, specs: Sequence[TrialSpec]) -> Iterator[TrialRecord]:
        """Run the specs one after another in this thread, yielding each record."""
        for spec in specs:
            yield TrialRecord.from_dict(execute_trial(spec))

    def close(self, abort: bool = False) -> None:
        """Nothing to release."""
        pass

    def describe(self) -> dict[str, Any]:
        """``executor`` and ``workers`` (1)."""
        return {"executor": self.name, "workers": self.slots}


# -- local pool workers
_START_QUEUE: Any = None


def _pool_init(start_queue: Any, coordinator_pid: int) -> None:
    global _START_QUEUE
    _START_QUEUE = start_queue
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the coordinator's to handle
    # one process per core: keep BLAS/OpenMP single-threaded (as Dask's nanny does), set
    # before any trial imports numpy
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    threading.Thread(target=_exit_with_coordinator, args=(coordinator_pid, os.getppid()),
                     daemon=True, name="aheadcover-orphan-watch").start()


def _exit_with_coordinator(coordinator_pid: int, parent_pid: int, every_s: float = 0.25) -> None:
    """End this pool worker once the runner is gone.

    ``kill -9`` leaves workers blocked on a queue whose other end they hold themselves, so they
    would never see end-of-file.
    """
    while True:
        time.sleep(every_s)
        try:
            os.kill(coordinator_pid, 0)
            alive = os.getppid() == parent_pid
        except ProcessLookupError:
            alive = False
        except PermissionError:  # pragma: no cover - pid reused by another user's process
            alive = False
        if not alive:
            os._exit(3)


def _pool_entry(spec: Mapping[str, Any]) -> dict[str, Any]:
    if _START_QUEUE is not None:
        _START_QUEUE.put((spec["task_id"], os.getpid(), time.monotonic()))
    return execute_trial(spec)


@dataclass
class _LocalRun:
    """The state of one :meth:`LocalExecutor.run`."""

    todo: deque[TrialSpec]
    startq: Any
    inflight: dict[cf.Future[dict[str, Any]], TrialSpec] = field(default_factory=dict)
    #: task id -> (worker pid, monotonic start time) of the trials that started
    started: dict[int, tuple[int, float]] = field(default_factory=dict)
    #: trials that were running when a worker died beside others: which one killed it is
    #: unknown, so each runs alone until it ends, and only a death while a trial runs alone
    #: counts against it (an innocent neighbour was once stored as crashed)
    suspects: set[int] = field(default_factory=set)
    #: task id -> worker deaths while it ran alone
    failures: dict[int, int] = field(default_factory=dict)
    broken: bool = False


class LocalExecutor(Executor):
    """A process pool on this machine; rebuilt when a worker dies or a trial is stuck in C."""

    name = "local"

    def __init__(self, spec: ExecutorSpec) -> None:
        self.slots = int(spec.workers or _cpu_count())
        self.max_failures = spec.max_worker_failures
        self.hard_grace_s = spec.hard_grace_s
        methods = multiprocessing.get_all_start_methods()
        self._ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods
                                                else "spawn")
        if self._ctx.get_start_method() == "forkserver":
            self._ctx.set_forkserver_preload(["aheadcover.experiments.executors"])
        self._pool: cf.ProcessPoolExecutor | None = None
        self._pids: set[int] = set()
        self.pool_rebuilds = 0

    def _new_pool(self) -> tuple[cf.ProcessPoolExecutor, Any]:
        # a SimpleQueue writes in the calling thread: a Queue's feeder thread would not get
        # the GIL before a trial that is stuck in C, and its start would go unnoticed
        q = self._ctx.SimpleQueue()
        pool = cf.ProcessPoolExecutor(max_workers=self.slots, mp_context=self._ctx,
                                      initializer=_pool_init, initargs=(q, os.getpid()))
        self._pool = pool
        return pool, q

    def _kill_pool(self, pool: cf.ProcessPoolExecutor) -> None:
        procs = getattr(pool, "_processes", None) or {}
        pids = set(self._pids) | {p.pid for p in procs.values() if p.pid}
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        pool.shutdown(wait=True, cancel_futures=True)
        self._pids.clear()

    def run(self, specs: Sequence[TrialSpec]) -> Iterator[TrialRecord]:
        """Run the specs on the pool, yielding records as they finish; rebuild it when it breaks."""
        pool, startq = self._new_pool()
        r = _LocalRun(deque(specs), startq)
        while r.todo or r.inflight:
            r.broken = False
            self._submit(pool, r)
            timeout = 0.05 if any(s.get("time_limit_s") for s in r.inflight.values()) else 1.0
            done, _ = cf.wait(r.inflight, timeout=timeout, return_when=cf.FIRST_COMPLETED)
            self._drain(r)
            yield from self._collect(done, r)
            now = time.monotonic()
            killed = self._kill_stuck(r, now)
            if not (r.broken or killed):
                continue
            # the pool is (or will be) broken: everything in flight is lost; rebuild and resubmit
            self._kill_pool(pool)
            self._drain(r)
            yield from self._requeue_lost(r, killed, now)
            self.pool_rebuilds += 1
            r.startq.close()
            pool, r.startq = self._new_pool()
        pool.shutdown(wait=True)
        r.startq.close()
        self._pool = None

    def _submit(self, pool: cf.ProcessPoolExecutor, r: _LocalRun) -> None:
        """Fill the window of trials in flight (a suspect runs alone)."""
        while r.todo and len(r.inflight) < 2 * self.slots and not r.broken:
            alone = r.todo[0]["task_id"] in r.suspects
            if (alone and r.inflight) or any(x["task_id"] in r.suspects
                                             for x in r.inflight.values()):
                break  # a suspect runs alone
            spec = r.todo.popleft()
            try:
                r.inflight[pool.submit(_pool_entry, spec)] = spec
            except BrokenProcessPool:
                r.todo.appendleft(spec)
                r.broken = True
            if alone:
                break

    def _drain(self, r: _LocalRun) -> None:
        """Note the trials whose start the workers reported."""
        while True:
            try:
                if r.startq.empty():
                    return
                tid, pid, t = r.startq.get()
            except (OSError, EOFError, ValueError):
                return
            r.started[tid] = (pid, t)
            self._pids.add(pid)

    def _collect(self, done: set[cf.Future[dict[str, Any]]], r: _LocalRun
                 ) -> Iterator[TrialRecord]:
        for fut in done:
            spec = r.inflight.pop(fut)
            try:
                rec = fut.result()
            except BrokenProcessPool:
                r.broken = True
                r.inflight[fut] = spec  # handled with the others in _requeue_lost
                continue
            except Exception as exc:  # e.g. the spec could not be sent
                yield _synthetic(spec, "error", f"could not run the trial: {_error_text(exc)}")
            else:
                yield TrialRecord.from_dict(rec)
            r.started.pop(spec["task_id"], None)
            r.suspects.discard(spec["task_id"])

    def _kill_stuck(self, r: _LocalRun, now: float) -> set[int]:
        """Hard wall-clock limits: kill the worker process of a trial stuck past its limit.

        Returns the task ids of the trials whose worker was killed.
        """
        killed: set[int] = set()
        for spec in r.inflight.values():
            lim = spec.get("time_limit_s")
            st = r.started.get(spec["task_id"])
            if lim and st and now > st[1] + lim + _hard_grace(lim, self.hard_grace_s):
                killed.add(spec["task_id"])
                try:
                    os.kill(st[0], signal.SIGKILL)
                except ProcessLookupError:
                    pass
        return killed

    def _requeue_lost(self, r: _LocalRun, killed: set[int], now: float) -> Iterator[TrialRecord]:
        """After the pool broke: a record for each lost trial that is finished with.

        A lost trial is finished with if it was killed at its hard limit or its worker died too
        often; the others go back at the front of todo.
        """
        lost = list(r.inflight.values())
        r.inflight.clear()
        requeue = []
        running = [x["task_id"] for x in lost if x["task_id"] in r.started]
        for spec in lost:
            tid = spec["task_id"]
            st = r.started.pop(tid, None)
            if tid in killed:
                lim = spec["time_limit_s"]
                yield _synthetic(spec, "timeout",
                                 f"still running {_hard_grace(lim, self.hard_grace_s):g} s "
                                 f"after the wall-clock limit of {lim:g} s: worker killed",
                                 wall_s=now - st[1] if st else 0.0)
                continue
            if st is not None and not killed and len(running) > 1:
                r.suspects.add(tid)  # running beside others: not yet to blame
            elif st is not None and not killed:  # running alone when its worker died
                r.failures[tid] = r.failures.get(tid, 0) + 1
                if r.failures[tid] > self.max_failures:
                    yield _synthetic(spec, "crashed", f"its worker process died "
                                     f"{r.failures[tid]} times while running it")
                    continue
            if int(spec.get("attempt", 1)) > 2 * self.max_failures + 4:  # safety net
                yield _synthetic(spec, "crashed", f"lost {spec['attempt']} times when "
                                 "worker processes died")
                continue
            requeue.append({**spec, "attempt": int(spec.get("attempt", 1)) + 1})
        r.todo.extendleft(reversed(requeue))

    def close(self, abort: bool = False) -> None:
        """Shut the pool down (``abort``: kill its workers first)."""
        if self._pool is not None:
            if abort:
                self._kill_pool(self._pool)
            else:
                self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def describe(self) -> dict[str, Any]:
        """``executor``, ``workers``, the multiprocessing start method and the pool rebuilds."""
        return {"executor": self.name, "workers": self.slots,
                "start_method": self._ctx.get_start_method(), "pool_rebuilds": self.pool_rebuilds}


# -- Dask
def dask_security(tls_ca_file: str | Path, tls_cert: str | Path, tls_key: str | Path) -> Any:
    """A ``distributed.security.Security`` for a ``tls://`` scheduler (mutual TLS).

    Parameters
    ----------
    tls_ca_file : path
        The CA certificate that signed the scheduler's and workers' certificates.
    tls_cert, tls_key : path
        This client's certificate and private key (PEM).
    """
    from distributed import security

    Security: Any = security.Security  # distributed is untyped

    for what, p in (("CA file", tls_ca_file), ("certificate", tls_cert), ("key", tls_key)):
        if not Path(p).is_file():
            raise ParameterError(f"TLS {what} {p} does not exist")
    return Security(tls_ca_file=str(tls_ca_file), tls_client_cert=str(tls_cert),
                    tls_client_key=str(tls_key), require_encryption=True)


_SCHEDULER = re.compile(r"^(?:(?P<scheme>tcp|tls|ucx|ws|wss)://)?"
                        r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?)"
                        r":(?P<port>\d{1,5})$")


def check_scheduler_address(address: str) -> None:
    """Refuse a Dask scheduler address that is not ``[SCHEME://]HOST:PORT`` before connecting.

    Without the check, ``--scheduler 'not a url'`` waited 60 s and ended in a traceback.
    """
    m = _SCHEDULER.match(address.strip())
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise ParameterError(f"not a Dask scheduler address: {address!r}; expected "
                             "tcp://HOST:PORT or tls://HOST:PORT (e.g. tcp://10.0.0.5:8786)")


def _suspicious_counts(keys: list[str], dask_scheduler: Any = None) -> dict[str, int]:
    """Run on the Dask scheduler: times each task was on a worker that died."""
    tasks = dask_scheduler.tasks if dask_scheduler is not None else {}
    return {k: int(getattr(tasks.get(k), "suspicious", 0) or 0) for k in keys}


class DaskExecutor(Executor):
    """A Dask distributed cluster: an existing one (``dask``) or a LocalCluster of its own.

    The LocalCluster is for ``dask-local``.
    """

    def __init__(self, spec: ExecutorSpec) -> None:
        try:
            import dask
            import distributed
        except ImportError:
            raise ParameterError("the dask executors need dask[distributed] "
                                 "(pip install 'dask[distributed]')") from None
        Client: Any = distributed.Client  # distributed is untyped
        LocalCluster: Any = distributed.LocalCluster
        self.name = spec.name
        self.hard_grace_s = spec.hard_grace_s
        self._cluster: Any = None
        self._own_client = spec.client is None
        self.worker_restarts = 0
        workers, timeout = spec.workers, spec.connect_timeout_s
        if spec.client is not None:
            self.client = spec.client
        elif spec.name == "dask-local":
            with dask.config.set({"distributed.scheduler.allowed-failures":
                                  spec.max_worker_failures}):
                self._cluster = LocalCluster(n_workers=workers or _cpu_count(), threads_per_worker=1,
                                             processes=True, dashboard_address=None,
                                             host="127.0.0.1", silence_logs=40)
            self.client = Client(self._cluster, set_as_default=False)
        else:
            try:
                self.client = Client(spec.scheduler, security=spec.security, timeout=timeout,
                                     set_as_default=False)
            except Exception as exc:  # OSError, TimeoutError, distributed's own: all one line
                raise InputError(f"cannot reach the Dask scheduler at {spec.scheduler}: "
                                 f"{type(exc).__name__}: {exc}") from None
        if self._cluster is not None or workers:
            self.client.wait_for_workers(1 if self._cluster is None else (workers or 1),
                                         timeout=timeout + 60)
        self.slots = max(1, sum(self.client.nthreads().values()))
        self._token = uuid.uuid4().hex[:8]

    def run(self, specs: Sequence[TrialSpec]) -> Iterator[TrialRecord]:
        """Submit the specs to the cluster, yielding records as they finish; resubmit lost ones."""
        from distributed import KilledWorker

        todo: deque[TrialSpec] = deque(specs)
        limited = any(s.get("time_limit_s") for s in specs)
        # with a wall-clock limit keep no more in flight than threads, so a trial starts
        # about when it is submitted and the hard limit can be timed from then
        window = self.slots if limited else max(8, 2 * self.slots)
        done_q: queue.Queue[Any] = queue.Queue()
        inflight: dict[str, tuple[Any, TrialSpec, float]] = {}
        lost_tries: dict[int, int] = {}
        try:
            while todo or inflight:
                while todo and len(inflight) < window:
                    spec = todo.popleft()
                    key = (f"aheadcover-{spec['experiment']}-{spec['param_hash'][:10]}-"
                           f"{spec['seed']}-{self._token}-{spec.get('attempt', 1)}")
                    fut = self.client.submit(execute_trial, spec, key=key, pure=False)
                    inflight[key] = (fut, spec, time.monotonic())
                    fut.add_done_callback(done_q.put)
                batch: list[Any] = []
                try:
                    batch.append(done_q.get(timeout=0.1 if limited else 1.0))
                    while True:
                        batch.append(done_q.get_nowait())
                except queue.Empty:
                    pass
                reruns = self._reruns([f.key for f in batch if f.status == "finished"
                                       and f.key in inflight])
                for fut in batch:
                    entry = inflight.pop(fut.key, None)
                    if entry is None:  # abandoned (hard limit) or duplicate callback
                        continue
                    _, spec, _t = entry
                    if fut.status == "finished":
                        out = fut.result()
                        if reruns.get(fut.key):  # Dask re-ran it after a worker died
                            out = {**out, "attempts": int(out.get("attempts", 1))
                                   + int(reruns[fut.key])}
                        yield TrialRecord.from_dict(out)
                        continue
                    exc = fut.exception() if fut.status == "error" else None
                    if isinstance(exc, KilledWorker):
                        yield _synthetic(spec, "crashed", f"Dask gave up on it: {exc}")
                    elif exc is not None:
                        yield _synthetic(spec, "error", f"could not run on Dask: {_error_text(exc)}")
                    else:  # cancelled/lost (e.g. the scheduler restarted): try again, bounded
                        tid = spec["task_id"]
                        lost_tries[tid] = lost_tries.get(tid, 0) + 1
                        if lost_tries[tid] > MAX_WORKER_FAILURES:
                            yield _synthetic(spec, "crashed", f"lost by Dask {lost_tries[tid]} times")
                        else:
                            todo.appendleft({**spec, "attempt": int(spec.get("attempt", 1)) + 1})
                if limited:
                    yield from self._hard_limits(inflight)
        finally:
            if inflight:
                self.client.cancel([f for f, _, _ in inflight.values()])

    def _reruns(self, keys: list[str]) -> dict[str, int]:
        """How often the scheduler re-ran each of ``keys`` because a worker running it died.

        Its ``suspicious`` count; {} if the scheduler cannot say.
        """
        if not keys:
            return {}
        try:
            return dict(self.client.run_on_scheduler(_suspicious_counts, keys))
        except Exception:  # pragma: no cover - an old or unreachable scheduler: count 0
            return {}

    def _hard_limits(self, inflight: dict[str, tuple[Any, TrialSpec, float]]
                     ) -> Iterator[TrialRecord]:
        now = time.monotonic()
        stuck = [k for k, (_, s, t) in inflight.items() if s.get("time_limit_s")
                 and now > t + s["time_limit_s"] + 2 * _hard_grace(s["time_limit_s"],
                                                                     self.hard_grace_s)]
        if not stuck:
            return
        try:
            processing = self.client.processing()
        except Exception:  # pragma: no cover - scheduler unreachable: the run will fail anyway
            processing = {}
        victims = {w for w, keys in processing.items() for k in keys if k in stuck}
        for k in stuck:
            fut, spec, t = inflight.pop(k)
            fut.cancel()
            lim = spec["time_limit_s"]
            yield _synthetic(spec, "timeout", f"still running well past the wall-clock limit of "
                             f"{lim:g} s: worker restarted", wall_s=now - t)
        if victims:
            try:
                self.client.restart_workers(sorted(victims), raise_for_error=False)
                self.worker_restarts += len(victims)
            except Exception:  # pragma: no cover - workers without a nanny cannot restart
                pass

    def close(self, abort: bool = False) -> None:
        """Close the client if this executor opened it, and its LocalCluster if it has one."""
        if self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def describe(self) -> dict[str, Any]:
        """``executor``, ``workers``, the scheduler address and the worker restarts."""
        return {"executor": self.name, "workers": self.slots,
                "scheduler": getattr(self.client.scheduler, "address", None),
                "worker_restarts": self.worker_restarts}


#: The executors by name (``--executor``): each a factory ``factory(spec) -> Executor``.
EXECUTORS: dict[str, Callable[[ExecutorSpec], Executor]] = {
    "local": LocalExecutor, "dask": DaskExecutor, "dask-local": DaskExecutor,
    "inline": InlineExecutor,
}


def open_executor(spec: ExecutorSpec) -> Executor:
    """Start the executor ``spec`` names (:data:`EXECUTORS`)."""
    return EXECUTORS[spec.name](spec)
