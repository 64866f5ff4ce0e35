"""What is learned from: runs of a task, each its reports in order and its outcome, held in columns.

A run's reports are each granted model's report with the state variables when it
was granted (what the report was drawn in, sec. 9.2); its outcome is the action
taken, the utility it realised and, where the world knows it (a simulation), the
truth.  A study's rows carry the reports in a ``reports`` column
(:func:`reports_type`), and a run's event log in its ``report`` events and its last
``outcome`` event.  Both become one :class:`Runs`: pyarrow tables, so that a
million rows are grouped and counted in columns, never row by row in Python.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pyarrow as pa

    from sensorplan.planner.control import TaskResult

def reports_type() -> "pa.DataType":
    """The pyarrow type of a run's reports: a list of (model, report, state variables when granted)."""
    import pyarrow as pa

    return pa.list_(pa.struct([("model", pa.string()), ("report", pa.string()),
                               ("state", pa.map_(pa.string(), pa.float64()))]))


def report_records(result: "TaskResult") -> list[dict[str, Any]]:
    """A run's reports in the order they were taken in, as a study's ``reports`` column holds them."""
    return [{"model": r.model, "report": r.report, "state": dict(r.state)} for c in result.cycles for r in c.reports]


@dataclass(frozen=True)
class Runs:
    """Runs of one task, from one set of description files, to learn from.

    ``reports`` has one row per report: ``run`` (the run's number), ``model``,
    ``report`` and ``state`` (a map of the state variables when it was granted).
    ``outcomes`` has one row per run: ``run``, ``actuator_action``, ``utility`` and
    ``truth`` (a map of each variable the world says to its state by its own name;
    null where the truth is hidden).  ``files`` is the description files' digest the
    runs were made with ("" when they do not say), ``source`` what they were read
    from, for messages.
    """

    task: str
    files: str
    source: str
    reports: "pa.Table"
    outcomes: "pa.Table"

    @property
    def count(self) -> int:
        """How many runs."""
        return self.outcomes.num_rows


def runs_table(records: Sequence[Mapping[str, Any]]) -> "pa.Table":
    """The ``outcomes`` table of runs given as dicts (run, actuator_action, utility, truth)."""
    import pyarrow as pa

    return pa.Table.from_pylist(list(records), schema=pa.schema([
        ("run", pa.int64()), ("actuator_action", pa.string()), ("utility", pa.float64()),
        ("truth", pa.map_(pa.string(), pa.string()))]))


def reports_table(records: Sequence[Mapping[str, Any]]) -> "pa.Table":
    """The ``reports`` table of reports given as dicts (run, model, report, state)."""
    import pyarrow as pa

    return pa.Table.from_pylist(list(records), schema=pa.schema([
        ("run", pa.int64()), ("model", pa.string()), ("report", pa.string()),
        ("state", pa.map_(pa.string(), pa.float64()))]))
