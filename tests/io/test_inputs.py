"""Input files are read with limits (issue 16, item 4): a regular file under a size cap, or a
one-line FileFormatError before anything is read — for every reader of a user's file."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from aheadcover.cli import main
from aheadcover.errors import FileFormatError
from aheadcover.io.geodetic import read_geo_route
from aheadcover.io.geojson import read_geo_world
from aheadcover.io.gpx import read_gpx_lonlat
from aheadcover.io.inputs import MAX_INPUT_BYTES, input_limit_bytes, read_input_bytes, read_input_text
from aheadcover.io.kml import read_kml_lonlat
from aheadcover.io.missions import read_wpl
from aheadcover.io.plans import read_plan_csv
from aheadcover.io.routes import read_route
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.io import read_optw
from aheadcover.selective.environment import Environment
from aheadcover.selective.graph import SelectiveGraph

# each reader, with the file name suffix it expects (some readers dispatch on it)
READERS = {
    "route": (read_route, ".geojson"),
    "route CSV": (read_route, ".csv"),
    "geo route": (read_geo_route, ".geojson"),
    "geo route GPX": (read_geo_route, ".gpx"),
    "geo world": (read_geo_world, ".geojson"),
    "GPX": (read_gpx_lonlat, ".gpx"),
    "KML": (read_kml_lonlat, ".kml"),
    "waypoints": (read_wpl, ".waypoints"),
    "plan CSV": (read_plan_csv, ".csv"),
    "OPTW text": (read_optw, ".txt"),
    "OPTW JSON": (OPTWInstance.load_json, ".json"),
    "world": (Environment.load, ".geojson"),
    "graph": (SelectiveGraph.load_json, ".json"),
}


def _read(reader, path):
    return READERS[reader][0](path)


def _name(tmp_path, reader, stem="input"):
    return tmp_path / f"{stem}{READERS[reader][1]}"


def _one_line(exc: BaseException) -> str:
    text = str(exc)
    assert "\n" not in text
    return text


@pytest.mark.parametrize("reader", sorted(READERS))
def test_every_reader_refuses_a_device(reader, tmp_path):
    p = _name(tmp_path, reader, "zero")
    p.symlink_to("/dev/zero")  # named like a real input: the device, not the name, is refused
    with pytest.raises(FileFormatError, match="not a regular file") as ei:
        _read(reader, p)
    _one_line(ei.value)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_every_reader_refuses_a_fifo_without_blocking(reader, tmp_path):
    p = _name(tmp_path, reader, "pipe")
    os.mkfifo(p)  # nobody writes to it: opening it for reading must not wait
    with pytest.raises(FileFormatError, match="not a regular file"):
        _read(reader, p)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_every_reader_refuses_a_folder(reader, tmp_path):
    p = _name(tmp_path, reader, "folder")
    p.mkdir()
    with pytest.raises(FileFormatError, match="is a folder"):
        _read(reader, p)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_every_reader_refuses_a_file_over_the_cap(reader, tmp_path, monkeypatch):
    p = _name(tmp_path, reader, "big")
    p.write_bytes(b" " * 5000)
    monkeypatch.setenv("AHEADCOVER_MAX_INPUT_BYTES", "4096")
    with pytest.raises(FileFormatError, match=r"is 5,000 bytes, over the limit of 4,096 bytes "
                                              r"\(raise it with AHEADCOVER_MAX_INPUT_BYTES\)"):
        _read(reader, p)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_every_reader_says_a_missing_file_is_missing(reader, tmp_path):
    with pytest.raises(FileFormatError, match="file not found"):
        _read(reader, _name(tmp_path, reader, "nope"))


def test_a_file_at_the_cap_is_read(tmp_path, monkeypatch):
    p = tmp_path / "x.txt"
    p.write_bytes(b"a" * 4096)
    monkeypatch.setenv("AHEADCOVER_MAX_INPUT_BYTES", "4096")
    assert read_input_bytes(p, "test") == b"a" * 4096


def test_the_cap_defaults_and_the_variable_is_checked(monkeypatch):
    monkeypatch.delenv("AHEADCOVER_MAX_INPUT_BYTES", raising=False)
    assert input_limit_bytes() == MAX_INPUT_BYTES == 256 * 1024**2
    for bad in ("lots", "0", "-5", "1.5"):
        monkeypatch.setenv("AHEADCOVER_MAX_INPUT_BYTES", bad)
        with pytest.raises(FileFormatError, match="AHEADCOVER_MAX_INPUT_BYTES must be"):
            input_limit_bytes()


def test_text_is_utf8_with_an_optional_byte_order_mark(tmp_path):
    p = tmp_path / "t.txt"
    p.write_bytes(b"\xef\xbb\xbfx_m,y_m\n")
    assert read_input_text(p, "route") == "x_m,y_m\n"
    p.write_bytes(b"x_m,y_m\n\xff\n")
    with pytest.raises(FileFormatError, match=r"not UTF-8 text \(byte 8\)"):
        read_input_text(p, "route")


def test_a_scenario_naming_dev_zero_is_refused_in_one_line(tmp_path, capsys):
    """The issue's case: `route = "/dev/zero"` grew to 23.7 GB until the kernel killed it."""
    sc = tmp_path / "s.toml"
    sc.write_text('command = "cover"\nroute = "/dev/zero"\nwidth = 200\nfootprint = 25\n'
                  'gv_speed = 1\nuav_speed = 10\n')
    assert main(["run", str(sc)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "/dev/zero is not a regular file" in err


def test_a_scenario_that_is_dev_zero_is_refused(capsys):
    assert main(["run", "/dev/zero"]) == 2
    assert "not a regular file" in capsys.readouterr().err


def test_the_cli_refuses_a_huge_route_file_without_reading_it(tmp_path):
    """A sparse 300 GB file: refused from its size alone, in a fresh process, fast."""
    big = tmp_path / "huge.csv"
    with open(big, "wb") as f:
        f.truncate(300 * 1024**3)
    proc = subprocess.run([sys.executable, "-m", "aheadcover.cli", "cover", "--route", str(big),
                           "--width", "200", "--footprint", "25", "--gv-speed", "1",
                           "--uav-speed", "10"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1
    assert "is 307,200.0 MiB, over the limit of 256.0 MiB" in proc.stderr


JSON_READERS = ["route", "geo route", "geo world", "OPTW JSON", "world", "graph"]


@pytest.mark.parametrize("depth", [65, 100_000])
@pytest.mark.parametrize("reader", JSON_READERS)
def test_deeply_nested_json_is_a_format_error(reader, depth, tmp_path):
    """Issue 16 item 8: a deeply nested document was a RecursionError (an internal error)."""
    p = _name(tmp_path, reader, "deep")
    p.write_text("[" * depth + "]" * depth)
    with pytest.raises(FileFormatError, match="nested too deeply") as ei:
        _read(reader, p)
    _one_line(ei.value)


def test_nesting_at_the_limit_is_parsed():
    from aheadcover.io.inputs import MAX_NESTING, parse_json

    assert parse_json("[" * MAX_NESTING + "]" * MAX_NESTING, "x") is not None


@pytest.mark.parametrize("depth", [65, 100_000])
def test_deeply_nested_toml_scenario_is_a_usage_error(depth, tmp_path, capsys):
    sc = tmp_path / "deep.toml"
    sc.write_text('command = "cover"\nx = ' + "[" * depth + "]" * depth + "\n")
    assert main(["run", str(sc)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nested too deeply" in err
