"""The backend registry: no solver imported until used, an unavailable backend reported, and
the driver's feasibility gate on a backend's answer."""

from __future__ import annotations

import subprocess
import sys

import pytest

from aheadcover.errors import SolverError
from aheadcover.optw import solve
from aheadcover.optw.solvers import registry

from .._helpers import small_instances

INSTANCES = small_instances()


def test_registry_imports_no_solver_until_used():
    code = ("import sys\n"
            "import aheadcover.optw, aheadcover.optw.solvers, aheadcover.optw.partition\n"
            "from aheadcover.optw.solvers.registry import available_backends\n"
            "available_backends()\n"
            "print(sorted(m for m in ('highspy', 'ortools', 'gurobipy') if m in sys.modules))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert res.stdout.strip() == "[]"


def test_unavailable_backend_reports_cleanly(monkeypatch):
    fake = registry.BackendInfo("gurobi", "aheadcover.optw.solvers.gurobi",
                                "no_such_module_xyz", "test")
    monkeypatch.setitem(registry.BACKENDS, "gurobi", fake)
    assert "gurobi" not in registry.available_backends()
    with pytest.raises(SolverError, match="unavailable"):
        solve(INSTANCES[0], backend="gurobi")


def test_checker_gate_rejects_a_wrong_backend_answer(monkeypatch):
    """A backend that claims an infeasible route optimal gets status 'error', no route."""
    import types

    from aheadcover.optw.solvers.base import BackendOutcome

    inst = INSTANCES[0]
    bad_route = (0, *inst.customers.tolist(), inst.finish[0])  # everything: infeasible
    fake = types.ModuleType("fake_optw_backend")
    fake.NAME, fake.FORMULATIONS, fake.DEFAULT_FORMULATION = "fake", ("x",), "x"
    fake.OPTIONS = {}
    fake.solve = lambda i, req: BackendOutcome(bad_route, "optimal", 1e9, "fake")
    monkeypatch.setitem(sys.modules, "fake_optw_backend", fake)
    monkeypatch.setitem(registry.BACKENDS, "fake",
                        registry.BackendInfo("fake", "fake_optw_backend", None, "test"))
    sol = solve(inst, backend="fake", warm_start=False)
    assert sol.status == "error" and sol.route == ()
    assert "rejected by the feasibility checker" in sol.message


def test_a_module_that_is_not_a_backend_is_refused(monkeypatch):
    """The registry checks the Backend contract when it loads a module: no OPTIONS, no load."""
    import types

    fake = types.ModuleType("fake_optw_backend_without_options")
    fake.NAME, fake.FORMULATIONS, fake.DEFAULT_FORMULATION = "fake", ("x",), "x"
    fake.solve = lambda i, req: None
    monkeypatch.setitem(sys.modules, "fake_optw_backend_without_options", fake)
    monkeypatch.setitem(registry.BACKENDS, "fake",
                        registry.BackendInfo("fake", "fake_optw_backend_without_options", None,
                                             "test"))
    with pytest.raises(SolverError, match="lacks OPTIONS"):
        registry.load_backend("fake")
