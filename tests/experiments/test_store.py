"""Result store (SQLite, WAL) and sweep expansion: keys, resume bookkeeping, exports."""

from __future__ import annotations

import csv
import math
import sqlite3

import numpy as np
import pytest

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.experiments.registry import get_sweep, register, unregister
from aheadcover.experiments.store import (
    ResultStore,
    TrialRecord,
    canonical_json,
    param_hash,
)
from aheadcover.experiments.sweeps import Sweep
from aheadcover.io.jsonvalues import json_safe


def _rec(seed: int, status: str = "ok", exp: str = "e", **params: object) -> TrialRecord:
    p = {"a": 1.0, **params}
    return TrialRecord(exp, param_hash(p), seed, p, status,
                       result={"v": seed * 0.5, "xs": [1, 2]} if status == "ok" else None,
                       error=None if status == "ok" else "RuntimeError: boom",
                       code_version="t", wall_time_s=0.01, time_limit_s=5.0)


def test_canonical_json_and_hash_ignore_key_order_and_numpy_types():
    a = {"b": [1, 2.5], "a": {"y": 1, "x": np.float64(2.0)}}
    b = {"a": {"x": 2.0, "y": np.int64(1)}, "b": (1, 2.5)}
    assert canonical_json(a) == canonical_json(b) == '{"a":{"x":2.0,"y":1},"b":[1,2.5]}'
    assert param_hash(a) == param_hash(b)
    assert len(param_hash(a)) == 64
    assert param_hash({"a": 1}) != param_hash({"a": 2})
    assert json_safe({"n": math.nan, "i": -math.inf, "arr": np.arange(3)}) == \
        {"n": None, "i": None, "arr": [0, 1, 2]}
    with pytest.raises(ParameterError):
        canonical_json({"f": object()})
    with pytest.raises(ParameterError):
        canonical_json({1: "x"})


def test_store_is_wal_and_keeps_one_row_per_trial(tmp_path):
    path = tmp_path / "sub" / "r.sqlite"
    with ResultStore(path) as st:
        st.record_many([_rec(s) for s in range(5)])
        st.record(_rec(2, "error"))          # same key: replaced, not duplicated
        st.record(_rec(2, "ok", exp="other"))
        assert st.count("e") == 5 and st.count() == 6
        fin = st.finished("e")
        assert fin[(param_hash({"a": 1.0}), 2)] == "error"
        assert set(st.finished("e", ["ok"])) == {(param_hash({"a": 1.0}), s) for s in (0, 1, 3, 4)}
        s = st.summary("e").to_dict()
        assert (s["trials"], s["ok"], s["error"]) == (5, 4, 1)
        assert st.experiments() == ["e", "other"]
    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    raw.close()
    with ResultStore(path, create=False) as st:   # reopen: everything persisted
        recs = st.records("e")
        assert [r.seed for r in recs] == [0, 1, 2, 3, 4]
        assert recs[0].result == {"v": 0.0, "xs": [1, 2]} and recs[0].params == {"a": 1.0}
        assert recs[2].status == "error" and recs[2].error == "RuntimeError: boom"
        assert st.delete("e", ["error"]) == 1 and st.count("e") == 4


def test_reader_sees_commits_while_writer_is_open(tmp_path):
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as w, ResultStore(path, create=False) as r:
        for s in range(3):
            w.record(_rec(s))
            assert r.count("e") == s + 1


def test_bad_files_are_file_format_errors(tmp_path):
    with pytest.raises(FileFormatError):
        ResultStore(tmp_path / "missing.sqlite", create=False)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database at all" * 100)
    with pytest.raises(FileFormatError):
        ResultStore(junk)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    with pytest.raises(FileFormatError):
        ResultStore(other)
    with ResultStore(tmp_path / "ok.sqlite") as st, pytest.raises(ParameterError):
        st.record(_rec(0, status="weird"))


def test_export_csv_and_parquet(tmp_path):
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as st:
        st.record_many([_rec(s) for s in range(3)] + [_rec(3, "error")])
        n = st.export_csv(tmp_path / "all.csv", "e")
        assert n == 4
        rows = list(csv.DictReader(open(tmp_path / "all.csv")))
        assert [r["seed"] for r in rows] == ["0", "1", "2", "3"]
        assert {"experiment", "param_hash", "status", "code_version", "wall_time_s", "a", "v",
                "xs"} <= set(rows[0])
        assert rows[1]["v"] == "0.5" and rows[1]["xs"] == "[1,2]" and rows[3]["status"] == "error"
        assert st.export_csv(tmp_path / "ok.csv", "e", ["ok"]) == 3
        pq = pytest.importorskip("pyarrow.parquet")
        assert st.export_parquet(tmp_path / "all.parquet", "e") == 4
        t = pq.read_table(tmp_path / "all.parquet").to_pylist()
        assert [r["seed"] for r in t] == [0, 1, 2, 3] and t[2]["v"] == 1.0


def test_sweep_expansion_grid_seeds_and_overrides():
    sw = get_sweep("coverage-speed")
    trials = sw.expand()
    assert len(trials) == 8 * 26            # Fig. 3.6: 8 route types × 15…40 m/s
    assert len({t.key for t in trials}) == len(trials)
    more = sw.expand(3, {"route": ["straight", "random"], "uav_speed_mps": [20, 25]})
    # straight does not depend on the seed: one trial per speed; random: 3 seeds per speed
    assert [(t.params["route"], t.params["uav_speed_mps"], t.seed) for t in more] == [
        ("straight", 20.0, 0), ("straight", 25.0, 0),
        ("random", 20.0, 0), ("random", 20.0, 1), ("random", 20.0, 2),
        ("random", 25.0, 0), ("random", 25.0, 1), ("random", 25.0, 2)]
    # ints given for float parameters hash like the floats
    a = sw.expand(1, {"cell_m": 16, "route": "r200", "uav_speed_mps": 30})
    b = sw.expand(1, {"cell_m": 16.0, "route": ["r200"], "uav_speed_mps": [30.0]})
    assert [t.param_hash for t in a] == [t.param_hash for t in b]
    with pytest.raises(ParameterError, match="no parameter"):
        sw.expand(1, {"speed": 3})
    with pytest.raises(ParameterError):
        sw.expand(1, {"cell_m": "big"})
    with pytest.raises(ParameterError):
        sw.expand(0)
    ms = get_sweep("min-speed-random").expand(4, first_seed=10)
    assert [t.seed for t in ms] == [10, 11, 12, 13] and len({t.param_hash for t in ms}) == 1


def _double(p, seed):
    return {"y": 2 * seed + p["k"]}


def test_registering_a_sweep_is_a_few_lines():
    try:
        register(Sweep("double", "2·seed + k", _double, defaults={"k": 1}, default_trials=3))
        assert [t.seed for t in get_sweep("double").expand()] == [0, 1, 2]
        assert get_sweep("double").trial_ref.endswith(":_double")
    finally:
        unregister("double")
    with pytest.raises(ParameterError):
        get_sweep("double")
