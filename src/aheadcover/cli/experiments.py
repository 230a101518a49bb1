"""Experiments and scenarios: sweep, results, reproduce, init, demo."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from aheadcover.cli.common import Progress, add_output_options, clean, emit, int_range, positive
from aheadcover.errors import ParameterError, check_choice
from aheadcover.experiments.executors import EXECUTORS, ExecutorSpec, dask_security
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, failure_summary, run_sweep
from aheadcover.experiments.store import (
    FAILED_STATUSES,
    STATUSES,
    ResultStore,
    canonical_json,
)
from aheadcover.limits import MAX_SEED, MAX_TRIALS, MAX_WORKERS

__all__ = ["add_parsers", "format_results", "format_sweep", "parse_overrides", "results_export",
           "results_show", "sweep_command"]


def cmd_init(args: argparse.Namespace) -> int:
    from aheadcover.cli.scenario import write_example

    files = write_example(args.out, force=args.force)
    emit(args, {"files": files}, "wrote " + ", ".join(files)
          + f"\nrun it with: aheadcover run {args.out}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    prog = Progress(args.experiment, not args.quiet)
    data = sweep_command(
        args.experiment, trials=args.trials, store=args.store, executor=args.executor,
        workers=args.workers, scheduler=args.scheduler, retry_failed=args.retry_failed,
        time_limit_s=args.time_limit, no_time_limit=args.no_time_limit,
        solver_time_limit_s=args.solver_time_limit, set_params=args.set,
        first_seed=args.first_seed, out=args.out, tls_ca_file=args.tls_ca_file,
        tls_cert=args.tls_cert, tls_key=args.tls_key, progress=prog)
    prog.done()
    emit(args, clean(data), format_sweep(data))
    return 0


def cmd_results(args: argparse.Namespace) -> int:
    if args.which == "show":
        data = results_show(args.store, args.experiment)
        text = format_results(data)
    else:
        if args.out is None:
            raise ParameterError("results export needs --out FILE")
        data = results_export(args.store, args.out, args.experiment, fmt=args.format,
                                     status=args.status)
        text = f"wrote {data['rows']} rows to {data['out']}"
    emit(args, clean(data), text)
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from aheadcover.experiments.registry import get

    entry = get(args.name)
    out = Path(args.out) if args.out else Path("out") / args.name
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out} is a file; reproduce writes a folder of results there")
    prog = Progress(args.name, not args.quiet)
    options = {"trials": args.trials, "time_limit_s": args.time_limit, "store": args.store,
               "executor": args.executor, "workers": args.workers,
               "overrides": parse_overrides(args.set) if args.set else None}
    data = {"experiment": entry.name, "out": str(out),
            **entry.call(out, args.cell or entry.default_cell_m, prog, **options)}
    prog.done()
    rows = data.get("rows", [])
    lines = [f"{entry.name}: {entry.description} -> {out}/"]
    for r in rows[:40]:
        lines.append("  " + ", ".join(f"{k}={_fmt(v)}" for k, v in r.items()))
    emit(args, clean(data), "\n".join(lines))
    return 0


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def cmd_demo(args: argparse.Namespace) -> int:
    from aheadcover.demo import run_demo

    prog = Progress("demo", not args.quiet)
    data = run_demo(Path(args.out), cell_m=args.cell, progress=prog)
    prog.done()
    lines = [f"demo written to {args.out}/"]
    for row in data["runs"]:
        lines.append(f"  {row['planner']:>10} at {row['uav_speed_mps']:5.1f} m/s: "
                     f"{100 * row['coverage_fraction']:7.3f} % seen in time, "
                     f"UAV {row['uav_distance_m']:7.0f} m")
    ms = data["min_speed"]
    lines.append(f"  minimum Conformal speed on {data['route']}: {ms['min_uav_speed_mps']:.2f} m/s "
                 f"(bounds {ms['lower_bound_mps']:.0f}–{ms['upper_bound_mps']:.0f} m/s)")
    lines.append("  files: " + ", ".join(data["files"]))
    emit(args, clean(data), "\n".join(lines))
    return 0


# ---------------------------------------------------------------------- sweeps and stores
def parse_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """``["key=value", …]`` to a dict; a value is JSON if it parses as JSON, else text.

    >>> parse_overrides(["cell_m=16", 'route=["straight","r200"]', "name=abc"])
    {'cell_m': 16, 'route': ['straight', 'r200'], 'name': 'abc'}
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set needs KEY=VALUE, got {item!r}")
        try:
            out[key.strip()] = json.loads(text)
        except json.JSONDecodeError:
            out[key.strip()] = text
    return out


def sweep_command(experiment: str, trials: int | None = None, store: str | Path = "results.sqlite",
                  executor: str = "local", workers: int | None = None,
                  scheduler: str | None = None, retry_failed: bool = False,
                  time_limit_s: float | None = None, no_time_limit: bool = False,
                  solver_time_limit_s: float | None = None, set_params: Sequence[str] | None = None,
                  first_seed: int = 0, out: str | Path | None = None,
                  tls_ca_file: str | None = None, tls_cert: str | None = None,
                  tls_key: str | None = None,
                  progress: Callable[[float], None] | None = None) -> dict[str, Any]:
    """``aheadcover sweep EXPERIMENT …``: run a sweep from command-line arguments.

    :func:`~aheadcover.experiments.runner.run_sweep` with command-line arguments.
    ``time_limit_s=None`` keeps the sweep's default limit; ``no_time_limit`` removes it.
    The three TLS paths go together (:func:`~aheadcover.experiments.executors.dask_security`).
    """
    tls = (tls_ca_file, tls_cert, tls_key)
    security = None
    if any(tls):
        if not all(tls):
            raise ParameterError("TLS needs --tls-ca-file, --tls-cert and --tls-key together")
        security = dask_security(tls_ca_file, tls_cert, tls_key)  # type: ignore[arg-type]
    limit: float | Literal["sweep"] | None = "sweep"  # the sweep's own default limit
    if no_time_limit or time_limit_s is not None:
        limit = None if no_time_limit else time_limit_s
    sweep = get_sweep(experiment)
    run = RunOptions(trials=trials, overrides=parse_overrides(set_params), first_seed=first_seed,
                     time_limit_s=limit, solver_time_limit_s=solver_time_limit_s,
                     retry_failed=retry_failed, out=out)
    where = ExecutorSpec(executor, workers=workers, scheduler=scheduler, security=security)
    return run_sweep(sweep, store, run=run, executor=where, progress=progress)


def results_show(store: str | Path, experiment: str | None = None, failures: int = 20,
                 rows: int = 0) -> dict[str, Any]:
    """``aheadcover results show``: per experiment, counts per status, wall time, versions.

    Parameters
    ----------
    store : path
        An existing result store.
    experiment : str, optional
        Only this experiment.
    failures : int
        How many failed trials to list per experiment.
    rows : int
        How many stored rows (all statuses) to include per experiment.
    """
    with ResultStore(store, create=False) as st:
        names = st.experiments() if experiment is None else [experiment]
        if experiment is not None and experiment not in st.experiments():
            raise ParameterError(f"no trials of {experiment!r} in {store} (it has: "
                                 + (", ".join(st.experiments()) or "none") + ")")
        out = []
        for name in names:
            d = st.summary(name).to_dict()
            failed = st.records(name, FAILED_STATUSES, limit=failures) if failures else []
            d["failures"] = [failure_summary(r) for r in failed]
            if rows:
                d["rows"] = [r.to_dict() for r in st.records(name, limit=rows)]
            out.append(d)
    return {"store": str(store), "experiments": out}


def results_export(store: str | Path, out: str | Path, experiment: str | None = None,
                   fmt: str | None = None, status: str | None = None) -> dict[str, Any]:
    """``aheadcover results export``: write the rows as CSV or Parquet.

    Parameters
    ----------
    store : path
        An existing result store.
    out : path
        Output file; ``fmt`` defaults from its extension (``.parquet``/``.pq`` or CSV).
    experiment : str, optional
        Only this experiment (else every experiment, in one table).
    fmt : {"csv", "parquet"}, optional
    status : str, optional
        Only rows of this status (e.g. ``ok``).
    """
    out = Path(out)
    fmt = fmt or ("parquet" if out.suffix.lower() in (".parquet", ".pq") else "csv")
    check_choice("export format", fmt, ("csv", "parquet"))
    statuses = None if status is None else [check_choice("status", status, STATUSES)]
    with ResultStore(store, create=False) as st:
        if experiment is not None and experiment not in st.experiments():
            raise ParameterError(f"no trials of {experiment!r} in {store}")
        n = (st.export_parquet if fmt == "parquet" else st.export_csv)(out, experiment, statuses)
    return {"store": str(store), "out": str(out), "format": fmt, "rows": n,
            "experiment": experiment}


def format_sweep(data: Mapping[str, Any]) -> str:
    """Plain-text summary of :func:`~aheadcover.experiments.runner.run_sweep`'s result for the terminal."""
    t, r = data["totals"], data["this_run"]
    lines = [f"{data['experiment']}: {data['trials']} trials, {data['already_done']} already in "
             f"{data['store']}, ran {data['ran']} on {data['executor']}"
             + (f" ({data['workers']} workers)" if data.get("workers") else "")
             + f" in {data['wall_time_s']:.1f} s",
             "  this run: " + ", ".join(f"{k} {r[k]}" for k in STATUSES if r[k] or k == "ok"),
             "  stored:   " + ", ".join(f"{k} {t[k]}" for k in STATUSES if t[k] or k == "ok")
             + ("" if data["complete"] else "  (incomplete)")]
    for f in data["failures"][:10]:
        lines.append(f"  {f['status']:>7} seed {f['seed']} {canonical_json(f['params'])[:60]}: "
                     f"{f['error']}")
    if data["failures_total"] > 10:
        lines.append(f"  … {data['failures_total'] - 10} more failures (aheadcover results show)")
    if data.get("retry_failed_hint"):
        lines.append("  re-run with --retry-failed to run the failed trials again")
    table = data.get("table") or {}
    for k, v in table.items():
        if k != "rows" and not isinstance(v, list):
            lines.append(f"  {k}: {v}")
    return "\n".join(lines)


def format_results(data: Mapping[str, Any]) -> str:
    """Plain-text form of :func:`results_show`."""
    lines = [f"{data['store']}:"]
    for e in data["experiments"]:
        lines.append(f"  {e['experiment']}: {e['trials']} trials (ok {e['ok']}, error "
                     f"{e['error']}, timeout {e['timeout']}, crashed {e['crashed']}), "
                     f"{e['wall_time_s']:.1f} s of trial time, code "
                     + ", ".join(e["code_versions"]))
        for f in e["failures"]:
            lines.append(f"    {f['status']:>7} seed {f['seed']}: {f['error']}")
    return "\n".join(lines)


def _sweep_parser(sub: Any) -> None:
    from aheadcover.experiments.registry import sweep_names

    sw = sub.add_parser("sweep", help="many trials: local processes or a Dask cluster, resumable",
                        description="Run an experiment's trials and store one row per finished "
                                    "trial in SQLite; re-running skips finished trials "
                                    "(docs/distributed.md).")
    sw.add_argument("experiment", choices=sweep_names())
    sw.add_argument("--trials", type=int_range("trials", 1, MAX_TRIALS), default=None,
                    help=f"number of trials (seeds), 1-{MAX_TRIALS:,}")
    sw.add_argument("--store", default="results.sqlite", help="SQLite store (default "
                                                              "results.sqlite)")
    sw.add_argument("--executor", choices=tuple(EXECUTORS), default="local",
                    help="where trials run: local processes (default), a Dask cluster "
                         "(--scheduler), a local Dask cluster, or inline in this process")
    sw.add_argument("--workers", type=int_range("workers", 1, MAX_WORKERS), default=None,
                    help=f"local worker processes, 1-{MAX_WORKERS}")
    sw.add_argument("--scheduler", default=None, metavar="ADDR",
                    help="Dask scheduler address, e.g. tcp://host:8786 (with --executor dask)")
    sw.add_argument("--retry-failed", action="store_true", help="re-run trials that failed")
    sw.add_argument("--time-limit", type=positive("time-limit"), default=None, metavar="S",
                    help="wall-clock limit per trial [s]")
    sw.add_argument("--no-time-limit", action="store_true", help="no per-trial limit")
    sw.add_argument("--solver-time-limit", type=positive("solver-time-limit"), default=None,
                    metavar="S", help="solver time limit inside each trial [s]")
    sw.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="override an experiment parameter (repeatable)")
    sw.add_argument("--first-seed", type=int_range("first-seed", 0, MAX_SEED), default=0,
                    help="seed of the first trial; trial k uses first-seed + k (default 0)")
    sw.add_argument("--out", default=None, help="also write the reduced table here")
    sw.add_argument("--tls-ca-file", default=None, metavar="PEM",
                    help="with --scheduler tls://…: the certificate authority to trust")
    sw.add_argument("--tls-cert", default=None, metavar="PEM",
                    help="with --scheduler tls://…: this client's certificate")
    sw.add_argument("--tls-key", default=None, metavar="PEM",
                    help="with --scheduler tls://…: this client's private key")
    add_output_options(sw)
    sw.set_defaults(func=cmd_sweep)


def _results_parser(sub: Any) -> None:
    rs = sub.add_parser("results", help="show or export a sweep's stored rows")
    rs.add_argument("which", choices=("show", "export"))
    rs.add_argument("experiment", nargs="?", default=None)
    rs.add_argument("--store", default="results.sqlite",
                    help="SQLite store to read (default results.sqlite)")
    rs.add_argument("--out", default=None, help="export: output file")
    rs.add_argument("--format", choices=("csv", "parquet"), default=None,
                    help="export: file format (default: from --out's extension, .parquet/.pq "
                         "or CSV)")
    rs.add_argument("--status", default=None, help="export only rows with this status")
    add_output_options(rs, quiet=False)
    rs.set_defaults(func=cmd_results)


def _reproduce_parser(sub: Any) -> None:
    from aheadcover.experiments.registry import entry_names

    rp = sub.add_parser("reproduce", help="a thesis table or figure (" + ", ".join(entry_names())
                        + ")", description="Reproduce a table or figure of the thesis; writes CSV "
                                           "and PNG to --out (default out/NAME).")
    rp.add_argument("name", choices=entry_names())
    rp.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/NAME)")
    rp.add_argument("--cell", type=positive("cell"), default=None,
                    help="simulation cell size [m] (default per entry: 2 for ch. 3 - the "
                         "thesis-quality run: 1 -, 10 for ch. 4, 5 for ch. 5)")
    rp.add_argument("--trials", type=int_range("trials", 1, MAX_TRIALS), default=None,
                    help="ch. 5 entries: trials (random worlds; default 3, thesis 100 / 1000)")
    rp.add_argument("--time-limit", type=positive("time-limit"), default=None, metavar="S",
                    help="ch. 5 entries: solve budget t_total per method [s] (default 5, "
                         "thesis 1000 / 120)")
    rp.add_argument("--store", default=None, metavar="FILE",
                    help="ch. 5 entries: SQLite result store (default OUT/results.sqlite); "
                         "finished trials are not run again")
    rp.add_argument("--executor", choices=tuple(EXECUTORS), default=None,
                    help="ch. 5 entries: where trials run (default inline)")
    rp.add_argument("--workers", type=int_range("workers", 1, MAX_WORKERS), default=None,
                    help=f"ch. 5 entries: worker processes, 1-{MAX_WORKERS}")
    rp.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="ch. 5 entries: override a trial parameter, e.g. obstacles_max=40")
    add_output_options(rp)
    rp.set_defaults(func=cmd_reproduce)


def _run_parser(sub: Any, run_command: Callable[[argparse.Namespace], int]) -> None:
    ru = sub.add_parser("run", help="run a TOML scenario file (every CLI flag is a key)",
                        description="Run the command a scenario file describes; keys are the "
                                    "command's flags with dashes as underscores.")
    ru.add_argument("scenario", metavar="FILE", help="scenario .toml")
    ru.set_defaults(func=run_command)


def _init_parser(sub: Any) -> None:
    it = sub.add_parser("init", help="write a commented example scenario (and its route)")
    it.add_argument("--out", default="scenario.toml",
                    help="scenario file to write (default scenario.toml)")
    it.add_argument("--force", action="store_true", help="overwrite existing files")
    add_output_options(it, quiet=False)
    it.set_defaults(func=cmd_init)


def _demo_parser(sub: Any) -> None:
    d = sub.add_parser("demo", help="end-to-end demo on embedded defaults (the main job)",
                       description="Make the thesis's r200 route, plan it with Conformal and the "
                                   "lawn mower, simulate, search the minimum speed, and write a "
                                   "summary, figures and the plan to an output folder.")
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    d.add_argument("--cell", type=positive("cell"), default=2.0, help="cell size [m] (default 2)")
    add_output_options(d)
    d.set_defaults(func=cmd_demo)


def add_parsers(sub: Any, run_command: Callable[[argparse.Namespace], int]) -> None:
    """Add the experiment and scenario commands to the sub-parsers ``sub``.

    ``run`` calls ``run_command`` (it needs the whole parser, which :mod:`.main` builds).
    """
    _sweep_parser(sub)
    _results_parser(sub)
    _reproduce_parser(sub)
    _run_parser(sub, run_command)
    _init_parser(sub)
    _demo_parser(sub)
