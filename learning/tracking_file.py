"""The learning state between runs (``--learn-state FILE``): a :class:`~.online.Tracking` as JSON.

The file says whose counts it holds (the task and the description files' digest),
how they were started and are faded, how many episodes they have seen, and each
model's table axes, bins and counts.  It is read as untrusted input: a file that
is not JSON is refused at its ``FILE:LINE:COL``, and one of another task, other
files, other models or bins, or with counts that are not finite and >= 0, is
refused by name.  Only regular files are read, at most :data:`SIZE_LIMIT` bytes.
Writing it whole, then renaming it into place, is the caller's (the command line's).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .bins import Bins
from .learner import LearnError, ModelShape
from .online import Tracked, Tracking, check_forget
from .reading import open_regular

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions

#: What the file's first key says it is, and its format's version.
KIND = "sensorplan learning state"
VERSION = 1
#: The largest state file read (bytes).
SIZE_LIMIT = 64 << 20


def tracking_text(tracking: Tracking) -> str:
    """The state file's text: JSON, each number in full, so that reading it back gives the same counts."""
    return json.dumps({
        "kind": KIND, "version": VERSION, "task": tracking.task, "files": tracking.files,
        "prior_strength": tracking.strength, "forget": tracking.forget, "episodes": tracking.episodes,
        "models": [{**m.axes(), "counts": m.counts.tolist(), "seen": m.seen.tolist()} for m in tracking.models],
    }, indent=1) + "\n"


def read_tracking(path: str | Path, descriptions: "Descriptions", task: str, expected: Sequence[ModelShape],
                  bins: Sequence[Bins]) -> Tracking:
    """The state file at ``path``, checked to be of ``task`` in ``descriptions``, its models of the shapes
    ``expected`` and binned by ``bins``.

    Examples
    --------
    >>> import tempfile
    >>> from sensorplan.descriptions import load_library
    >>> from sensorplan.learning.online import start
    >>> d = load_library("factory")
    >>> t = start(d, "inspect_machine", {})
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = Path(folder) / "state.json"
    ...     _ = path.write_text(tracking_text(t))
    ...     back = read_tracking(path, d, "inspect_machine", [m.shape for m in t.models], ())
    >>> back.episodes, np.array_equal(back.models[1].counts, t.models[1].counts)
    (0, True)
    """
    path = Path(path)
    text = _read(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LearnError(f"{path}:{exc.lineno}:{exc.colno}: not a learning state file ({exc.msg})") from None
    except RecursionError:
        raise LearnError(f"{path}:1:1: not a learning state file (nested too deeply)") from None
    where = f"{path}:1:1"
    if not isinstance(data, dict) or data.get("kind") != KIND:
        raise LearnError(f"{where}: not a learning state file (it has no \"kind\": \"{KIND}\")")
    if data.get("version") != VERSION:
        raise LearnError(f"{where}: a learning state file of version {data.get('version')!r}; this sensorplan "
                         f"reads version {VERSION}")
    unknown = sorted(set(data) - {"kind", "version", "task", "files", "prior_strength", "forget", "episodes",
                                  "models"})
    if unknown:
        raise LearnError(f"{where}: unknown field {unknown[0]!r}")
    if data.get("task") != task:
        raise LearnError(f"{where}: the learning state of task {data.get('task')!r}, not {task}")
    if data.get("files") != descriptions.digest:
        raise LearnError(f"{where}: the learning state of other description files (digest "
                         f"{str(data.get('files'))[:12]}, the files' {descriptions.digest[:12]}); give the files it "
                         "was learned with, or another --learn-state")
    strength = _number(where, data, "prior_strength")
    if not strength > 0:
        raise LearnError(f"{where}: prior_strength {strength:g} is not > 0")
    forget = _number(where, data, "forget")
    try:
        check_forget(forget)
    except LearnError:
        raise LearnError(f"{where}: forget {forget:g} is not in (0, 1]") from None
    episodes = data.get("episodes")
    if not isinstance(episodes, int) or isinstance(episodes, bool) or not 0 <= episodes < 1 << 53:
        raise LearnError(f"{where}: episodes is not a count")
    models = data.get("models")
    if not isinstance(models, list):
        raise LearnError(f"{where}: models is not a list")
    named = [m.get("model") if isinstance(m, dict) else None for m in models]
    wanted = [s.model for s in expected]
    if named != wanted:
        raise LearnError(f"{where}: the learning state holds the models {named!r}; these files' task {task} has "
                         f"{wanted!r}")
    out = []
    for k, (entry, shape) in enumerate(zip(models, expected)):
        out.append(_tracked(f"{where}: models[{k}] ({shape.model})", entry, shape, tuple(bins)))
    return Tracking(task, descriptions.digest, strength, forget, episodes, tuple(out))


def _read(path: Path) -> str:
    with open_regular(path, "a learning state file that --learn-state wrote") as f:
        data = f.read(SIZE_LIMIT + 1)
    if len(data) > SIZE_LIMIT:
        raise LearnError(f"{path}: larger than {SIZE_LIMIT >> 20} MB; not a learning state file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise LearnError(f"{path}:1:1: not UTF-8 text; not a learning state file") from None


def _number(where: str, data: dict, name: str) -> float:
    value = data.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LearnError(f"{where}: {name} is not a finite number")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise LearnError(f"{where}: {name} is not a finite number")
    return number


def _tracked(where: str, entry: Any, shape: ModelShape, bins: tuple[Bins, ...]) -> Tracked:
    if not isinstance(entry, dict):
        raise LearnError(f"{where}: not an object")
    unknown = sorted(set(entry) - {"model", "reports", "variables", "states", "bins", "counts", "seen"})
    if unknown:
        raise LearnError(f"{where}: unknown field {unknown[0]!r}")
    axes = (entry.get("reports"), entry.get("variables"), entry.get("states"))
    if axes != (list(shape.reports), list(shape.variables), [list(s) for s in shape.states]):
        raise LearnError(f"{where}: its reports, variables or states are not the model's in these files")
    given = entry.get("bins")
    if given != [b.to_json() for b in bins]:
        shown = ", ".join(f"{b.get('variable')}={','.join(map(str, b.get('edges', [])))}" for b in given
                          if isinstance(b, dict)) if isinstance(given, list) else "?"
        raise LearnError(f"{where}: learned with --bins {shown or 'none'}; give the same --bins")
    cells = (len(shape.reports), *(len(s) for s in shape.states), *(b.count for b in bins))
    counts = _array(where, entry.get("counts"), cells, "counts")
    seen = _array(where, entry.get("seen"), cells[1:], "seen")
    if np.any(counts.sum(axis=0) <= 0):
        raise LearnError(f"{where}: a cell's counts are all 0")
    return Tracked(shape, bins, counts, seen)


def _array(where: str, value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    flat: list[float] = []

    def walk(item: Any, depth: int) -> None:
        if depth == len(shape):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise LearnError(f"{where}: {name} holds {type(item).__name__} where a number belongs")
            try:
                flat.append(float(item))
            except OverflowError:
                raise LearnError(f"{where}: {name} holds a number too large for a float") from None
            return
        if not isinstance(item, list) or len(item) != shape[depth]:
            raise LearnError(f"{where}: {name} is not an array of the shape {shape}")
        for part in item:
            walk(part, depth + 1)

    walk(value, 0)
    array = np.array(flat, dtype=float).reshape(shape)
    if not np.all(np.isfinite(array)) or np.any(array < 0):
        raise LearnError(f"{where}: {name} holds a number that is not finite and >= 0")
    return array
