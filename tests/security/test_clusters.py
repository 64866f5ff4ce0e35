"""Every wait for a cluster has a deadline, only tcp:// and tls:// are spoken, and a peer's garbage is a
clear usage error, never a gigantic allocation or a hang."""

import shutil
import socket
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from sensorplan.descriptions.loader import library_files
from sensorplan.sim.study.deadlines import ClusterTimeout, Deadlines, Waited
from sensorplan.sim.study.scheduler import (MAX_HANDSHAKE_BYTES, BadAddress, NotAScheduler, SchedulerAddress,
                                            check_scheduler, parse_address)
from support.cli import run_cli

TASK = [*(str(p) for p in library_files("factory")), "--task", "inspect_machine", "--runs", "2"]
QUICK = Deadlines(connect=1.0, join=1.0, batch=1.0)


class Peer:
    """A loopback listener that answers every connection with ``reply`` (None: says nothing) and keeps it."""

    def __init__(self, reply: bytes | None, close: bool = False) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.reply, self.close, self.kept = reply, close, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            if self.reply:
                conn.sendall(self.reply)
            if self.close:
                conn.close()
            else:
                self.kept.append(conn)

    def stop(self) -> None:
        self.server.close()
        for c in self.kept:
            c.close()


HEADER = (2 ** 40).to_bytes(8, "little")
PEERS = {
    "silent": (None, ClusterTimeout, "no handshake within 1 s"),
    "garbage": (b"\xff" * 64, NotAScheduler, "claims"),
    "http": (b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello", NotAScheduler, "claims"),
    "a fake frame header": (HEADER, NotAScheduler, f"claims {2 ** 40} bytes"),
    "a header and silence": ((64).to_bytes(8, "little"), ClusterTimeout, "no handshake"),
    "frames of the wrong count": ((24).to_bytes(8, "little") + (10 ** 6).to_bytes(8, "little") + b"x" * 16,
                                  NotAScheduler, "frames"),
    "not msgpack": ((25).to_bytes(8, "little") + (1).to_bytes(8, "little") + (9).to_bytes(8, "little") + b"\xc1" * 9,
                    NotAScheduler, "not a Dask handshake"),
}


@pytest.fixture
def peer(request):
    reply, close = request.param if isinstance(request.param, tuple) else (request.param, False)
    p = Peer(reply, close)
    yield p
    p.stop()


@pytest.mark.parametrize("kind", PEERS)
def test_a_peer_that_is_no_scheduler_is_refused_within_the_deadline(kind):
    reply, error, message = PEERS[kind]
    p = Peer(reply)
    try:
        started = time.monotonic()
        with pytest.raises(error, match=message):
            check_scheduler(SchedulerAddress("tcp", "127.0.0.1", p.port), QUICK)
        assert time.monotonic() - started < 3
    finally:
        p.stop()


def test_a_peer_that_hangs_up_at_once_is_refused():
    p = Peer(None, close=True)
    try:
        with pytest.raises(NotAScheduler, match="closed the connection before its handshake"):
            check_scheduler(SchedulerAddress("tcp", "127.0.0.1", p.port), QUICK)
    finally:
        p.stop()


def test_the_handshake_bound_is_far_above_a_real_handshake_and_far_below_harm():
    assert 1024 <= MAX_HANDSHAKE_BYTES <= 1 << 20


@pytest.mark.parametrize("kind", PEERS)
def test_study_at_a_peer_that_is_no_scheduler_exits_2_naming_it(capsys, tmp_path, kind):
    reply, _, message = PEERS[kind]
    p = Peer(reply)
    try:
        started = time.monotonic()
        code, _, err = run_cli(capsys, "study", *TASK, "--scheduler", f"tcp://127.0.0.1:{p.port}",
                               "--connect-timeout", "1", "-o", str(tmp_path / "s"))
        assert code == 2 and f"--scheduler tcp://127.0.0.1:{p.port}: " in err and message in err
        assert "MemoryError" not in err and time.monotonic() - started < 20
    finally:
        p.stop()


@pytest.mark.parametrize("address, message", [
    ("foo://127.0.0.1:8786", "foo:// is not a scheme"),
    ("inproc://127.0.0.1/1", "inproc:// is not a scheme"),
    ("ws://127.0.0.1:8786", "ws:// is not a scheme"),
    ("ucx://127.0.0.1:8786", "ucx:// is not a scheme"),
    ("tcp://127.0.0.1:99999", "port 99999 is out of range"),
    ("tcp://127.0.0.1:0", "port 0 is out of range"),
    ("tcp://:8786", "expected an address"),
    ("tcp://a b:8786", "expected an address"),
    ("tcp://127.0.0.1:8786/path", "expected an address"),
    ("localhost", "expected an address"),
    ("127.0.0.1:8786", "expected an address"),
    ("tcp://127.0.0.1", "expected an address"),
    ("", "expected an address"),
    ("tcp://" + "a" * 400 + ":1", "expected an address"),
])
def test_an_address_a_study_does_not_speak_is_refused(address, message):
    with pytest.raises(BadAddress, match=message):
        parse_address(address)


@pytest.mark.parametrize("address, parsed", [
    ("tcp://10.0.0.5:8786", ("tcp", "10.0.0.5", 8786)), ("tcp://localhost:1", ("tcp", "localhost", 1)),
    ("TLS://h.example:1", ("tls", "h.example", 1)), ("tcp://[::1]:9000", ("tcp", "::1", 9000))])
def test_tcp_and_tls_addresses_are_read(address, parsed):
    assert parse_address(address) == SchedulerAddress(*parsed)


@pytest.mark.parametrize("argv, message", [
    (["--scheduler", "foo://127.0.0.1:8786"], "--scheduler 'foo://127.0.0.1:8786': foo:// is not a scheme"),
    (["--scheduler", "tls://127.0.0.1:8786"], "a tls:// scheduler needs --tls-ca, --tls-cert, --tls-key"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca", "/no/such", "--tls-cert", "/no/such", "--tls-key", "/x"],
     "--tls-ca /no/such: no such file"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--tls-ca", "ca.pem"], "--tls-ca: the TLS files are for a tls://"),
    (["--workers", "1", "--tls-key", "k.pem"], "--tls-key: the TLS files are for a tls:// --scheduler"),
    (["--connect-timeout", "0"], "--connect-timeout: '0': give more than 0"),
    (["--join-timeout", "nan"], "--join-timeout: 'nan': give more than 0"),
    (["--batch-timeout", "soon"], "--batch-timeout: 'soon' is not a number of seconds"),
    (["--batch-timeout", "1e9"], "--batch-timeout: '1e9': give more than 0 and at most 86400"),
])
def test_bad_cluster_flags_are_usage_errors_naming_the_flag(capsys, tmp_path, argv, message):
    code, _, err = run_cli(capsys, "study", *TASK, *argv, "-o", str(tmp_path / "s"))
    assert code == 2 and message in err
    assert not (tmp_path / "s").exists()


def _scheduler_process(*extra):
    """A Dask scheduler with no workers, in a process of its own; its process and address."""
    code = textwrap.dedent("""
        import asyncio, sys
        from distributed import Scheduler
        async def main():
            kwargs = eval(sys.argv[1])
            async with Scheduler(port=0, dashboard_address=None, **kwargs) as s:
                print(s.address, flush=True)
                await asyncio.sleep(120)
        asyncio.run(main())
        """)
    proc = subprocess.Popen([sys.executable, "-c", code, *extra], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            text=True)
    return proc, proc.stdout.readline().strip()


def test_a_scheduler_with_no_workers_is_waited_for_within_the_join_deadline(capsys, tmp_path):
    proc, address = _scheduler_process("{}")
    try:
        started = time.monotonic()
        code, _, err = run_cli(capsys, "study", *TASK, "--scheduler", address, "--join-timeout", "1",
                               "-o", str(tmp_path / "s"))
        assert code == 2 and f"--scheduler {address}: no worker joined within 1 s" in err
        assert f"dask worker {address}" in err and time.monotonic() - started < 30
    finally:
        proc.kill()
        proc.wait()


SLOW_WORLD = """
import time
from sensorplan.sim.task_world import TaskWorld

def slow(setup):
    time.sleep(4)
    return TaskWorld.open(setup)

WORLDS = {"slow": slow}
"""


def test_a_batch_that_does_not_come_back_in_time_exits_2_keeping_what_came(capsys, tmp_path):
    plugin = tmp_path / "slow.py"
    plugin.write_text(SLOW_WORLD)
    code, _, err = run_cli(capsys, "study", *TASK, "--plugin", str(plugin), "--world", "slow", "--workers", "1",
                           "--batch-timeout", "1", "-o", str(tmp_path / "s"))
    assert code == 2 and "the local cluster: no batch of episodes came back within 1 s" in err
    assert "--batch-timeout sets the wait" in err


def _certificates(folder):
    """A certificate authority and a certificate it signed, made with the openssl command."""
    def ssl(*argv):
        subprocess.run(["openssl", *argv], cwd=folder, check=True, capture_output=True)

    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=test-ca")
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "key.pem", "-out", "req.csr", "-subj", "/CN=node")
    ssl("x509", "-req", "-in", "req.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
        "cert.pem", "-days", "2")
    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "other.key", "-out", "other.pem", "-days", "2",
        "-subj", "/CN=other-ca")
    return {name: str(folder / name) for name in ("ca.pem", "cert.pem", "key.pem", "other.pem")}


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command to make certificates")
def test_a_tls_scheduler_is_reached_with_the_certificate_flags_and_refused_with_another_authority(capsys, tmp_path):
    files = _certificates(tmp_path)
    security = (f"{{'security': __import__('distributed').security.Security(tls_ca_file={files['ca.pem']!r}, "
                f"tls_scheduler_cert={files['cert.pem']!r}, tls_scheduler_key={files['key.pem']!r}, "
                "require_encryption=True), 'protocol': 'tls'}")
    proc, address = _scheduler_process(security)
    try:
        assert address.startswith("tls://")
        tls = ["--tls-cert", files["cert.pem"], "--tls-key", files["key.pem"]]
        code, _, err = run_cli(capsys, "study", *TASK, "--scheduler", address, "--tls-ca", files["ca.pem"], *tls,
                               "--join-timeout", "1", "-o", str(tmp_path / "s"))
        assert code == 2 and f"--scheduler {address}: no worker joined within 1 s" in err  # the handshake passed
        code, _, err = run_cli(capsys, "study", *TASK, "--scheduler", address, "--tls-ca", files["other.pem"], *tls,
                               "-o", str(tmp_path / "t"))
        assert code == 2 and "the TLS handshake failed" in err
    finally:
        proc.kill()
        proc.wait()


def test_a_deadline_must_be_a_sensible_number_of_seconds():
    for bad in (0, -1, float("nan"), float("inf"), 1e9):
        with pytest.raises(ValueError, match="deadline must be"):
            Deadlines(connect=bad)
    assert Waited.BATCH.value == "no batch of episodes came back"
