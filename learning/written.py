"""What was learned, written as a module description file that ``sensorplan check`` accepts.

The file is the one that holds the learned models, with each learned model's
``probs { ... }`` block replaced by the learned table, and everything else (the
declarations, the other models, ``asks``, ``effects``, the code) kept as written.
An entry over bins is one expression that reads the binned state variables
(``0.81 if uncertainty <= 0.2 else (0.35)``); above it a comment gives each bin's
95 % credible interval and counts, and says where a bin had no data (the prior
kept) or a zero was smoothed.
"""

from __future__ import annotations

import itertools
import json
from typing import TYPE_CHECKING

from .learner import Learned, LearnedModel, LearnError
from .tables import entry_source

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions


def state_text(state: str) -> str:
    """A state as a description names it: an identifier, or ``VAR = STATE`` with a state that is not one quoted.

    >>> state_text("door_open"), state_text("dysp=yes"), state_text("Age=0-3_days")
    ('door_open', 'dysp = yes', 'Age = "0-3_days"')
    """
    variable, sep, own = state.partition("=")
    if not sep:
        return state if state.isidentifier() else json.dumps(state)
    return f"{variable} = {own if own.isidentifier() else json.dumps(own)}"


def _comment(model: LearnedModel, x: int, z: tuple[int, ...]) -> list[str]:
    e = model.estimate
    lines = []
    for combo in itertools.product(*(range(b.count) for b in model.bins)):
        cell = (*z, *combo)
        where = " and ".join(b.label(k) for b, k in zip(model.bins, combo))
        head = f"{where}: " if where else ""
        n, total = e.counts[(x, *cell)], e.counts.sum(axis=0)[cell]
        if e.empty[cell]:
            lines.append(f"# {head}no data: the prior kept")
            continue
        note = "; smoothed from 0 (Jeffreys)" if e.smoothed[cell] else ""
        lines.append(f"# {head}95 % [{e.low[(x, *cell)]:.4f}, {e.high[(x, *cell)]:.4f}], {n:g} of {total:g}{note}")
    return lines


def probs_block(model: LearnedModel, indent: str = "    ") -> str:
    """The learned model's ``probs { ... }`` block."""
    s = model.shape
    lines = ["probs {"]
    for z in itertools.product(*(range(len(states)) for states in s.states)):
        given = " , ".join(state_text(states[k]) for states, k in zip(s.states, z))
        for x, report in enumerate(s.reports):
            lines += [f"{indent}{line}" for line in _comment(model, x, z)]
            lines.append(f'{indent}P( {report} | {given} ) = "{entry_source(model.table, x, z)}"')
    lines.append("}")
    return f"\n{indent}".join(lines)


def _skip(text: str, at: int) -> int:
    """The position after a string or comment starting at ``at`` (or ``at`` itself if neither)."""
    if text[at] == '"':
        end = at + 1
        while end < len(text) and text[end] != '"':
            end += 2 if text[end] == "\\" else 1
        return end + 1
    if text[at] == "#":
        end = text.find("\n", at)
        return len(text) if end < 0 else end
    return at


def _block(text: str, start: int, keyword: str) -> tuple[int, int]:
    """The span of ``keyword { ... }`` at or after ``start`` within the block that begins there, braces matched
    outside strings and comments."""
    at = start
    depth = 0
    found = -1
    while at < len(text):
        skipped = _skip(text, at)
        if skipped != at:
            at = skipped
            continue
        c = text[at]
        if found < 0 and depth == 1 and text.startswith(keyword, at) and not text[at + len(keyword)].isalnum():
            found = at
            inner = at
            while text[inner] != "{":
                inner += 1
            level = 0
            while inner < len(text):
                moved = _skip(text, inner)
                if moved != inner:
                    inner = moved
                    continue
                level += {"{": 1, "}": -1}.get(text[inner], 0)
                inner += 1
                if level == 0:
                    return found, inner
        depth += {"{": 1, "}": -1}.get(c, 0)
        if depth < 0:
            break
        at += 1
    raise LearnError(f"the model's {keyword} block is not where its description says")


def module_file(descriptions: "Descriptions", learned: Learned) -> tuple[str, str]:
    """The file that holds the learned models, and its text with their tables replaced."""
    from sensorplan.descriptions.source import read_source

    files = {descriptions.models[m.shape.model].where.file for m in learned.models}
    if len(files) > 1:
        raise LearnError(f"the models learned are written in {len(files)} files ({', '.join(sorted(files))}); "
                         "learn the models of one file at a time (--model)")
    path = files.pop()
    text = read_source(path).text
    lines = text.split("\n")
    offsets = list(itertools.accumulate((len(line) + 1 for line in lines), initial=0))
    spans = []
    for model in learned.models:
        where = descriptions.models[model.shape.model].where
        start = offsets[where.line - 1] + where.column - 1 if where.line <= len(lines) else len(text)
        if not text.startswith(f'"{model.shape.model}"', start):
            raise LearnError(f"{path} changed since it was read (model {model.shape.model} is no longer at {where}); "
                             "run learn again")
        spans.append((*_block(text, start, "probs"), model))
    for begin, end, model in sorted(spans, key=lambda t: t[0], reverse=True):
        line_start = text.rfind("\n", 0, begin) + 1
        indent = text[line_start:begin] if not text[line_start:begin].strip() else "    "
        header = (f"# learned by sensorplan learn --method {learned.method.value} from {learned.runs} runs "
                  f"({model.reports} reports of {model.shape.model})\n{indent}")
        text = text[:begin] + header + probs_block(model, indent) + text[end:]
    return path, text
