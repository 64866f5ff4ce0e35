"""A study's rows as a Parquet dataset (pyarrow) that a kill cannot spoil and a re-run resumes.

The folder holds ``_study.json`` (what the study is, as its design says: its world,
its files' digest, its perturbed parameters, ...) and ``part-*.parquet`` files, each a chunk of rows
written to a hidden temporary file and renamed into place, so that a reader sees a
chunk whole or not at all.  pyarrow's dataset reader skips the hidden files.  An
episode's key is computed from its row's inputs, so the rows carry no extra column
and resuming skips exactly the episodes already kept.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Sequence
from pathlib import Path

from .design import Design

#: The pyarrow type of each kind of column.
ARROW_TYPES = {"float": "float64", "int": "int64", "str": "string", "bool": "bool_"}

META = "_study.json"


class StudyMismatch(ValueError):
    """The folder holds the rows of another study."""


class StoreError(OSError):
    """A chunk of rows could not be written (the folder is full or gone); the chunks before it stay."""


class ResultStore:
    """The Parquet dataset of one study in ``folder``."""

    def __init__(self, folder: str | Path, design: Design, files_digest: str) -> None:
        self.folder = Path(folder)
        self.design, self.files_digest, self.parameters = design, files_digest, list(design.names)
        self.meta: dict[str, object] = design.meta(files_digest)

    def open(self) -> None:
        """Make the folder, or check that the study already in it is this one."""
        self.folder.mkdir(exist_ok=True)
        path = self.folder / META
        if path.exists():
            try:
                found = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise StudyMismatch(f"{path} cannot be read ({exc}); give a new folder") from None
            if not isinstance(found, dict):
                raise StudyMismatch(f"{path} is not a study's description; give a new folder")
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

        return pa.schema([(c, getattr(pa, ARROW_TYPES[kind])()) for c, kind in self.design.columns()]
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

    def table(self):
        """Every row kept, as one pyarrow table (empty when there are none)."""
        import pyarrow as pa
        import pyarrow.dataset as ds

        parts = sorted(self.folder.glob("part-*.parquet"))
        if not parts:
            return self.schema().empty_table()
        return pa.concat_tables([ds.dataset(str(p), format="parquet", schema=self.schema()).to_table()
                                 for p in parts])

    def keys(self) -> set[str]:
        """The keys of the episodes kept."""
        table = self.table().select([*self.design.key_columns, *self.parameters])
        return {self.design.row_key(row, self.files_digest) for row in table.to_pylist()}
