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

from .design import EpisodeSpec, StudyDesign, episode_key, spec_key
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
    """A study's outcome: its episodes, how many ran now, the folder's rows of it, the cells and indices."""

    design: StudyDesign
    episodes: Mapping[str, EpisodeSpec]
    ran: int
    rows: list[dict[str, Any]]
    cells: list
    indices: list

    @property
    def kept_before(self) -> int:
        return len(self.episodes) - self.ran


def run_study(design: StudyDesign, files: Files, folder: str | Path, workers: int, scheduler: str | None = None,
              engine: str = "auto", progress: bool = True) -> StudyResult:
    """Run ``design``'s episodes not yet kept in ``folder`` and summarise every one of them.

    Episodes already in the folder (a run cut off, or a study grown) are not run
    again; each row is keyed by its world, files, cell, seed and settings, so that a
    row counts once.  ``workers`` local processes, or the Dask cluster at
    ``scheduler``, run the rest, valued by ``engine``.
    """
    from .cluster import Progress, dask_client, run_pending
    from .episodes import WorkerFiles
    from .store import ResultStore, StoreError, StudyMismatch
    from .summary import cells, sobol_indices

    store = ResultStore(folder, design.world, files.digest, design.names)
    try:
        store.open()
    except (StudyMismatch, OSError) as exc:
        raise FolderRefused(str(exc)) from None
    episodes = {spec_key(s, design.world, files.digest): s for s in design.episodes()}
    kept = store.keys()
    pending = [s for k, s in episodes.items() if k not in kept]
    ran = 0
    if pending:
        shown = Progress(len(episodes), len(episodes) - len(pending)) if progress else None
        try:
            with dask_client(workers, scheduler) as client:
                ran = run_pending(pending, design.world, files, store, client, shown, engine=engine)
        except KeyboardInterrupt:
            raise StudyInterrupted(len(episodes.keys() & store.keys()), len(episodes)) from None
        except WorkerFiles:
            raise
        except StoreError as exc:
            raise FolderFull(str(exc)) from None
        except (OSError, TimeoutError) as exc:
            raise ClusterUnreachable(str(exc)) from None
    rows = [r for r in store.table().to_pylist()
            if episode_key(design.world, store.files_digest, r["beta"], r["uncertainty"], r["seed"],
                           [r[n] for n in design.names]) in episodes]
    summary = cells(rows, design)
    indices = sobol_indices(rows, design) if design.perturbations else []
    return StudyResult(design, episodes, ran, rows, summary, indices)
