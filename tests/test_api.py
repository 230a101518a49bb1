"""The library's front door: ``aheadcover.__all__`` (issue 17)."""

from __future__ import annotations

import subprocess
import sys

import pytest

import aheadcover


@pytest.mark.parametrize("name", sorted(set(aheadcover.__all__) - {"__version__"}))
def test_every_public_name_resolves_to_its_module_object(name):
    obj = getattr(aheadcover, name)
    module = aheadcover._EXPORTS[name]
    assert obj is getattr(sys.modules[module], name)
    assert name in dir(aheadcover)


def test_all_lists_exactly_the_exports():
    assert sorted(aheadcover.__all__) == sorted(["__version__", *aheadcover._EXPORTS])


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'Nonesuch'"):
        aheadcover.Nonesuch  # noqa: B018


def test_importing_the_package_imports_no_computing_module():
    code = ("import sys, aheadcover; "
            "print(sorted(m for m in sys.modules if m.startswith('aheadcover.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_the_one_call_path_works_from_the_front_door():
    import aheadcover as ac

    corridor = ac.Corridor(ac.Route.straight(600.0), 200.0, 5.0, 50.0)
    res = ac.cover(corridor, ac.make_planner("conformal"), 25.0, cell_m=5.0)
    assert res.coverage_fraction > 0.99
    assert isinstance(res, ac.CoverageResult)
