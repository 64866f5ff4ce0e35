"""Ctrl-C and SIGTERM at any moment of a command, from its first instructions to its last write: exit 130 or
143 with `interrupted`, never a traceback, no temporary file left, an existing output as it was, and no process
of the command's group left behind."""

import os
import signal
import subprocess
import sys
import time

import pytest

#: 20 moments from 0.05 s (the interpreter has just started) to 10 s (well inside the calibration's pybullet
#: runs), spaced evenly on a log scale.
DELAYS = [round(0.05 * (10 / 0.05) ** (k / 19), 3) for k in range(20)]
STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _blocked() -> None:
    """In the child before it starts Python: SIGINT and SIGTERM blocked, as a careful launcher starts it."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay, launch", [(d, "blocked") for d in DELAYS] + [(d, "shell") for d in DELAYS if d >= 0.5])
def test_a_signal_at_any_moment_ends_the_command_cleanly(tmp_path, stop, delay, launch):
    """From a launcher that blocks the signals while the interpreter starts, at every moment; from a shell,
    once the interpreter has started (before that, some 30 ms on a quiet machine, the signal is its own)."""
    target = tmp_path / "calibrated.desc"
    target.write_text("what was here before\n")
    # The console script in its own process group, as a shell's job is.
    process = subprocess.Popen([sys.executable, "-c", "from sensorplan.cli.console import run; run()", "calibrate",
                                "beta_est", "--runs", "1000", "-o", str(target)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                               preexec_fn=_blocked if launch == "blocked" else None)
    time.sleep(delay)
    os.killpg(process.pid, stop)
    _, err = process.communicate(timeout=60)
    assert process.returncode == STATUS[stop], err[-2000:]
    assert err.strip().splitlines()[-1] == "interrupted" and "Traceback" not in err
    assert target.read_text() == "what was here before\n"
    assert [p.name for p in tmp_path.iterdir()] == ["calibrated.desc"]  # no temporary file left beside it
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):
        os.killpg(process.pid, 0)  # nothing of the command's process group is left

