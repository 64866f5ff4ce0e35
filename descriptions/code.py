"""The Python in description files: preambles and functions sections (sec. 6.4).

Where the paper compiles C into the planner, we run Python -- but only for trusted
files: those of the shipped library and those the user passes with ``--trust``.
A file with code that is not trusted is refused before any of its code runs.
The functions a trusted file defines become callable from its expressions.
"""

from __future__ import annotations

import textwrap
import types
from collections.abc import Callable
from importlib.resources import as_file, files
from pathlib import Path

from .errors import DescriptionError, Problem
from .model import CodeSection, DescriptionFile, Location
from .source import Source


def library_root() -> Path:
    """The folder of the shipped description library."""
    with as_file(files("sensorplan.descriptions").joinpath("library")) as path:
        return Path(path).resolve()


def library_identities() -> frozenset[tuple[int, int]]:
    """(device, inode) of every file of the shipped library."""
    out = set()
    for path in library_root().glob("*/*.desc"):
        try:
            info = path.stat()
        except OSError:
            continue
        out.add((info.st_dev, info.st_ino))
    return frozenset(out)


def is_library_source(source: Source) -> bool:
    """True when the file that was opened and read is one of the shipped library's.

    Decided on what was opened (its device and inode, from ``fstat``), never by
    looking the user's path up again: a symlink swapped after the read cannot make
    another file trusted.
    """
    return source.identity in library_identities()


def refuse_untrusted(file: DescriptionFile) -> None:
    """Raise if ``file`` has code; called for files that are not trusted."""
    problems = [
        Problem(section.where, f"this file has Python code in its "
                f"{'preamble (%{ ... %})' if section is file.preamble else 'functions section (after the last %%)'}"
                "; code runs only for trusted files: pass --trust if you trust it, or remove the code")
        for section in file.code
    ]
    if problems:
        raise DescriptionError(problems)


def run_code(file: DescriptionFile) -> dict[str, Callable[..., object]]:
    """Run a trusted file's preamble then functions section; return the functions defined.

    Only plain functions defined by the file itself are returned (not imported
    modules or names starting with '_').
    """
    namespace: dict[str, object] = {"__name__": f"sensorplan_description_{Path(file.path).stem}",
                                    "__file__": str(Path(file.path).resolve())}
    for section in file.code:
        _run(section, namespace)
    return {
        name: value for name, value in namespace.items()
        if isinstance(value, types.FunctionType) and not name.startswith("_")
        and value.__module__ == namespace["__name__"]
    }


def _run(section: CodeSection, namespace: dict[str, object]) -> None:
    # Pad with blank lines so that Python's line numbers are the file's.
    text = "\n" * (section.where.line - 1) + textwrap.dedent(section.text)
    try:
        code = compile(text, section.where.file, "exec")
    except SyntaxError as exc:
        raise DescriptionError.at(Location(section.where.file, exc.lineno or section.where.line, exc.offset or 1),
                                  f"Python syntax error in the code section: {exc.msg}") from None
    try:
        exec(code, namespace)  # noqa: S102 - trusted files only
    except Exception as exc:  # noqa: BLE001 - reported at the file's place
        raise DescriptionError.at(section.where,
                                  f"running the code section failed: {type(exc).__name__}: {exc}") from None
