"""Fixtures of the OPTW tests (helpers live in ``_helpers.py``)."""

from __future__ import annotations

import pytest

from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.io import read_optw

from ._helpers import DATA


@pytest.fixture(scope="session")
def pr01() -> OPTWInstance:
    return read_optw(DATA / "pr01.txt")


@pytest.fixture(scope="session")
def c101() -> OPTWInstance:
    return read_optw(DATA / "c101.txt")
