"""One batch of a study's episodes, as a worker runs it.

A worker loads the description files once per process, checks that it read the
same files as the client (by their digest), and runs its episodes as the study's
design says (:meth:`~.design.Design.rows`), on the simulated clock.  In the
pybullet world every episode builds its scene on the process's one DIRECT
connection.
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from sensorplan.descriptions.loader import Descriptions, library_files, load, load_library

from .design import Design

@dataclass(frozen=True)
class Files:
    """The description files a study reads (none: the shipped door library), whether to trust them, their digest."""

    paths: tuple[str, ...]
    trust: bool
    digest: str

    @classmethod
    def of(cls, paths: Sequence[str], trust: bool) -> "Files":
        chosen = [str(Path(p).resolve()) for p in paths]
        return cls(tuple(chosen), trust, files_digest(chosen or [str(p) for p in library_files("door")]))


def files_digest(paths: Sequence[str]) -> str:
    """A hash of the files' bytes, in order."""
    h = hashlib.sha256()
    for p in paths:
        data = Path(p).read_bytes()
        h.update(len(data).to_bytes(8, "big"))
        h.update(data)
    return h.hexdigest()


class WorkerFiles(RuntimeError):
    """A worker read other description files than the client."""


@lru_cache(maxsize=4)
def _descriptions(files: Files) -> Descriptions:
    """The files as this process reads them, loaded once; refused if they are not the client's."""
    if not files.paths:
        return load_library("door")
    digest = files_digest(files.paths)
    if digest != files.digest:
        raise WorkerFiles(f"a worker reads other description files than the study's (at {files.paths[0]}, "
                          "...): a cluster's workers must see the same files at the same paths")
    return load(files.paths, trust=files.trust)


def run_batch(specs: Sequence[Any], design: Design, files: Files, engine: str = "auto") -> list[dict]:
    """Every episode of ``specs``, in order, valued by ``engine``: the task a worker is given."""
    return design.rows(specs, _descriptions(files), engine)


@dataclass(frozen=True)
class Packed:
    """A value pickled into one bytes object, as a batch's episodes go to a worker and its rows come back.

    Dask serialises a list, or an object that holds one, element by element, in the
    worker's event loop beside the next batch's work: for a model world's
    millisecond-long episodes that costs a third of their time.  The bytes are the
    study's own (its client's episodes, its workers' rows).
    """

    payload: bytes

    @classmethod
    def of(cls, value: object) -> "Packed":
        return cls(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))

    def value(self) -> Any:
        return pickle.loads(self.payload)  # noqa: S301 - made by this study's client or workers


def run_packed(specs: Packed, design: Design, files: Files, engine: str = "auto") -> Packed:
    """:func:`run_batch` on packed episodes, its rows packed: what the cluster runs."""
    return Packed.of(run_batch(specs.value(), design, files, engine))
