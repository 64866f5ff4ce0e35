"""One batch of a study's episodes, as a worker runs it.

A worker loads the description files' texts the client read once per process
(never the files themselves), and runs its episodes as the study's
design says (:meth:`~.design.Design.rows`), on the simulated clock.  In the
pybullet world every episode builds its scene on the process's one DIRECT
connection.
"""

from __future__ import annotations

import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from sensorplan.descriptions.loader import Descriptions, library_files, load_sources, read_sources, trusted_sources
from sensorplan.descriptions.networks import NetworkText
from sensorplan.descriptions.source import Source, descriptions_digest

from .design import Design

@dataclass(frozen=True)
class Files:
    """The description files a study reads, as its client read them (none given: the shipped door library):
    their texts, whether each may run code, and their digest.

    Workers load these texts, never the files: what they run is what the client
    read, checked and hashed, wherever they are and whatever the paths hold now.
    """

    sources: tuple[Source, ...]
    trusted: tuple[bool, ...]
    digest: str
    #: The network files the tasks name, as the client read them ((file, network) -> text), sorted.
    networks: tuple[tuple[tuple[str, str], NetworkText], ...] = ()

    @classmethod
    def of(cls, paths: Sequence[str], trust: bool, library: str = "door") -> "Files":
        """The files read once, here, and loaded once to read the networks they name (none given: the shipped
        set ``library``); a file that cannot be read is a DescriptionError.  The digest covers the networks'
        texts too."""
        chosen = [str(Path(p).resolve()) for p in paths] or [str(p) for p in library_files(library)]
        sources = tuple(read_sources(chosen))
        trusted = trusted_sources(sources, trust)
        named = any("network" in s.text for s in sources)  # only a task that names a network file has one
        networks = tuple(sorted(load_sources(sources, trusted).networks.items())) if named else ()
        return cls(sources, trusted, descriptions_digest(sources, dict(networks)), networks)

    @property
    def paths(self) -> tuple[str, ...]:
        return tuple(s.path for s in self.sources)

    def load(self) -> Descriptions:
        """The descriptions of these texts, loaded once per process."""
        return _descriptions(self)


@lru_cache(maxsize=4)
def _descriptions(files: Files) -> Descriptions:
    """The files' texts loaded, once per process."""
    return load_sources(files.sources, files.trusted, dict(files.networks))


def run_batch(specs: Sequence[Any], design: Design, files: Files, engine: str = "auto") -> list[dict]:
    """Every episode of ``specs``, in order, valued by ``engine``: the task a worker is given."""
    return design.rows(specs, files.load(), engine)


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
