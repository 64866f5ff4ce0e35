"""Ctrl-C and SIGTERM at any moment of a command, from its first instructions to its last write: exit 130 or
143 with `interrupted`, never a traceback, no temporary file left, an existing output as it was, and no process
of the command's group left behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: 20 moments from 0.05 s (the interpreter has just started) to 10 s (well inside the calibration's pybullet
#: runs), spaced evenly on a log scale.
DELAYS = [round(0.05 * (10 / 0.05) ** (k / 19), 3) for k in range(20)]
STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _blocked() -> None:
    """In the child before it starts Python: SIGINT and SIGTERM blocked, as a careful launcher starts it."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})


#: Each moment from a launcher that blocks the signals, with each signal; each from a shell once the
#: interpreter has started, with SIGINT and SIGTERM in turn.
MOMENTS = ([(d, "blocked", s) for d in DELAYS for s in (signal.SIGINT, signal.SIGTERM)]
           + [(d, "shell", (signal.SIGTERM, signal.SIGINT)[k % 2])
              for k, d in enumerate(x for x in DELAYS if x >= 0.5)])


@pytest.mark.slow
@pytest.mark.parametrize("delay, launch, stop", MOMENTS,
                         ids=[f"{d}-{launch}-{signal.Signals(s).name}" for d, launch, s in MOMENTS])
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



def _blocked_and_pending(stop: int):
    """A child that starts Python with ``stop`` blocked and already pending: it arrives at the first unblock."""

    def setup() -> None:
        _blocked()
        os.kill(os.getpid(), stop)

    return setup


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_pending_when_the_handlers_unblock_it_ends_the_command_cleanly(stop):
    """The instant the failing study run met by chance: the signal is delivered inside the unblock itself."""
    process = subprocess.run([sys.executable, "-c", "from sensorplan.cli.console import run; run()", "--version"],
                             capture_output=True, text=True, timeout=60, preexec_fn=_blocked_and_pending(stop))
    assert process.returncode == STATUS[stop], process.stderr[-2000:]
    assert process.stderr.strip().splitlines() == ["interrupted"]


def test_an_interrupt_python_drops_in_a_callback_is_delivered_again():
    """A handler's KeyboardInterrupt raised inside a weakref callback (as in the import system's module locks)
    is dropped by Python; the console script's hook sends the signal again, so it is not lost."""
    script = ("import signal, sys, time, weakref\n"
              "from sensorplan.cli import console\n"
              "got = []\n"
              "console.RECEIVED.append(signal.SIGINT)\n"
              "signal.signal(signal.SIGINT, lambda s, f: got.append(s))\n"
              "sys.unraisablehook = console.redeliver\n"
              "class A: pass\n"
              "a = A()\n"
              "def callback(ref): raise KeyboardInterrupt\n"
              "r = weakref.ref(a, callback)\n"
              "del a\n"
              "for _ in range(100):\n"
              "    time.sleep(0.01)\n"
              "    if got: break\n"
              "print(got)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == f"[{int(signal.SIGINT)}]" and "Exception ignored" not in done.stderr, done.stderr


FACTORY = [str(p) for p in __import__("sensorplan.descriptions.loader", fromlist=["x"]).library_files("factory")]


def _live_processes_of_group(group: int, wait: float = 3.0) -> list[str]:
    """The processes of ``group`` that are still running after ``wait`` seconds: a worker that has ended but
    whose parent exited first is a zombie until init reaps it, and does not count."""
    deadline = time.monotonic() + wait
    while True:
        live = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == group and fields[0] != "Z":
                live.append(stat.parent.name)
        if not live or time.monotonic() > deadline:
            return live
        time.sleep(0.1)


@pytest.mark.slow
@pytest.mark.parametrize("delay", DELAYS)
def test_a_signal_at_any_moment_of_a_study_stops_its_cluster_and_keeps_its_rows(tmp_path, delay):
    """Ctrl-C (even delays) or SIGTERM (odd ones) to the study's whole process group, as a terminal or a job
    system sends it: while the interpreter starts, while the cluster starts (about 1-3 s), while the episodes
    run, and while the cluster stops."""
    from sensorplan.sim.study.store import ResultStore

    stop = signal.SIGINT if DELAYS.index(delay) % 2 == 0 else signal.SIGTERM
    folder = tmp_path / "s"
    process = subprocess.Popen([sys.executable, "-c", "from sensorplan.cli.console import run; run()", "study",
                                *FACTORY, "--task", "inspect_machine", "--runs", "200000", "--workers", "1",
                                "-o", str(folder)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                               preexec_fn=_blocked)
    time.sleep(delay)
    started = time.monotonic()
    os.killpg(process.pid, stop)
    _, err = process.communicate(timeout=60)
    assert time.monotonic() - started < 10
    assert process.returncode == STATUS[stop], err[-2000:]
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1] == "interrupted" and "Traceback" not in err and "Exception ignored" not in err
    assert all(line.startswith(("study [", "stopped: ", "interrupted")) for line in lines), err[-2000:]
    assert _live_processes_of_group(process.pid) == []  # the workers stopped with the client
    if folder.exists() and any(folder.glob("part-*.parquet")):  # what was written stays a valid study
        from sensorplan.descriptions.loader import load
        from sensorplan.sim.study.episodes import Files
        from sensorplan.sim.study.task_study import TaskStudy

        d = load(FACTORY)
        requests = tuple(m.default_request() for m in d.models.values())
        design = TaskStudy("inspect_machine", requests, runs=200000, seed=0)
        store = ResultStore(folder, design, Files.of(FACTORY, False).digest)
        assert len(store.keys()) == len(store.rows()) > 0


def _console_with(main_body: str, *settings: str) -> subprocess.Popen:
    """The console script around a ``main`` of ``main_body``, which calls ``ready()`` where the signal is to
    come; the console's ``settings`` (``NAME = value``) changed before it runs."""
    script = ("import sys, time\n"
              "from sensorplan.cli import console, main as cli_main\n"
              + "".join(f"console.{s}\n" for s in settings)
              + "def ready():\n"
              "    print('ready', flush=True)\n"
              "def main():\n"
              + "".join(f"    {line}\n" for line in main_body.splitlines())
              + "cli_main.main = main\n"
              "console.run()\n")
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    assert process.stdout is not None and process.stdout.readline() == "ready\n"
    return process


@pytest.fixture
def console():
    """:func:`_console_with`, each process started killed at the end if a failing test left it running."""
    started: list[subprocess.Popen] = []

    def start(main_body: str, *settings: str) -> subprocess.Popen:
        started.append(_console_with(main_body, *settings))
        return started[-1]

    yield start
    for process in started:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()


SWALLOWS_ONCE = """try:
    ready()
    time.sleep(60)
except BaseException:
    pass  # a library that catches everything
time.sleep(60)  # and carries on as if nothing had happened
return 0"""


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_a_library_swallows_is_raised_again_within_seconds(console, stop):
    process = console(SWALLOWS_ONCE)
    started = time.monotonic()
    process.send_signal(stop)
    _, err = process.communicate(timeout=30)
    assert time.monotonic() - started < 5
    assert process.returncode == STATUS[stop], err
    assert err.strip().splitlines() == ["interrupted"]


def test_the_cleanup_an_interrupt_runs_in_its_handler_is_left_to_finish(console):
    process = console("""try:
    ready()
    time.sleep(60)
except KeyboardInterrupt:
    time.sleep(3.5)  # three rechecks come and go meanwhile
    print('cleaned', file=sys.stderr, flush=True)
    raise""")
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 143, err
    assert err.strip().splitlines() == ["cleaned", "interrupted"]


def test_a_command_that_swallows_every_interrupt_still_ends_at_the_hard_limit(console):
    process = console("""while True:
    try:
        ready()
        time.sleep(60)
    except BaseException:
        pass""", "HARD_SECONDS = 2.5")
    started = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130, err
    assert 2.5 <= time.monotonic() - started < 6
    assert err.strip().splitlines() == ["interrupted"]


def test_a_lost_interrupt_goes_once_to_a_handler_that_holds_signals_back(console):
    """While a cluster starts, signals are held back and acted on as it ends; a lost one joins them."""
    process = console("""import signal
from sensorplan.sim.study.cluster import _interrupts_deferred
try:
    ready()
    time.sleep(60)
except BaseException:
    pass
with _interrupts_deferred():
    time.sleep(3.5)
    print('started whole', file=sys.stderr, flush=True)
time.sleep(60)
return 0""")
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 143, err
    assert err.strip().splitlines() == ["started whole", "interrupted"]


#: The console script with a finder that runs ``body`` when ``sensorplan.cli.main`` is first imported.
_LOADING = """import os, signal, sys
class Finder:
    def find_spec(self, name, path, target=None):
        if name == "sensorplan.cli.main":
{body}
        return None
sys.meta_path.insert(0, Finder())
from sensorplan.cli.console import run
run()
"""

#: A class whose attribute's ``__set_name__`` takes a signal: Python raises the handler's interrupt there as
#: a RuntimeError "Error calling __set_name__" caused by it, as a dataclass's field does.
_SIGNAL_IN_SET_NAME = """            class Field:
                def __set_name__(self, owner, name):
                    os.kill(os.getpid(), signal.{stop})
                    for _ in range(10 ** 7):
                        pass
            class Holder:
                times = Field()"""


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_python_wraps_in_another_error_while_the_commands_load_ends_interrupted(stop):
    script = _LOADING.format(body=_SIGNAL_IN_SET_NAME.format(stop=signal.Signals(stop).name))
    done = subprocess.run([sys.executable, "-c", script, "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == STATUS[stop], done.stderr[-2000:]
    assert done.stderr.strip().splitlines() == ["interrupted"]


def test_an_error_while_the_commands_load_is_an_internal_error_without_a_traceback():
    script = _LOADING.format(body="            raise ValueError('a broken installation')")
    done = subprocess.run([sys.executable, "-c", script, "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, done.stderr[-2000:]
    assert done.stderr.strip().splitlines() == [
        "sensorplan: internal error while loading: ValueError: a broken installation"]
