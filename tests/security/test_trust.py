"""Untrusted code never runs: trust is decided on what was opened, and declarations cannot shadow built-ins."""

import os
import threading
from pathlib import Path

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions import code
from sensorplan.descriptions.code import library_root
from sensorplan.descriptions.loader import library_files
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load
from sensorplan.descriptions.source import read_source

LIBRARY_SENSORS = library_root() / "door" / "sensors.desc"
DOOR = [str(p) for p in library_files("door")]


def _evil(tmp_path: Path) -> tuple[Path, Path]:
    canary = tmp_path / "canary"
    evil = tmp_path / "evil.desc"
    evil.write_text('%%\nsensor "a" { 1 "stime" }\n%%\n'
                    f'import pathlib\npathlib.Path({str(canary)!r}).write_text("ran")\n')
    return evil, canary


def test_a_symlink_swapped_after_the_read_does_not_make_the_file_read_trusted(tmp_path, monkeypatch):
    evil, canary = _evil(tmp_path)
    link = tmp_path / "link.desc"
    link.symlink_to(evil)

    def read_then_swap(path):
        source = read_source(path)
        Path(path).unlink()
        Path(path).symlink_to(LIBRARY_SENSORS)  # the name now points into the library
        return source

    monkeypatch.setattr("sensorplan.descriptions.loader.read_source", read_then_swap)
    with pytest.raises(DescriptionError, match="code runs only for trusted files"):
        load([link])
    assert not canary.exists()


def test_a_racing_symlink_never_runs_untrusted_code(tmp_path):
    evil, canary = _evil(tmp_path)
    link = tmp_path / "link.desc"
    link.symlink_to(LIBRARY_SENSORS)
    stop = threading.Event()

    def flip():
        targets = (evil, LIBRARY_SENSORS)
        k = 0
        while not stop.is_set():
            tmp = tmp_path / f"next{k % 2}.desc"
            if tmp.is_symlink():
                tmp.unlink()
            tmp.symlink_to(targets[k % 2])
            os.replace(tmp, link)
            k += 1

    flipper = threading.Thread(target=flip)
    flipper.start()
    try:
        for _ in range(300):
            try:
                load([link])
            except DescriptionError:
                pass
    finally:
        stop.set()
        flipper.join()
    assert not canary.exists()


def test_a_link_to_the_library_is_trusted_because_the_library_file_is_what_is_opened(tmp_path):
    link = tmp_path / "sensors.desc"
    link.symlink_to(LIBRARY_SENSORS)
    assert load([link]).sensors["sonars"].tokens == 1


def test_trust_is_the_identity_of_the_opened_file(tmp_path):
    copy = tmp_path / "sensors.desc"
    copy.write_bytes(LIBRARY_SENSORS.read_bytes())
    assert code.is_library_source(read_source(LIBRARY_SENSORS))
    assert not code.is_library_source(read_source(copy))


@pytest.mark.parametrize("name", ["piecewise", "prob", "pi", "inf", "sqrt"])
def test_a_declaration_shadowing_a_built_in_name_is_refused_at_its_own_line(tmp_path, capsys, name):
    bad = tmp_path / "bad.desc"
    bad.write_text(f"%r ok {name}\n%%\nsensor \"x\" {{ 1 \"stime\" }}\n")
    assert main(["check", *DOOR, str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [f"{bad}:1:7: %r declares '{name}', a function or constant of the expression "
                                "language; choose another name"]


@pytest.mark.parametrize("name", ["True", "lambda", "_secret"])
def test_keywords_and_private_names_cannot_be_declared(tmp_path, name):
    bad = tmp_path / "bad.desc"
    bad.write_text(f"%ws {name}\n%%\nsensor \"x\" {{ 1 \"stime\" }}\n")
    with pytest.raises(DescriptionError) as info:
        load([bad])
    assert str(info.value).startswith(f"{bad}:1:5: %ws declares '{name}'")


def test_a_declared_name_may_not_hide_a_trusted_files_function(tmp_path):
    f = tmp_path / "f.desc"
    f.write_text('%r helper\n%%\nsensor "x" { 1 "helper()" }\n%%\ndef helper():\n    return 1.0\n')
    with pytest.raises(DescriptionError, match=r"f.desc:1:4: 'helper' is declared here and is also a function"):
        load([f], trust=True)
