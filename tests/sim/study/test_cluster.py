"""The cluster a study starts: Dask's own log records (tracebacks of comms closed under a killed worker)
stay out of the output, in this process and in every worker, and nothing is left changed afterwards."""

import logging
import os

import pytest

from sensorplan.sim.study.cluster import WORKER_LOG_LEVEL, dask_client


def _distributed_level() -> tuple[int, str | None]:
    return logging.getLogger("distributed").getEffectiveLevel(), os.environ.get(WORKER_LOG_LEVEL)


@pytest.mark.slow
def test_dask_logs_are_quiet_in_the_client_and_in_its_workers_and_restored_after():
    import distributed  # noqa: F401 - its import sets the levels this test compares with
    before = _distributed_level()
    with dask_client(1, None) as client:
        # Only what a worker can import goes to it: a logger pickles by its name, os.getenv by reference.
        level = client.submit(logging.Logger.getEffectiveLevel, logging.getLogger("distributed"), pure=False)
        variable = client.submit(os.getenv, WORKER_LOG_LEVEL, pure=False)
        assert (level.result(timeout=60), variable.result(timeout=60)) == (logging.CRITICAL, "critical")
        assert _distributed_level() == (logging.CRITICAL, "critical")
    assert _distributed_level() == before
