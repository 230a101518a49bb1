"""Resumable result store for sweeps: one SQLite row per finished trial (issue 8).

A trial is keyed by ``(experiment, param_hash, seed)``, where ``param_hash`` is the
SHA-256 of the trial's parameters as canonical JSON (:func:`canonical_json`). A row
records the status (``ok``, ``error``, ``timeout`` or ``crashed``), the result or the
error, the code version that produced it, the wall time, the limits that applied and
where it ran. The runner (:mod:`aheadcover.experiments.runner`) reads the finished keys
before it starts and skips them, so re-running the same command after an interruption
finishes the sweep with every trial exactly once: the primary key makes a second row for
the same trial impossible, and a re-run trial (``--retry-failed``) replaces its row.

The database runs in WAL mode with ``synchronous=NORMAL``: a commit survives the writer
being killed (``kill -9``) at any point, and after a power loss the database is still
consistent, at worst missing the last commits (those trials simply run again). Only the
process that runs the sweep writes; readers (``aheadcover results show``) may read while
a sweep is running. Keep the file on a local disk: SQLite's locking is unreliable on
network file systems.

Everything read back is JSON (``json.loads``); nothing is unpickled or evaluated.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import sqlite3
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.io.atomic import write_bytes_atomic, write_text_atomic
from aheadcover.io.jsonvalues import json_safe

#: Version of the table layout written into ``meta``; bump on an incompatible change.
SCHEMA_VERSION = 1
#: Statuses a row can have.
STATUSES = ("ok", "error", "timeout", "crashed")
#: Statuses that ``--retry-failed`` runs again.
FAILED_STATUSES = ("error", "timeout", "crashed")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    experiment TEXT NOT NULL,
    param_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    params TEXT NOT NULL,
    status TEXT NOT NULL,
    result TEXT,
    error TEXT,
    code_version TEXT NOT NULL,
    wall_time_s REAL NOT NULL,
    time_limit_s REAL,
    solver_time_limit_s REAL,
    attempts INTEGER NOT NULL DEFAULT 1,
    worker TEXT,
    started_at TEXT,
    finished_at TEXT,
    PRIMARY KEY (experiment, param_hash, seed)
) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS trials_status ON trials (experiment, status);
"""

#: Columns of a row in the order of exports.
COLUMNS = ("experiment", "param_hash", "seed", "status", "code_version", "wall_time_s",
           "time_limit_s", "solver_time_limit_s", "attempts", "worker", "started_at",
           "finished_at", "error", "params", "result")


# ---------------------------------------------------------------------- canonical JSON
def canonical_json(value: Any) -> str:
    """Canonical JSON text of ``value``: sorted keys, no spaces, UTF-8, no NaN.

    Two parameter sets that are equal as JSON give the same text (and the same
    :func:`param_hash`); ``1`` and ``1.0`` differ, so sweeps give every parameter a fixed
    type (the runner coerces overrides to the type of the default).
    """
    return json.dumps(json_safe(value), sort_keys=True, separators=(",", ":"),
                      ensure_ascii=False, allow_nan=False)


def param_hash(params: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of ``params``."""
    return hashlib.sha256(canonical_json(params).encode("utf-8")).hexdigest()


# ---------------------------------------------------------------------- rows
@dataclass
class TrialRecord:
    """One finished trial, as stored.

    Attributes
    ----------
    experiment : str
        Sweep name.
    param_hash : str
        :func:`param_hash` of ``params``.
    seed : int
        The trial's seed.
    params : dict
        The trial's parameters (without the seed).
    status : str
        ``ok``, ``error`` (the trial raised), ``timeout`` (over its wall-clock limit) or
        ``crashed`` (its worker died every time it ran it).
    result : dict or None
        The trial's row when ``status == "ok"``.
    error : str or None
        ``"Type: message"`` and the end of the traceback when it failed.
    code_version : str
        ``aheadcover`` version and a hash of its sources on the worker that ran it.
    wall_time_s : float
        Wall time of the trial on its worker [s].
    time_limit_s, solver_time_limit_s : float or None
        The wall-clock limit that applied and the solver time limit passed to the trial.
    attempts : int
        How many times the runner started it in the run that finished it.
    worker : str or None
        ``host:pid`` of the process that ran it.
    started_at, finished_at : str or None
        UTC ISO-8601 times on the worker.
    """

    experiment: str
    param_hash: str
    seed: int
    params: dict[str, Any]
    status: str
    result: dict[str, Any] | None = None
    error: str | None = None
    code_version: str = ""
    wall_time_s: float = 0.0
    time_limit_s: float | None = None
    solver_time_limit_s: float | None = None
    attempts: int = 1
    worker: str | None = None
    started_at: str | None = None
    finished_at: str | None = None

    @property
    def key(self) -> tuple[str, int]:
        """``(param_hash, seed)``: the trial's key within its experiment."""
        return (self.param_hash, self.seed)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of every field."""
        return {c: getattr(self, c) for c in COLUMNS}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> TrialRecord:
        """Inverse of :meth:`to_dict` (unknown keys are an error)."""
        unknown = set(d) - set(COLUMNS)
        if unknown:
            raise FileFormatError(f"unknown trial record fields: {sorted(unknown)}")
        try:
            return cls(**dict(d))
        except TypeError as exc:  # a required field is missing
            raise FileFormatError(f"malformed trial record: {exc}") from None


def _one_line(exc: BaseException) -> str:
    """``str(exc)`` on one line (SQLite quotes schema text, newlines included)."""
    return " ".join(str(exc).split())


def _record_from_sql(row: sqlite3.Row) -> TrialRecord:
    try:
        params = json.loads(row["params"])
        result = None if row["result"] is None else json.loads(row["result"])
    except (ValueError, TypeError) as exc:  # JSONDecodeError, UnicodeDecodeError of a blob
        raise FileFormatError(f"corrupt JSON in the result store: {_one_line(exc)}") from None
    except IndexError as exc:  # a 'trials' table without the expected columns
        raise FileFormatError(f"the result store's trials table lacks a column ({exc})") from None
    if not isinstance(params, dict) or not (result is None or isinstance(result, dict)):
        raise FileFormatError("corrupt row in the result store: params and result must be "
                              "JSON objects")
    try:
        return TrialRecord(
            experiment=row["experiment"], param_hash=row["param_hash"], seed=int(row["seed"]),
            params=params, status=row["status"], result=result, error=row["error"],
            code_version=row["code_version"], wall_time_s=float(row["wall_time_s"]),
            time_limit_s=row["time_limit_s"], solver_time_limit_s=row["solver_time_limit_s"],
            attempts=int(row["attempts"]), worker=row["worker"], started_at=row["started_at"],
            finished_at=row["finished_at"])
    except (TypeError, ValueError, OverflowError, IndexError) as exc:
        raise FileFormatError(f"corrupt row in the result store: {_one_line(exc)}") from None


@dataclass
class StoreSummary:
    """Counts of one experiment in a store."""

    experiment: str
    counts: dict[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0
    code_versions: list[str] = field(default_factory=list)
    first_finished_at: str | None = None
    last_finished_at: str | None = None

    @property
    def total(self) -> int:
        """The number of trials stored, every status."""
        return sum(self.counts.values())

    def to_dict(self) -> dict[str, Any]:
        """The summary as plain values: the trials, the count per status, the code versions."""
        return {"experiment": self.experiment, "trials": self.total,
                **{s: self.counts.get(s, 0) for s in STATUSES},
                "wall_time_s": self.wall_time_s, "code_versions": self.code_versions,
                "mixed_code_versions": len(self.code_versions) > 1,
                "first_finished_at": self.first_finished_at,
                "last_finished_at": self.last_finished_at}


# ---------------------------------------------------------------------- the run lock
class StoreBusyError(ParameterError):
    """Another runner holds the store (:func:`run_lock`)."""


@contextmanager
def run_lock(path: str | Path) -> Iterator[Path]:
    """Hold ``PATH.lock`` exclusively while a sweep writes the store at ``path``.

    One runner writes a store at a time: a second one gets :class:`StoreBusyError` at once,
    naming the holder (host and process id), instead of redoing every trial with the last
    writer winning. The lock is ``flock`` on the lock file, so the kernel drops it when its
    process ends in any way (SIGKILL included): a stale lock file holds nothing. (``flock``
    on a network file system may be local to one host: run one sweep per store there.)
    Readers (``results show``/``export``) take no lock.
    """
    import fcntl
    import os
    import socket

    lock = Path(f"{path}.lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise FileFormatError(f"cannot create the lock {lock}: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "another process"
            raise StoreBusyError(f"the result store {path} is in use by another sweep "
                                 f"({holder}); wait for it to finish, or use another --store"
                                 ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        yield lock
    finally:
        os.close(fd)  # releases the flock


# ---------------------------------------------------------------------- the store
class ResultStore:
    """SQLite store of finished trials (WAL mode); use as a context manager.

    Parameters
    ----------
    path : str or Path
        The database file; created (with its folder) unless ``create`` is false.
    create : bool
        If false, a missing file is a :class:`FileFormatError` (for ``results show``).
    busy_timeout_s : float
        How long a statement waits for another connection's lock.

    Raises
    ------
    FileFormatError
        If the file is not an SQLite database, not an aheadcover result store, or was
        written by a newer layout.
    """

    def __init__(self, path: str | Path, create: bool = True, busy_timeout_s: float = 30.0) -> None:
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise FileFormatError(f"no result store at {self.path}")
        try:
            if create:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(str(self.path), timeout=busy_timeout_s,
                                       isolation_level=None, check_same_thread=False)
        except (sqlite3.Error, OSError) as exc:
            raise FileFormatError(f"cannot open result store {self.path}: {_one_line(exc)}") from None
        self._db.row_factory = sqlite3.Row
        try:
            self._init()
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            self._db.close()
            raise FileFormatError(f"{self.path} is not an aheadcover result store: "
                                  f"{_one_line(exc)}") from None

    def _init(self) -> None:
        db = self._db
        existing = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if existing and "trials" not in existing:
            raise sqlite3.DatabaseError("it has other tables and no 'trials' table")
        mode = db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if str(mode).lower() != "wal":  # pragma: no cover - e.g. a read-only medium
            raise sqlite3.DatabaseError(f"cannot switch to WAL mode (got {mode!r})")
        db.execute("PRAGMA synchronous=NORMAL")
        db.executescript(_SCHEMA)
        row = db.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
        if row is None:
            db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                       (str(SCHEMA_VERSION),))
        elif not str(row[0]).isdigit():
            raise sqlite3.DatabaseError(f"layout version {row[0]!r} is not a number")
        elif int(row[0]) > SCHEMA_VERSION:
            raise sqlite3.DatabaseError(f"layout version {row[0]} is newer than this aheadcover "
                                        f"reads ({SCHEMA_VERSION})")

    # -- lifetime
    def close(self) -> None:
        """Close the connection (the WAL is checkpointed by SQLite)."""
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        try:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
        except sqlite3.DatabaseError as exc:
            if type(exc) not in (sqlite3.DatabaseError, sqlite3.OperationalError):
                raise  # IntegrityError, ProgrammingError, …: a bug, not a bad file
            raise FileFormatError(f"{self.path}: cannot write the result store ({_one_line(exc)})"
                                  ) from None

    # -- writing
    def record(self, rec: TrialRecord) -> None:
        """Store one finished trial (replacing a previous row of the same key), committed."""
        self.record_many([rec])

    def record_many(self, recs: Iterable[TrialRecord]) -> int:
        """Store finished trials in one transaction; returns how many."""
        rows = []
        for r in recs:
            if r.status not in STATUSES:
                raise ParameterError(f"unknown trial status {r.status!r}")
            rows.append((r.experiment, r.param_hash, int(r.seed), canonical_json(r.params),
                         r.status, None if r.result is None else canonical_json(r.result),
                         r.error, r.code_version, float(r.wall_time_s), r.time_limit_s,
                         r.solver_time_limit_s, int(r.attempts), r.worker, r.started_at,
                         r.finished_at))
        if not rows:
            return 0
        with self._transaction() as db:
            db.executemany("INSERT OR REPLACE INTO trials VALUES "
                           "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
        return len(rows)

    def delete(self, experiment: str, statuses: Sequence[str] | None = None) -> int:
        """Delete an experiment's rows (only those of ``statuses`` if given); returns how many."""
        q, args = "DELETE FROM trials WHERE experiment = ?", [experiment]
        if statuses is not None:
            q += f" AND status IN ({','.join('?' * len(statuses))})"
            args += list(statuses)
        with self._transaction() as db:
            return db.execute(q, args).rowcount

    # -- reading
    def _read(self, q: str, args: Sequence[Any] = ()) -> list[sqlite3.Row]:
        """All rows of a query; a damaged database file is a :class:`FileFormatError`."""
        try:
            return self._db.execute(q, args).fetchall()
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            raise FileFormatError(f"{self.path}: damaged result store ({_one_line(exc)})") from None

    def finished(self, experiment: str, statuses: Sequence[str] | None = None
                 ) -> dict[tuple[str, int], str]:
        """``{(param_hash, seed): status}`` of the experiment's stored trials."""
        q, args = "SELECT param_hash, seed, status FROM trials WHERE experiment = ?", [experiment]
        if statuses is not None:
            q += f" AND status IN ({','.join('?' * len(statuses))})"
            args += list(statuses)
        try:
            return {(r[0], int(r[1])): r[2] for r in self._read(q, args)}
        except (TypeError, ValueError, OverflowError) as exc:
            raise FileFormatError(f"corrupt row in the result store {self.path}: {exc}") from None

    def records(self, experiment: str | None = None, statuses: Sequence[str] | None = None,
                limit: int | None = None) -> list[TrialRecord]:
        """Stored trials, ordered by experiment, then seed, then parameter hash."""
        q, args = "SELECT * FROM trials", []
        where = []
        if experiment is not None:
            where.append("experiment = ?")
            args.append(experiment)
        if statuses is not None:
            where.append(f"status IN ({','.join('?' * len(statuses))})")
            args += list(statuses)
        if where:
            q += " WHERE " + " AND ".join(where)
        q += " ORDER BY experiment, seed, param_hash"
        if limit is not None:
            q += f" LIMIT {int(limit)}"
        return [_record_from_sql(r) for r in self._read(q, args)]

    def count(self, experiment: str | None = None) -> int:
        """Number of stored trials (of one experiment if given)."""
        if experiment is None:
            return int(self._read("SELECT COUNT(*) FROM trials")[0][0])
        return int(self._read("SELECT COUNT(*) FROM trials WHERE experiment = ?",
                              (experiment,))[0][0])

    def experiments(self) -> list[str]:
        """Names of the experiments with stored trials."""
        return [r[0] for r in self._read(
            "SELECT DISTINCT experiment FROM trials ORDER BY experiment")]

    def summary(self, experiment: str) -> StoreSummary:
        """Counts per status, total wall time, code versions of one experiment."""
        s = StoreSummary(experiment)
        for status, n, wall in self._read(
                "SELECT status, COUNT(*), SUM(wall_time_s) FROM trials WHERE experiment = ? "
                "GROUP BY status", (experiment,)):
            s.counts[status] = int(n)
            s.wall_time_s += float(wall or 0.0)
        s.code_versions = [r[0] for r in self._read(
            "SELECT DISTINCT code_version FROM trials WHERE experiment = ? ORDER BY code_version",
            (experiment,))]
        lo, hi = self._read("SELECT MIN(finished_at), MAX(finished_at) FROM trials "
                            "WHERE experiment = ?", (experiment,))[0]
        s.first_finished_at, s.last_finished_at = lo, hi
        return s

    # -- export
    def table(self, experiment: str | None = None, statuses: Sequence[str] | None = None
              ) -> list[dict[str, Any]]:
        """Flat rows for export: the fixed columns, then parameters, then result fields.

        Parameter and result keys become columns of their own; a parameter that clashes
        with a fixed column is prefixed ``param.``, a result key that clashes with either
        ``result.``. Lists and objects stay JSON text.
        """
        out: list[dict[str, Any]] = []
        fixed = [c for c in COLUMNS if c not in ("params", "result")]
        for rec in self.records(experiment, statuses):
            row: dict[str, Any] = {c: getattr(rec, c) for c in fixed}
            for k, v in rec.params.items():
                row[k if k not in row else f"param.{k}"] = _cell(v)
            for k, v in (rec.result or {}).items():
                row[k if k not in row else f"result.{k}"] = _cell(v)
            out.append(row)
        return out

    def export_csv(self, path: str | Path, experiment: str | None = None,
                   statuses: Sequence[str] | None = None) -> int:
        """Write :meth:`table` as CSV (atomically); returns the number of rows."""
        rows = self.table(experiment, statuses)
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=_fieldnames(rows), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        write_text_atomic(path, buf.getvalue())
        return len(rows)

    def export_parquet(self, path: str | Path, experiment: str | None = None,
                       statuses: Sequence[str] | None = None) -> int:
        """Write :meth:`table` as Parquet (atomically; needs ``pyarrow``); returns the row count.

        Raises
        ------
        ParameterError
            If ``pyarrow`` is not installed.
        """
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ParameterError("Parquet export needs pyarrow (pip install pyarrow); "
                                 "use a .csv file instead") from None
        rows = self.table(experiment, statuses)
        names = _fieldnames(rows)
        columns = {n: [r.get(n) for r in rows] for n in names}
        arrays = {}
        for n, col in columns.items():
            try:
                arrays[n] = pa.array(col)
            except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: keep as text
                arrays[n] = pa.array([None if v is None else str(v) for v in col], pa.string())
        sink = pa.BufferOutputStream()
        pq.write_table(pa.table(arrays) if names else pa.table({}), sink)
        write_bytes_atomic(path, sink.getvalue().to_pybytes())
        return len(rows)


def _cell(v: Any) -> Any:
    return canonical_json(v) if isinstance(v, list | dict) else v


def _fieldnames(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    names: dict[str, None] = {c: None for c in COLUMNS if c not in ("params", "result")}
    for r in rows:
        names.update(dict.fromkeys(r))
    return list(names)
