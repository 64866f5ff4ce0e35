"""A task study's rows as runs to learn from (:class:`sensorplan.learning.Runs`), read in columns.

The folder's ``_study.json`` says the task and the description files' digest; its
chunks are read with pyarrow, each row once (a row two chunks hold, after a resumed
study, counts once), and the ``reports`` column is flattened to one row per report
without a Python object per row.  A door study's rows are runs of the door task;
rows written before reports were kept are refused by name.
"""

from __future__ import annotations

import re
from pathlib import Path

from sensorplan.learning.samples import Runs

from ..facts import TASK
from ..worlds import WORLDS
from .store import LATER_COLUMNS, META, StudyMismatch, _regular, first_rows, read_meta

#: The columns a task study's rows need for learning.
NEEDED = ("seed", "truth", "actuator_action", "utility", "reports")

#: Where one ``VAR=STATE`` of a row's truth ends: before ``,`` and the next variable's name and ``=``.
_NEXT = re.compile(r",(?=[A-Za-z_][A-Za-z0-9_]*=)")


def _truth(text: str) -> list[tuple[str, str]]:
    """``door=door_open,pos=pos_cor`` as (variable, state by its own name) pairs.

    >>> _truth("mood=mood_good"), _truth("Age=0-3_days,smoke=yes")
    ([('mood', 'mood_good')], [('Age', '0-3_days'), ('smoke', 'yes')])
    """
    if not text:
        return []
    return [tuple(part.split("=", 1)) for part in _NEXT.split(text)]  # type: ignore[misc]


def study_runs(folder: str | Path) -> Runs:
    """The runs a task study's folder keeps; a folder that is not one is a :class:`StudyMismatch`."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    folder = Path(folder)
    if not (folder / META).exists():
        raise StudyMismatch(f"{folder}: no study here (no {META})")
    meta = read_meta(folder, "give a task study's folder")
    task = meta.get("task")
    if task is None and meta.get("world") in WORLDS:
        task = TASK  # a door study's rows are runs of the door task
    if not isinstance(task, str):
        raise StudyMismatch(f"{folder}: {META} names no task whose runs these are")
    parameters = [str(p) for p in meta.get("parameters") or []]
    keys = ["seed", *parameters] if "task" in meta else ["beta", "uncertainty", "seed", *parameters]
    tables = []
    for path in sorted(folder.glob("part-*.parquet")):
        if not _regular(path):
            continue
        try:
            table = pq.read_table(path)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise StudyMismatch(f"{path} cannot be read ({type(exc).__name__}); run the study again with "
                                "--repair") from None
        missing = [c for c in (*NEEDED, *keys) if c not in table.schema.names]
        if missing and set(missing) <= LATER_COLUMNS:
            raise StudyMismatch(f"{path}: rows written before the reports were kept (no column 'reports'); "
                                "run the study again in a new folder to learn from it")
        if missing:
            raise StudyMismatch(f"{path} is not a chunk of a task study's rows (no column {missing[0]!r})")
        tables.append(table.select(list(dict.fromkeys([*NEEDED, *keys]))))
    if not tables:
        raise StudyMismatch(f"{folder}: the study keeps no rows yet")
    rows = pa.concat_tables(tables, promote_options="permissive")
    rows = first_rows(rows, keys)
    if rows.column("reports").null_count:
        raise StudyMismatch(f"{folder}: rows written before the reports were kept (reports missing); run the "
                            "study again in a new folder to learn from it")
    runs = pa.array(range(rows.num_rows), pa.int64())
    truths = rows.column("truth").combine_chunks().dictionary_encode()
    parsed = pa.array([_truth(t) if t is not None else None for t in truths.dictionary.to_pylist()],
                      pa.map_(pa.string(), pa.string()))
    outcomes = pa.table({"run": runs, "actuator_action": rows.column("actuator_action"),
                         "utility": rows.column("utility"), "truth": parsed.take(truths.indices)})
    reports = rows.column("reports").combine_chunks()
    flat = pc.list_flatten(reports)
    table = pa.table({"run": pc.take(runs, pc.list_parent_indices(reports)), "model": flat.field("model"),
                      "report": flat.field("report"), "state": flat.field("state")})
    return Runs(task, str(meta.get("files", "")), str(folder), table, outcomes)
