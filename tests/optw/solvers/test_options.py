"""Every backend is a :class:`Backend` that declares its ``OPTIONS``; ``solve()`` refuses an
option the backend does not declare (naming the backend and listing what it accepts) or of the
wrong type, and every option a backend (or the warm start before it) reads is declared."""

from __future__ import annotations

import ast
import time
from collections.abc import Mapping
from pathlib import Path

import pytest

from aheadcover.errors import ParameterError
from aheadcover.optw import solve
from aheadcover.optw.solvers import BACKENDS, Backend, Option
from aheadcover.optw.solvers.base import WARM_START_OPTIONS, SolveRequest
from aheadcover.optw.solvers.registry import available_backends, load_backend

from .._helpers import small_instances

INSTANCES = small_instances()
OPTW_SRC = Path(__file__).resolve().parents[3] / "src" / "aheadcover" / "optw"
INSTALLED = [b for b in BACKENDS if b in available_backends()]


@pytest.mark.parametrize("name", INSTALLED)
def test_every_backend_is_a_backend_with_declared_options(name):
    module = load_backend(name)
    assert isinstance(module, Backend)
    assert module.NAME == name
    assert module.DEFAULT_FORMULATION in module.FORMULATIONS
    assert isinstance(module.OPTIONS, Mapping)
    for opt_name, opt in module.OPTIONS.items():
        assert isinstance(opt_name, str) and isinstance(opt, Option)
        assert opt.type in (int, float, str) and opt.description
        assert opt.default is None or isinstance(opt.default, opt.type)
        assert not opt.choices or opt.default in opt.choices


@pytest.mark.parametrize("name", INSTALLED)
def test_a_misspelt_option_is_refused_naming_the_backend_and_the_accepted_ones(name):
    accepted = list(load_backend(name).OPTIONS)
    t0 = time.monotonic()
    with pytest.raises(ParameterError) as err:
        solve(INSTANCES[0], backend=name, time_limit_s=5, ils_time=0.1)  # for ils_time_s
    msg = str(err.value)
    assert "'ils_time'" in msg and f"backend {name!r}" in msg
    assert all(a in msg for a in accepted) and accepted  # every backend declares some
    assert time.monotonic() - t0 < 1.0  # refused before any work


@pytest.mark.parametrize("name", INSTALLED)
def test_unknown_options_are_all_named(name):
    with pytest.raises(ParameterError, match=r"unknown options 'bogus', 'nope' for backend"):
        solve(INSTANCES[0], backend=name, time_limit_s=5, bogus=1, nope=2)


@pytest.mark.parametrize("name", INSTALLED)
def test_an_option_of_the_wrong_type_is_refused(name):
    opt_name, opt = next(iter(load_backend(name).OPTIONS.items()))
    bad = "x" if opt.type is not str else 3
    with pytest.raises(ParameterError, match=rf"option '{opt_name}' of backend '{name}' must be"):
        solve(INSTANCES[0], backend=name, time_limit_s=5, **{opt_name: bad})


def test_a_str_option_outside_its_choices_is_refused():
    with pytest.raises(ParameterError, match=r"'some' is not a valid option 'dssr_init'"):
        solve(INSTANCES[0], backend="dp", time_limit_s=5, dssr_init="some")


def test_declared_options_are_accepted():
    sol = solve(INSTANCES[0], backend="dp", time_limit_s=10, ils_time_s=0.1, max_no_improve=5,
                dssr_init="none")
    assert sol.status == "optimal"
    sol = solve(INSTANCES[0], backend="heuristic", formulation="ils", time_limit_s=10,
                ils_time_s=0.2, max_no_improve=5)
    assert sol.feasible


def test_every_backend_but_the_heuristic_declares_the_warm_start_options():
    for name in INSTALLED:
        options = load_backend(name).OPTIONS
        if name != "heuristic":
            assert set(WARM_START_OPTIONS) <= set(options), name


class _Recording(dict):
    """An options dict that records every key a backend reads."""

    def __init__(self) -> None:
        super().__init__()
        self.read: set[str] = set()

    def get(self, key, default=None):
        self.read.add(key)
        return super().get(key, default)

    def __getitem__(self, key):
        self.read.add(key)
        return super().__getitem__(key)

    def __contains__(self, key):
        self.read.add(key)
        return super().__contains__(key)


@pytest.mark.parametrize(("name", "formulation"),
                         [(b, f) for b in INSTALLED for f in load_backend(b).FORMULATIONS])
def test_every_option_a_backend_reads_is_declared(name, formulation):
    """Run each formulation of each backend with a request whose options record the keys read."""
    module = load_backend(name)
    opts = _Recording()
    req = SolveRequest(formulation=formulation, time_limit_s=3.0, phases=("reward", "length"),
                       seed=0, threads=1, deadline=time.monotonic() + 3.0, options=opts)
    out = module.solve(INSTANCES[1], req)
    assert out.route is not None
    assert opts.read <= set(module.OPTIONS), opts.read - set(module.OPTIONS)


def _option_keys_read(path: Path) -> set[str]:
    """The literal keys read as ``<...>options.get("k", ...)`` or ``<...>options["k"]``."""
    keys = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        target = key = None
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                and node.func.attr == "get" and node.args:
            target, key = node.func.value, node.args[0]
        elif isinstance(node, ast.Subscript):
            target, key = node.value, node.slice
        if target is None or not isinstance(key, ast.Constant) or not isinstance(key.value, str):
            continue
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("options", "opts"):
            keys.add(key.value)
    return keys


def test_every_option_read_anywhere_in_optw_is_declared():
    """Also the code paths the run above does not reach: each key read in the optw package is
    declared by a backend, and those solve() reads (its warm start) by WARM_START_OPTIONS."""
    declared = set().union(*(load_backend(b).OPTIONS for b in INSTALLED))
    seen = set()
    for path in sorted(OPTW_SRC.rglob("*.py")):
        keys = _option_keys_read(path)
        seen |= keys
        assert keys <= declared, f"{path.name} reads undeclared {sorted(keys - declared)}"
        if path.name == "solve.py":
            assert keys <= set(WARM_START_OPTIONS), sorted(keys - set(WARM_START_OPTIONS))
    assert {"ils_time_s", "max_no_improve", "dssr_init", "heuristic_share",
            "exact_until"} <= seen  # the scan does see the reads


def test_a_partitioned_solve_refuses_a_misspelt_option():
    """The options reach solve() through the partitioning too: a typo is refused, not ignored."""
    from aheadcover.optw.partition import solve_exact_dnc, solve_limited_loss

    with pytest.raises(ParameterError, match="unknown option 'ils_tim' for backend 'highs'"):
        solve_exact_dnc(INSTANCES[0], time_limit_s=5, ils_tim=0.1)
    with pytest.raises(ParameterError, match="unknown option 'ils_tim' for backend 'dp'"):
        solve_limited_loss(INSTANCES[0], 0.3, backend="dp", time_limit_s=5, ils_tim=0.1)
