"""Experiments as data: each module declares its sweeps in ``SWEEPS`` and its reproduce entries in
``ENTRIES``; the registry names them and loads a module only when one of its experiments is used."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from aheadcover.errors import ParameterError
from aheadcover.experiments.entries import Entry
from aheadcover.experiments.registry import (
    ENTRY_MODULES,
    MODULES,
    REGISTRY,
    SWEEP_MODULES,
    entry_names,
    get,
    get_sweep,
    list_sweeps,
    register,
    sweep_names,
    unregister,
)
from aheadcover.experiments.sweeps import Sweep


def test_every_module_declares_exactly_the_sweeps_the_registry_names():
    by_module: dict[str, set[str]] = {}
    for name, module in SWEEP_MODULES.items():
        by_module.setdefault(module, set()).add(name)
    for module, names in by_module.items():
        declared = [s.name for s in importlib.import_module(module).SWEEPS]
        assert len(declared) == len(set(declared)) and set(declared) == names, module
    for name in SWEEP_MODULES:
        sw = get_sweep(name)
        module, _, fn = sw.trial_ref.partition(":")
        assert sw.name == name and callable(getattr(importlib.import_module(module), fn))
    assert [d["name"] for d in list_sweeps()] == list(sweep_names())


def test_the_cli_offers_exactly_the_registered_sweeps():
    from aheadcover.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    exp = next(a for a in sub.choices["sweep"]._actions if a.dest == "experiment")
    assert tuple(exp.choices) == sweep_names()


def test_listing_the_sweeps_imports_no_chapter():
    code = ("import sys; from aheadcover.experiments.registry import sweep_names; sweep_names(); "
            "print(sorted(m for m in sys.modules if m.startswith('aheadcover.experiments.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "chapter" not in out and "noop" not in out and "runner" not in out


# ---------------------------------------------------------------------- reproduce entries
def test_every_module_declares_exactly_the_entries_the_registry_names():
    for m in MODULES:
        declared = getattr(importlib.import_module(m.path), "ENTRIES", ())
        assert [e.name for e in declared] == list(m.entries), m.path
        assert all(isinstance(e, Entry) for e in declared), m.path
    assert list(REGISTRY) == list(entry_names()) == list(ENTRY_MODULES)
    for name in entry_names():
        e = get(name)
        assert e.name == name and e is REGISTRY[name] and callable(e.run)
    with pytest.raises(ParameterError, match=r"table-3\.2"):
        get("table-9.9")
    with pytest.raises(KeyError):
        REGISTRY["table-9.9"]


def test_entry_and_sweep_names_are_unique_across_modules():
    entries = [n for m in MODULES for n in m.entries]
    sweeps = [n for m in MODULES for n in m.sweeps]
    assert len(entries) == len(set(entries)) == len(ENTRY_MODULES) == len(REGISTRY) == 19
    assert len(sweeps) == len(set(sweeps)) == len(SWEEP_MODULES)
    paths = [m.path for m in MODULES]
    assert len(paths) == len(set(paths))


def test_reproduce_help_lists_every_entry(capsys):
    from aheadcover.cli import build_parser, main

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    name = next(a for a in sub.choices["reproduce"]._actions if a.dest == "name")
    assert tuple(name.choices) == entry_names()
    assert main(["reproduce", "--help"]) == 0
    text = capsys.readouterr().out
    assert all(n in text for n in entry_names())
    assert main(["--help"]) == 0  # the command list names them too
    assert ", ".join(entry_names()) in " ".join(capsys.readouterr().out.split())


def test_building_the_cli_imports_no_chapter():
    code = ("import sys; from aheadcover.cli import build_parser; build_parser(); "
            "print(sorted(m for m in sys.modules if m.startswith('aheadcover.experiments.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "registry" in out and "chapter" not in out and "noop" not in out


def _triple(p, seed):
    return {"y": 3 * seed}


def test_a_sweep_of_ones_own_is_registered_and_removed():
    register(Sweep("triple", "3·seed", _triple, default_trials=2))
    try:
        assert "triple" in sweep_names() and get_sweep("triple").expand()[1].seed == 1
    finally:
        unregister("triple")
    with pytest.raises(ParameterError, match="triple"):
        get_sweep("triple")
