"""Experiments as data: each module declares its sweeps in ``SWEEPS``; the registry names them
and loads a module only when one of its sweeps is used."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from aheadcover.errors import ParameterError
from aheadcover.experiments.registry import (
    SWEEP_MODULES,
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
