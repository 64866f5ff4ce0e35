"""What a worker process of a study's own LocalCluster does as it starts (a Dask preload).

Ctrl-C reaches a terminal's whole process group, workers included.  Only the
study's client acts on it: it writes the finished rows, then closes the cluster.
So a worker ignores SIGINT; SIGTERM keeps its default, so that the cluster, or a
job system, can still stop it.
"""

from __future__ import annotations

import signal


def dask_setup(worker: object) -> None:
    """Called by Dask in the worker process's main thread as the worker starts."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
