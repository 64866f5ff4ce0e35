"""The description grammar's LALR parser, kept on disk between processes as plain JSON.

Building the parser from ``grammar.lark`` (lark's grammar analysis and LALR
tables) takes most of a short command's start-up; reading the tables back takes a
tenth of that.  The tables are written once per grammar and lark version to the
user's cache folder (``$XDG_CACHE_HOME/sensorplan``, else ``~/.cache/sensorplan``,
made private to the user), as JSON, never as a pickle: a file there that was
altered can at worst fail to load, and then the parser is built as if there were
none.  Nothing here is needed for correctness: any failure to read or write the
cache builds the parser in memory.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import lark
from lark import Lark

#: A cached file larger than this is not read (the door grammar's tables are about 80 kB).
MAX_BYTES = 2_000_000
#: Markers of what JSON cannot hold: a dict with keys other than strings, and a tuple.
_DICT, _TUPLE = "\0dict", "\0tuple"


def cache_folder() -> Path:
    """The user's cache folder for sensorplan."""
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "sensorplan"


def cached_parser(grammar: str, **options: Any) -> Lark:
    """``Lark(grammar, **options)`` (an LALR parser), its tables read from the cache when they are there and
    written to it when they are not.

    Examples
    --------
    >>> p = cached_parser('start: "a"+', parser="lalr")
    >>> p.parse("aaa").data == "start"
    True
    """
    path = cache_folder() / f"parser-{_key(grammar, options)}.json"
    loaded = _read(path)
    if loaded is not None:
        return loaded
    parser = Lark(grammar, **options)
    _write(path, parser)
    return parser


def _key(grammar: str, options: dict[str, Any]) -> str:
    text = json.dumps([grammar, sorted((k, repr(v)) for k, v in options.items()), lark.__version__])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _read(path: Path) -> Lark | None:
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES + 1)
        if len(raw) > MAX_BYTES:
            return None
        doc = json.loads(raw, object_hook=_decode)
        return Lark._load_from_dict(doc["data"], doc["memo"])
    except Exception:  # noqa: BLE001 - a cache that cannot be read is no cache: the parser is built instead
        return None


def _write(path: Path, parser: Lark) -> None:
    try:
        data, memo = parser.memo_serialize([lark.lexer.TerminalDef, lark.grammar.Rule])
        text = json.dumps(_encode({"data": data, "memo": memo}))
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".parser-", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(temporary, path)  # whole or not at all, whoever writes it at the same time
        except BaseException:
            os.unlink(temporary)
            raise
    except Exception:  # noqa: BLE001 - a cache that cannot be written (read-only home, full disk) is skipped
        pass


def _encode(value: Any) -> Any:
    """Lark's serialised tables as JSON can hold them: dicts keyed by other than strings, and tuples, marked."""
    if isinstance(value, dict):
        if all(type(k) is str for k in value) and _DICT not in value and _TUPLE not in value:
            return {k: _encode(v) for k, v in value.items()}
        return {_DICT: [[_encode(k), _encode(v)] for k, v in value.items()]}
    if isinstance(value, tuple):
        return {_TUPLE: [_encode(v) for v in value]}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if value is None or type(value) in (str, int, float, bool):
        return value
    raise TypeError(f"cannot keep a {type(value).__name__} in the parser cache")


def _decode(value: dict[str, Any]) -> Any:
    if len(value) == 1 and _DICT in value:
        return {(tuple(k) if isinstance(k, list) else k): v for k, v in value[_DICT]}
    if len(value) == 1 and _TUPLE in value:
        return tuple(value[_TUPLE])
    return value
