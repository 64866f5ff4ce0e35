"""Runs read from event logs (``sensorplan run --log``): each run's ``report`` events and its ``outcome``.

A log is one JSON object per line (:mod:`sensorplan.planner.log`).  A run is the
``report`` events up to an ``outcome`` event, which names the task, the description
files' digest, the action, the utility it realised and the truth where the world
knew it.  Everything else in the log is passed over.  A line that is not such an
object, a field of the wrong type, or a log without an outcome is a
:class:`~sensorplan.learning.learner.LearnError` at ``FILE:LINE:COL``; only regular
files are read, and a line is at most :data:`LINE_LIMIT` bytes.
"""

from __future__ import annotations

import json
import math
import os
import stat
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .learner import LearnError
from .reading import open_regular
from .samples import Runs, reports_table, runs_table

#: The longest line a log may have (bytes): a run's events are short; a longer line is not a log's.
LINE_LIMIT = 1 << 20


def _text(where: str, record: dict, name: str) -> str:
    value = record.get(name)
    if not isinstance(value, str):
        raise LearnError(f"{where}: the {record.get('event')} event's {name!r} is not a string")
    return value


def _state(where: str, record: dict) -> dict[str, float]:
    value = record.get("state", {})
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, (int, float))
                                              and not isinstance(v, bool) and math.isfinite(v)
                                              for k, v in value.items()):
        raise LearnError(f"{where}: the report event's 'state' is not state variables with finite numbers")
    return {k: float(v) for k, v in value.items()}


def log_runs(paths: Sequence[str | Path]) -> Runs:
    """Every run of the logs at ``paths``, in order; the logs must be of one task and one set of files."""
    outcomes: list[dict[str, Any]] = []
    reports: list[dict[str, Any]] = []
    task = files = None
    first = ""
    for given in paths:
        path = Path(given)
        pending: list[dict[str, Any]] = []
        with open_regular(path, "a log that 'sensorplan run --log' wrote") as f:
            number = 0
            while raw := f.readline(LINE_LIMIT + 1):  # never more of a line than the limit in memory
                number += 1
                where = f"{path}:{number}:1"
                if len(raw) > LINE_LIMIT:
                    raise LearnError(f"{where}: a line of over {LINE_LIMIT} bytes is not a log's")
                if not raw.strip():
                    continue
                try:
                    record = json.loads(raw)
                except (ValueError, UnicodeDecodeError) as exc:
                    column = getattr(exc, "colno", 1)
                    raise LearnError(f"{path}:{number}:{column}: not a JSON object: "
                                     f"{str(exc).split(':')[0][:100]}") from None
                if not isinstance(record, dict):
                    raise LearnError(f"{where}: not a JSON object")
                kind = record.get("event")
                if kind == "report":
                    pending.append({"model": _text(where, record, "model"), "report": _text(where, record, "report"),
                                    "state": _state(where, record)})
                elif kind == "outcome":
                    run_task, run_files = _text(where, record, "task"), _text(where, record, "files")
                    if task is None:
                        task, files, first = run_task, run_files, str(path)
                    elif run_task != task:
                        raise LearnError(f"{where}: a run of task {run_task}, where {first} has runs of {task}")
                    elif run_files != files:
                        raise LearnError(f"{where}: a run made with other description files than {first}'s")
                    utility = record.get("utility")
                    truth = record.get("truth", {})
                    if not isinstance(utility, (int, float)) or isinstance(utility, bool):
                        raise LearnError(f"{where}: the outcome's 'utility' is not a number")
                    if not isinstance(truth, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                                              for k, v in truth.items()):
                        raise LearnError(f"{where}: the outcome's 'truth' is not variables with their states")
                    run = len(outcomes)
                    outcomes.append({"run": run, "actuator_action": _text(where, record, "actuator_action"),
                                     "utility": float(utility), "truth": truth or None})
                    reports += [{"run": run, **r} for r in pending]
                    pending = []
        if pending or not outcomes:
            raise LearnError(f"{path}: no outcome event ends its runs (a run cut short, or a log older than "
                             "outcome events); give logs that 'sensorplan run --log' wrote")
    if task is None or files is None:
        raise LearnError("--log: give at least one log")
    source = str(paths[0]) if len(paths) == 1 else f"{paths[0]} and {len(paths) - 1} more logs"
    return Runs(task, files, source, reports_table(reports), runs_table(outcomes))
