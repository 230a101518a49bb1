"""Fixtures of the runner and executor tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def cluster():
    """A 2-worker LocalCluster on loopback, shared by the runner and executor tests; a trial
    survives one worker death (tests)."""
    distributed = pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 2}):
        cl = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None, host="127.0.0.1", silence_logs=50)
    client = distributed.Client(cl, set_as_default=False)
    client.wait_for_workers(2, timeout=60)
    yield cl, client
    client.close()
    cl.close()
