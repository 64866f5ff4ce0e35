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


@pytest.mark.slow
def test_the_pending_episodes_are_taken_as_the_cluster_needs_them_and_workers_ignore_ctrl_c(tmp_path):
    import signal

    from sensorplan.descriptions.loader import library_files, load_library
    from sensorplan.sim.study.cluster import IN_FLIGHT_PER_WORKER, run_pending
    from sensorplan.sim.study.episodes import Files
    from sensorplan.sim.study.store import ResultStore
    from sensorplan.sim.study.task_study import TaskStudy

    d = load_library("factory")
    design = TaskStudy("inspect_machine", tuple(m.default_request() for m in d.models.values()), runs=20000)
    files = Files.of([str(p) for p in library_files("factory")], False)
    taken = 0

    def pending():
        nonlocal taken
        for spec in design.episodes():
            taken += 1
            yield spec

    when_rows_came: list[int] = []
    store = ResultStore(tmp_path / "s", design, files.digest)
    store.open()
    with dask_client(1, None) as client:
        (worker,) = client.scheduler_info()["workers"]
        assert client.run(signal.getsignal, signal.SIGINT)[worker] == signal.SIG_IGN
        ran = run_pending(pending(), design, files, store, client, on_rows=lambda rows: when_rows_came.append(taken),
                          count=20000)
    assert ran == 20000 == taken == len(store.keys())
    assert when_rows_came[0] <= (IN_FLIGHT_PER_WORKER + 1) * 1024 < 20000
