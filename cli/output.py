"""Output helpers shared by the commands: aligned tables and JSON documents."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any, TextIO


def print_json(document: Any, stream: TextIO | None = None) -> None:
    """One JSON document on stdout, nothing else (the ``--json`` contract)."""
    out = stream or sys.stdout
    out.write(json.dumps(document, indent=2, allow_nan=False) + "\n")
    out.flush()


def format_table(header: Sequence[str], rows: Sequence[Sequence[object]], right: Sequence[int] = ()) -> str:
    """A plain text table with a rule under the header; ``right`` lists right-aligned columns."""
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]

    def line(row: Sequence[str]) -> str:
        parts = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths))]
        return "  ".join(parts).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(cells[0]), rule, *(line(r) for r in cells[1:])]) + "\n"
