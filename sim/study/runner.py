"""A whole study, start to summary: open the folder, run what is not kept yet, resume, and summarise.

The command line only parses and prints: this is where a study's episodes are
keyed, the kept ones skipped, the pending ones run on Dask, and the folder's rows
of this study summarised.  What goes wrong is said by the exceptions below, each
naming what the caller gave (the folder, the cluster), so that a front end can
name its own flag.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .design import Design
from .episodes import Files


class FolderRefused(ValueError):
    """The output folder holds another study's rows, or cannot be opened."""


class FolderFull(OSError):
    """A chunk of rows could not be written; the chunks before it stay, and a run resumes from them."""


class ClusterUnreachable(OSError):
    """The cluster could not be started or reached."""


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during the run: ``kept`` of ``total`` episodes are in the folder."""

    def __init__(self, kept: int, total: int) -> None:
        super().__init__(f"{kept} of {total} episodes kept")
        self.kept, self.total = kept, total


@dataclass(frozen=True)
class StudyResult:
    """A study's outcome: its episodes by key, how many ran now, and the folder's rows of it."""

    design: Design
    episodes: Mapping[str, Any]
    ran: int
    rows: list[dict[str, Any]]

    @property
    def kept_before(self) -> int:
        return len(self.episodes) - self.ran


def run_study(design: Design, files: Files, folder: str | Path, workers: int, scheduler: str | None = None,
              engine: str = "auto", progress: bool = True) -> StudyResult:
    """Run ``design``'s episodes not yet kept in ``folder``; the folder's rows of the study, each once.

    Episodes already in the folder (a run cut off, or a study grown) are not run
    again; each row is keyed by the design (its world, files, inputs, seed and
    settings), so that a row counts once.  Summing the rows up is the caller's
    (:mod:`.summary`, :mod:`.task_study`).  ``workers`` local processes, or the Dask cluster at
    ``scheduler``, run the rest, valued by ``engine``.
    """
    from .cluster import Progress, dask_client, run_pending
    from .episodes import WorkerFiles
    from .store import ResultStore, StoreError, StudyMismatch

    store = ResultStore(folder, design, files.digest)
    try:
        store.open()
    except (StudyMismatch, OSError) as exc:
        raise FolderRefused(str(exc)) from None
    episodes = {design.key(s, files.digest): s for s in design.episodes()}
    kept = store.keys()
    pending = [s for k, s in episodes.items() if k not in kept]
    ran = 0
    if pending:
        shown = Progress(len(episodes), len(episodes) - len(pending)) if progress else None
        try:
            with dask_client(workers, scheduler) as client:
                ran = run_pending(pending, design, files, store, client, shown, engine=engine)
        except KeyboardInterrupt as exc:  # its cause says which signal it was
            raise StudyInterrupted(len(episodes.keys() & store.keys()), len(episodes)) from exc
        except WorkerFiles:
            raise
        except StoreError as exc:
            raise FolderFull(str(exc)) from None
        except (OSError, TimeoutError) as exc:
            raise ClusterUnreachable(str(exc)) from None
    rows = [r for r in store.table().to_pylist() if design.row_key(r, store.files_digest) in episodes]
    return StudyResult(design, episodes, ran, rows)
