"""A study's rows as a Parquet dataset (pyarrow) that a kill cannot spoil and a re-run resumes.

The folder holds ``_study.json`` (what the study is, as its design says: its world,
its files' digest, its perturbed parameters, ...) and ``part-*.parquet`` files, each a chunk of rows
written to a hidden temporary file and renamed into place, so that a reader sees a
chunk whole or not at all.  pyarrow's dataset reader skips the hidden files.  An
episode's key is computed from its row's inputs, so the rows carry no extra column
and resuming skips exactly the episodes already kept.

A folder is one study: ``_study.lock`` is held (``fcntl.flock``) while a study
reads or writes it, so a second one is refused naming the first; a row counts once
however many chunks hold it; and a chunk that is not one of the study's (empty,
cut short, another schema) is refused by name, or moved aside to ``_bad/`` by
:meth:`ResultStore.repair` so that its episodes run again.
"""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import socket
import stat
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from .design import Design

#: The pyarrow type of each kind of column but ``reports``: a run's reports in order, each its model, its
#: report and the state variables when it was granted (:func:`sensorplan.learning.samples.reports_type`).
ARROW_TYPES = {"float": "float64", "int": "int64", "str": "string", "bool": "bool_"}

#: Columns that chunks written before them lack: such a chunk is read with the column missing (null), so that
#: a study's earlier rows stay valid and resume.
LATER_COLUMNS = frozenset({"reports", "truth", "utility"})


def arrow_type(kind: str):
    """The pyarrow type of a column of ``kind``."""
    import pyarrow as pa

    if kind == "reports":
        from sensorplan.learning.samples import reports_type

        return reports_type()
    return getattr(pa, ARROW_TYPES[kind])()

META = "_study.json"
LOCK = "_study.lock"
#: Where :meth:`ResultStore.repair` moves the chunks it cannot read.
BAD = "_bad"


class StudyMismatch(ValueError):
    """The folder holds the rows of another study."""


class StoreError(OSError):
    """A chunk of rows could not be written (the folder is full or gone); the chunks before it stay."""


class StudyLocked(StudyMismatch):
    """Another study is writing the folder."""


class BadChunk(StudyMismatch):
    """A ``part-*.parquet`` file that is not a chunk of this study's rows."""

    def __init__(self, path: Path, why: str) -> None:
        super().__init__(f"{path} is not a chunk of this study's rows ({why}); run again with --repair to move "
                         f"it aside and run its episodes again")
        self.path = path


class ResultStore:
    """The Parquet dataset of one study in ``folder``."""

    def __init__(self, folder: str | Path, design: Design, files_digest: str) -> None:
        self.folder = Path(folder)
        self.design, self.files_digest, self.parameters = design, files_digest, list(design.names)
        self.meta: dict[str, object] = design.meta(files_digest)

    @contextmanager
    def locked(self) -> Iterator[None]:
        """The folder made and held for this study alone, until the block ends; a folder another study holds
        is refused (:class:`StudyLocked`), naming that study's process.  The lock ends with the process."""
        self.folder.mkdir(exist_ok=True)
        path = self.folder / LOCK
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
                         | getattr(os, "O_NOFOLLOW", 0), 0o644)
        except OSError as exc:
            raise StudyMismatch(f"{path} cannot be opened ({exc.strerror or exc}); give a new folder") from None
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise StudyMismatch(f"{path} is not a regular file; give a new folder")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                read = ""
                for _ in range(10):  # the holder writes who it is just after it takes the lock
                    read = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
                    if read:
                        break
                    time.sleep(0.02)
                holder = "".join(c if c.isprintable() else "?" for c in read) or "a process"
                raise StudyLocked(f"{self.folder} is being written by another study ({holder}); wait for it to "
                                  "end, or give a new folder") from None
            since = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"process {os.getpid()} on {socket.gethostname()}, since {since}\n".encode(), 0)
            yield
        finally:
            os.close(fd)  # the lock goes with the descriptor

    def open(self) -> None:
        """Make the folder, or check that the study already in it is this one."""
        self.folder.mkdir(exist_ok=True)
        path = self.folder / META
        if path.exists() or path.is_symlink():
            found = read_meta(self.folder, "give a new folder")
            if found != self.meta:
                diff = [k for k in {**self.meta, **found} if found.get(k) != self.meta.get(k)]
                raise StudyMismatch(f"{self.folder} holds another study (its {' and '.join(diff)} "
                                    f"{'differs' if len(diff) == 1 else 'differ'}); give a new folder, or the same "
                                    "inputs (world, files, task, truth, --perturb names) to resume it")
            return
        if any(self.folder.glob("part-*.parquet")):
            raise StudyMismatch(f"{self.folder} holds rows without a {META}; give a new folder")
        tmp = self.folder / f".{META}.{uuid.uuid4().hex}.tmp"
        tmp.write_text(json.dumps(self.meta, indent=2), encoding="utf-8")
        os.replace(tmp, path)

    def schema(self):
        import pyarrow as pa

        return pa.schema([(c, arrow_type(kind)) for c, kind in self.design.columns()]
                         + [(p, pa.float64()) for p in self.parameters])

    def append(self, rows: Sequence[dict]) -> None:
        """Write ``rows`` as one new part, atomically."""
        if not rows:
            return
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = self.schema()
        table = pa.Table.from_pylist(list(rows), schema=schema)
        name = f"part-{uuid.uuid4().hex}.parquet"
        tmp = self.folder / f".{name}.tmp"
        try:
            pq.write_table(table, tmp)
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp, self.folder / name)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise StoreError(f"cannot write a chunk of {len(rows)} rows ({exc})") from None

    def parts(self) -> list[Path]:
        return sorted(self.folder.glob("part-*.parquet"))

    def _read(self, path: Path):
        """One chunk, checked to be this study's: its columns, their types and no missing key."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = self.schema()
        if not _regular(path):
            raise BadChunk(path, "not a regular file")
        try:
            table = pq.read_table(path)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise BadChunk(path, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'unreadable'}"
                                 [:200]) from None
        later = [n for n in schema.names if n in LATER_COLUMNS and n not in table.schema.names]
        if later and set(table.schema.names) | set(later) == set(schema.names):
            for name in later:
                table = table.append_column(schema.field(name), pa.nulls(len(table), schema.field(name).type))
            table = table.select(schema.names)
        if table.schema.names != schema.names:
            missing = [n for n in schema.names if n not in table.schema.names]
            extra = [n for n in table.schema.names if n not in schema.names]
            why = (f"no column {missing[0]!r}" if missing else f"a column {extra[0]!r} the study does not have"
                   if extra else "its columns in another order")
            raise BadChunk(path, why)
        for field in schema:
            found = table.schema.field(field.name).type
            if found != field.type:
                raise BadChunk(path, f"column {field.name!r} is {found}, not {field.type}")
        for name in (*self.design.key_columns, *self.parameters):
            if table.column(name).null_count:
                raise BadChunk(path, f"column {name!r} has missing values")
        return table

    def table(self):
        """Every row kept, as one pyarrow table (empty when there are none); a chunk that is not this
        study's is refused (:class:`BadChunk`).  A row in two chunks is there twice: see :meth:`rows`."""
        import pyarrow as pa

        parts = self.parts()
        if not parts:
            return self.schema().empty_table()
        return pa.concat_tables([self._read(p) for p in parts])

    def kept(self, episodes: "set[str] | frozenset[str]"):
        """The rows kept of ``episodes`` (by key), each once (the first chunk's, by name, where two hold it), as
        one pyarrow table in the chunks' order: what a summary reads, in columns."""
        import pyarrow as pa

        table = first_rows(self.table(), [*self.design.key_columns, *self.parameters])
        keys = table.select([*self.design.key_columns, *self.parameters]).to_pylist()
        mine = pa.array([self.design.row_key(k, self.files_digest) in episodes for k in keys], pa.bool_())
        return table.filter(mine)

    def rows(self) -> dict[str, dict]:
        """Every episode kept, by key, each once (the first chunk's, by name, where two hold it)."""
        kept: dict[str, dict] = {}
        for row in self.table().to_pylist():
            kept.setdefault(self.design.row_key(row, self.files_digest), row)
        return kept

    def keys(self) -> set[str]:
        """The keys of the episodes kept."""
        table = self.table().select([*self.design.key_columns, *self.parameters])
        return {self.design.row_key(row, self.files_digest) for row in table.to_pylist()}

    def repair(self) -> list[Path]:
        """Move every chunk that is not this study's to ``_bad/``, so that its episodes run again; returns
        where each went."""
        moved = []
        for path in self.parts():
            try:
                self._read(path)
            except BadChunk:
                (self.folder / BAD).mkdir(exist_ok=True)
                target = self.folder / BAD / path.name
                os.replace(path, target)
                moved.append(target)
        return moved


def read_meta(folder: Path, then: str) -> dict:
    """What the study in ``folder`` is (its ``_study.json``); one that cannot be read is a
    :class:`StudyMismatch` ending with ``then``, what to do instead."""
    path = folder / META
    if not _regular(path):
        raise StudyMismatch(f"{path} is not a regular file; {then}")
    try:
        found = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StudyMismatch(f"{path} cannot be read ({exc}); {then}") from None
    if not isinstance(found, dict):
        raise StudyMismatch(f"{path} is not a study's description; {then}")
    return found


def _regular(path: Path) -> bool:
    """Whether ``path`` is a regular file itself (not a link, FIFO or device, which could hang a read)."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def first_rows(table, keys: Sequence[str]):
    """Each combination of ``keys``' first row, in the table's order: a row that two chunks hold (a resumed
    study) counts once.  Grouped in columns."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if table.num_rows == 0:
        return table
    at = table.append_column("_at", pa.array(range(table.num_rows), pa.int64()))
    first = at.group_by(list(keys), use_threads=False).aggregate([("_at", "min")]).column("_at_min")
    return table.take(pc.take(first, pc.sort_indices(first)))
