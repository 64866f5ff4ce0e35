"""Mutated description files: nothing but DescriptionError ever escapes the loader."""

import re
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.descriptions.loader import library_files
from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load

SETS = {kind: library_files(kind) for kind in ("lottery", "door")}
TOKEN = re.compile(r'"[^"\n]*"|%\{|%\}|%%|%[a-z]+|[A-Za-z_][A-Za-z0-9_]*|\d+\.?\d*|\S|\s+')


@st.composite
def mutations(draw):
    kind = draw(st.sampled_from(sorted(SETS)))
    files = {p.name: p.read_text() for p in SETS[kind]}
    target = draw(st.sampled_from(sorted(files)))
    tokens = TOKEN.findall(files[target])
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "replace", "bytes"]))
        i = draw(st.integers(0, len(tokens) - 1))
        if op == "delete":
            del tokens[i]
        elif op == "duplicate":
            tokens.insert(i, tokens[i])
        elif op == "swap":
            j = draw(st.integers(0, len(tokens) - 1))
            tokens[i], tokens[j] = tokens[j], tokens[i]
        elif op == "replace":
            tokens[i] = draw(st.sampled_from(tokens))
        else:
            tokens.insert(i, draw(st.binary(min_size=1, max_size=6)).decode("latin-1"))
        if not tokens:
            tokens = [""]
    files[target] = "".join(tokens)
    return kind, files


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutations(), st.booleans())
def test_only_description_errors_escape_from_mutated_files(case, latin1):
    kind, files = case
    with tempfile.TemporaryDirectory() as folder:
        paths = []
        for name, text in files.items():
            path = Path(folder) / name
            path.write_bytes(text.encode("latin-1" if latin1 else "utf-8", errors="replace"))
            paths.append(path)
        try:
            d = load(paths, trust=(kind == "door"))
            for task in d.tasks:
                compile_task(d, task, State({"uncertainty": 0.2}))
        except DescriptionError as exc:
            assert all(str(p) for p in exc.problems)
