"""The command line as the tests run it: in process, with what it printed, and never a traceback."""

from sensorplan.cli.main import main


def run_cli(capsys, *argv):
    """``sensorplan ARGV...`` in this process: its exit status, stdout and stderr (neither with a traceback)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    return code, out, err


def script(tmp_path, text, name="plug.py"):
    """A ``--plugin`` script of ``text`` in ``tmp_path``; its path as a string."""
    path = tmp_path / name
    path.write_text(text)
    return str(path)
