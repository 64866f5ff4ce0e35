"""An existing Dask scheduler: its address, its TLS files, and its first words checked before Dask trusts them.

Dask's client sizes its read buffer from the first eight bytes a peer sends, and
waits for a handshake without a deadline, so a port that answers garbage costs a
gigantic allocation and one that says nothing hangs the client.  So the study
speaks first itself: it connects, reads the scheduler's handshake within the
connect deadline, never more than :data:`MAX_HANDSHAKE_BYTES`, and checks that it
is the one a Dask comm sends, before it hands the address to Dask.

Examples
--------
>>> parse_address("tcp://10.0.0.5:8786")
SchedulerAddress(scheme='tcp', host='10.0.0.5', port=8786)
>>> parse_address("tcp://[::1]:9000").url
'tcp://[::1]:9000'
"""

from __future__ import annotations

import re
import socket
import struct
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .deadlines import ClusterTimeout, Deadlines, Waited

if TYPE_CHECKING:
    import ssl

#: The schemes a study connects with: Dask's TCP, and TLS with the certificate flags.
SCHEMES = ("tcp", "tls")
#: A Dask handshake is about 60 bytes; nothing larger is read from a peer before it is known to be one.
MAX_HANDSHAKE_BYTES = 64 * 1024
MAX_FRAMES = 16

_ADDRESS = re.compile(r"(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+)"
                      r":(?P<port>\d{1,5})")


class BadAddress(ValueError):
    """An address a study does not connect to: another scheme, no host, a port out of range."""


class NotAScheduler(OSError):
    """The peer answered, but not as a Dask scheduler does."""


@dataclass(frozen=True)
class SchedulerAddress:
    """Where an existing scheduler listens."""

    scheme: str
    host: str
    port: int

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.scheme}://{host}:{self.port}"


@dataclass(frozen=True)
class TlsFiles:
    """The certificate authority, and the client's certificate and key, for a ``tls://`` scheduler."""

    ca: str
    cert: str
    key: str

    def context(self) -> ssl.SSLContext:
        """A client context that checks the scheduler's certificate against ``ca`` and shows ours (Dask's
        certificates name no host, so the host name is not checked)."""
        import ssl

        context = ssl.create_default_context(ssl.Purpose.SERVER_AUTH, cafile=self.ca)
        context.check_hostname = False
        context.verify_mode = ssl.CERT_REQUIRED
        context.load_cert_chain(self.cert, self.key)
        return context


def parse_address(text: str) -> SchedulerAddress:
    """``tcp://HOST:PORT`` or ``tls://HOST:PORT``; anything else is :class:`BadAddress`."""
    given = re.match(r"([A-Za-z][A-Za-z0-9+.-]{0,20})://", text)
    scheme = given[1].lower() if given else ""
    if given and scheme not in SCHEMES:
        raise BadAddress(f"{scheme}:// is not a scheme a study connects with; use tcp://HOST:PORT, or tls://HOST:PORT "
                         "with --tls-ca, --tls-cert and --tls-key")
    match = _ADDRESS.fullmatch(text)
    if match is None or len(text) > 300:
        raise BadAddress("expected an address such as tcp://HOST:PORT")
    port = int(match["port"])
    if not 1 <= port <= 65535:
        raise BadAddress(f"port {port} is out of range (1 to 65535)")
    return SchedulerAddress(scheme, match["host"].strip("[]"), port)


def check_scheduler(address: SchedulerAddress, deadlines: Deadlines, tls: TlsFiles | None = None) -> None:
    """Connect to ``address`` and read its handshake within ``deadlines.connect``; raise
    :class:`ClusterTimeout`, :class:`NotAScheduler` or OSError (no one listens) if it is not a scheduler
    that answers."""
    end = time.monotonic() + deadlines.connect
    try:
        raw = socket.create_connection((address.host, address.port), timeout=deadlines.connect)
    except TimeoutError:
        raise ClusterTimeout(address.url, Waited.CONNECT, deadlines.connect, "--connect-timeout sets the wait") from None
    with raw:
        sock: socket.socket = raw
        if address.scheme == "tls":
            import ssl

            assert tls is not None  # the command line asks for the files with tls://
            try:
                sock = tls.context().wrap_socket(raw, do_handshake_on_connect=False)
                sock.settimeout(max(0.001, end - time.monotonic()))
                sock.do_handshake()
            except TimeoutError:
                raise ClusterTimeout(address.url, Waited.HANDSHAKE, deadlines.connect,
                                     "--connect-timeout sets the wait") from None
            except ssl.SSLError as exc:
                raise NotAScheduler(f"{address.url}: the TLS handshake failed ({exc.reason or exc})") from None
        try:
            _read_handshake(sock, address, end)
        except TimeoutError:
            raise ClusterTimeout(address.url, Waited.HANDSHAKE, deadlines.connect,
                                 "it accepted the connection and said nothing a Dask scheduler says; "
                                 "--connect-timeout sets the wait") from None


def _read_handshake(sock: socket.socket, address: SchedulerAddress, end: float) -> None:
    """The peer's first message, as Dask frames it: its size, its frames' sizes, then a msgpack map."""
    import msgpack

    def refuse(why: str) -> NotAScheduler:
        return NotAScheduler(f"{address.url} is not a Dask scheduler: {why}")

    (size,) = struct.unpack("<Q", _exactly(sock, 8, end, refuse))
    if not 16 <= size <= MAX_HANDSHAKE_BYTES:
        raise refuse(f"its first message claims {size} bytes, where a handshake is under 1 KiB")
    blob = _exactly(sock, size, end, refuse)
    (count,) = struct.unpack_from("<Q", blob)
    if not 1 <= count <= MAX_FRAMES or 8 * (1 + count) > size:
        raise refuse(f"its first message claims {count} frames")
    lengths = struct.unpack_from(f"<{count}Q", blob, 8)
    if sum(lengths) > MAX_HANDSHAKE_BYTES:
        raise refuse(f"its first message claims {sum(lengths)} bytes of frames")
    start = 8 * (1 + count)
    frames = blob[start:]
    if len(frames) < sum(lengths):
        frames += _exactly(sock, sum(lengths) - len(frames), end, refuse)
    try:
        message = msgpack.unpackb(frames[:lengths[0]], raw=False, strict_map_key=False)
    except Exception:  # noqa: BLE001 - any decoding failure of a stranger's bytes says the same
        raise refuse("its first message is not a Dask handshake") from None
    if not isinstance(message, dict) or "compression" not in message:
        raise refuse("its first message is not a Dask handshake")


def _exactly(sock: socket.socket, n: int, end: float, refuse) -> bytes:
    """``n`` bytes from ``sock`` before ``end``; TimeoutError past it, and a refusal if the peer hangs up."""
    chunks, got = [], 0
    while got < n:
        left = end - time.monotonic()
        if left <= 0:
            raise TimeoutError
        sock.settimeout(left)
        chunk = sock.recv(min(n - got, 65536))
        if not chunk:
            raise refuse("it closed the connection before its handshake")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)

