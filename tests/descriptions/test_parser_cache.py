"""The description parser's tables kept on disk: read back they parse as a freshly built parser does, and a
cache that is garbage, huge, of another shape or cannot be written is no cache, never an error."""

import json
import os
import stat
from importlib.resources import files

import pytest
from lark import Lark

from sensorplan.descriptions import parser_cache
from sensorplan.descriptions.loader import library_files

GRAMMAR = files("sensorplan.descriptions").joinpath("grammar.lark").read_text(encoding="utf-8")
OPTIONS = {"parser": "lalr", "lexer": "contextual", "maybe_placeholders": False}
TEXTS = [p.read_text(encoding="utf-8") for name in ("door", "lottery", "night_door", "factory")
         for p in library_files(name)]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    return tmp_path / "sensorplan"


def test_tables_read_back_parse_every_library_file_as_a_built_parser_does(cache):
    built = Lark(GRAMMAR, **OPTIONS)
    first = parser_cache.cached_parser(GRAMMAR, **OPTIONS)  # builds and writes
    (path,) = cache.glob("parser-*.json")
    json.loads(path.read_text())  # plain JSON, never a pickle
    again = parser_cache.cached_parser(GRAMMAR, **OPTIONS)  # reads
    assert again is not first
    for text in TEXTS:
        assert again.parse(text) == first.parse(text) == built.parse(text)
    assert error_of(again, '%% sensor "arm" { two "x" }') == error_of(built, '%% sensor "arm" { two "x" }')


def error_of(parser, text):
    try:
        parser.parse(text)
    except Exception as exc:  # noqa: BLE001 - the message is what is compared
        return f"{type(exc).__name__}: {exc}"
    raise AssertionError("parsed")


def test_the_cache_is_private_to_its_user(cache):
    parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    (path,) = cache.glob("parser-*.json")
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    assert stat.S_IMODE(path.stat().st_mode) & 0o077 == 0


def test_another_grammar_or_lark_version_gets_tables_of_its_own(cache, monkeypatch):
    parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    parser_cache.cached_parser('start: "a"+', parser="lalr")
    monkeypatch.setattr(parser_cache.lark, "__version__", "0.0.0")
    parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    assert len(list(cache.glob("parser-*.json"))) == 3


@pytest.mark.parametrize("content", [
    b"", b"not json at all", b"[1, 2, 3]", b'{"data": {}, "memo": {}}', b"\xff\xfe\x00garbage",
    b'{"data": ' * 50_000, json.dumps({"\u0000tuple": [1, 2]}).encode(),
])
def test_a_cache_that_is_garbage_is_rebuilt_over(cache, content):
    parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    (path,) = cache.glob("parser-*.json")
    path.write_bytes(content)
    parser = parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    assert parser.parse(TEXTS[0]) == Lark(GRAMMAR, **OPTIONS).parse(TEXTS[0])
    assert parser_cache._read(path) is not None  # written afresh


def test_a_huge_cache_file_is_not_read(cache, monkeypatch):
    parser_cache.cached_parser(GRAMMAR, **OPTIONS)
    (path,) = cache.glob("parser-*.json")
    monkeypatch.setattr(parser_cache, "MAX_BYTES", path.stat().st_size - 1)
    assert parser_cache._read(path) is None
    assert parser_cache.cached_parser(GRAMMAR, **OPTIONS).parse(TEXTS[0])


def test_a_cache_folder_that_cannot_be_made_is_skipped(monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", os.devnull)  # a folder cannot be made under a device
    assert parser_cache.cached_parser(GRAMMAR, **OPTIONS).parse(TEXTS[0])


def test_a_cache_path_that_is_a_file_is_skipped(cache):
    cache.parent.mkdir(exist_ok=True)
    cache.write_text("a file where the folder would be")
    assert parser_cache.cached_parser(GRAMMAR, **OPTIONS).parse(TEXTS[0])
    assert cache.read_text() == "a file where the folder would be"
