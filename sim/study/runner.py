"""A whole study, start to summary: open the folder, run what is not kept yet, resume, and summarise.

The command line only parses and prints: this is where a study's episodes are
keyed, the kept ones skipped, the pending ones run on Dask, and the folder's rows
of this study summarised.  What goes wrong is said by the exceptions below, each
naming what the caller gave (the folder, the cluster), so that a front end can
name its own flag.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .deadlines import ClusterTimeout, Deadlines
from .design import Design
from .episodes import Files
from .scheduler import SchedulerAddress, TlsFiles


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
    """A study's outcome: its episodes' keys, how many ran now, and the folder's rows of it (a pyarrow table,
    each episode once)."""

    design: Design
    episodes: frozenset[str]
    ran: int
    rows: Any
    #: The chunks ``repair`` moved aside, where they went.
    moved: tuple[Path, ...] = ()

    @property
    def kept_before(self) -> int:
        return len(self.episodes) - self.ran


def run_study(design: Design, files: Files, folder: str | Path, workers: int,
              scheduler: SchedulerAddress | None = None, engine: str = "auto", progress: bool = True,
              repair: bool = False, tls: TlsFiles | None = None, deadlines: Deadlines = Deadlines()) -> StudyResult:
    """Run ``design``'s episodes not yet kept in ``folder``; the folder's rows of the study, each once.

    Episodes already in the folder (a run cut off, or a study grown) are not run
    again; each row is keyed by the design (its world, files, inputs, seed and
    settings), so that a row counts once, whichever chunks hold it.  The folder is
    the study's alone while it runs.  A chunk that is not the study's is refused,
    or with ``repair`` moved aside and its episodes run again.  Summing the rows up
    is the caller's (:mod:`.summary`, :mod:`.task_study`).  ``workers`` local
    processes, or the Dask cluster at ``scheduler`` (``tls`` for a ``tls://`` one), run the rest, valued by
    ``engine``, each wait within ``deadlines`` (:class:`~.deadlines.ClusterTimeout`).
    """
    from .store import ResultStore, StudyMismatch

    store = ResultStore(folder, design, files.digest)
    with ExitStack() as held:
        try:
            held.enter_context(store.locked())
            store.open()
            moved = tuple(store.repair()) if repair else ()
            kept = store.keys()
        except StudyMismatch as exc:
            raise FolderRefused(str(exc)) from None
        except OSError as exc:
            raise FolderRefused(f"{folder}: {exc.strerror or exc}") from None
        return _run_in(store, kept, design, files, workers, scheduler, engine, progress, moved, tls, deadlines)


def _run_in(store, kept: set[str], design: Design, files: Files, workers: int, scheduler: SchedulerAddress | None,
            engine: str, progress: bool, moved: tuple[Path, ...], tls: TlsFiles | None,
            deadlines: Deadlines) -> StudyResult:
    from .cluster import Progress, dask_client, run_pending
    from .store import StoreError

    # The design is streamed: its keys are one pass over it, and the pending episodes another, made as the
    # cluster takes them (a study at its limit has a million).
    episodes: set[str] = set()
    made = 0
    for spec in design.episodes():
        episodes.add(design.key(spec, files.digest))
        made += 1
    waiting = len(episodes - kept)
    ran = 0
    if waiting and getattr(design, "sequential", False):
        try:
            ran = _run_chain(store, kept, design, files, engine, Progress(len(episodes), len(episodes) - waiting)
                             if progress else None)
        except KeyboardInterrupt as exc:
            raise StudyInterrupted(len(episodes & store.keys()), len(episodes)) from exc
        except StoreError as exc:
            raise FolderFull(str(exc)) from None
    elif waiting:
        shown = Progress(len(episodes), len(episodes) - waiting) if progress else None
        try:
            with dask_client(workers, scheduler, tls, deadlines) as client:
                ran = run_pending(_pending(design, files.digest, kept, made > len(episodes)), design, files, store,
                                  client, shown, engine=engine, deadlines=deadlines, count=waiting)
        except KeyboardInterrupt as exc:  # its cause says which signal it was
            raise StudyInterrupted(len(episodes & store.keys()), len(episodes)) from exc
        except ClusterTimeout:
            raise
        except StoreError as exc:
            raise FolderFull(str(exc)) from None
        except (OSError, TimeoutError) as exc:
            raise ClusterUnreachable(str(exc)) from None
    return StudyResult(design, frozenset(episodes), ran, store.kept(episodes), moved)


#: Rows a learning study's chain writes at a time: what an interruption may cost.
CHAIN_CHUNK = 256


def _run_chain(store, kept: set[str], design: Design, files: Files, engine: str, progress) -> int:
    """A sequential design's episodes in order in this process (each learns from the ones before), the
    kept ones learned from again as their rows say; the rows written every :data:`CHAIN_CHUNK` and when
    stopped.  Returns how many ran."""
    from .cluster import Interrupts

    descriptions = files.load()
    rows = {k: r for k, r in store.rows().items() if k in kept} if kept else {}
    buffer: list[dict] = []
    ran = 0
    with Interrupts() as interrupts:
        try:
            for row in design.chain(descriptions, engine, rows, files.digest):  # type: ignore[attr-defined]
                buffer.append(row)
                ran += 1
                if progress is not None:
                    progress.advance(1)
                if len(buffer) >= CHAIN_CHUNK:
                    store.append(buffer)
                    buffer.clear()
                interrupts.check()
        finally:
            store.append(buffer)
            if progress is not None:
                progress.close()
    return ran


def _pending(design: Design, files_digest: str, kept: set[str], repeats: bool) -> Iterator[Any]:
    """The design's episodes not kept yet, in order, each once (a design that repeats one is checked)."""
    if not kept and not repeats:
        yield from design.episodes()
        return
    taken: set[str] = set()
    for spec in design.episodes():
        key = design.key(spec, files_digest)
        if key not in kept and key not in taken:
            if repeats:
                taken.add(key)
            yield spec
