"""Reading a description file's bytes once, safely (the first step of loading).

A file is opened once and everything later is decided on what was opened: its
text, and its identity (device and inode) for the trust check of
:mod:`sensorplan.descriptions.code`.  Nothing is looked up again by name, so a
path swapped between reading and trusting cannot smuggle code in.  Only regular
files are read (a FIFO would hang and a device never ends), and never more than
:data:`~sensorplan.descriptions.limits.MAX_FILE_BYTES`.

>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as folder:
...     path = os.path.join(folder, "s.desc")
...     _ = open(path, "w").write('%% sensor "s" { 1 "stime" }')
...     read_source(path).text
'%% sensor "s" { 1 "stime" }'
"""

from __future__ import annotations

import errno
import hashlib
import os
import stat
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import DescriptionError
from .limits import MAX_FILE_BYTES
from .model import Location

if TYPE_CHECKING:
    from .networks import NetworkText


@dataclass(frozen=True)
class Source:
    """A description file as read: its name, its text and the (device, inode) that was opened."""

    path: str
    text: str
    identity: tuple[int, int]


def texts_digest(sources: Sequence[Source]) -> str:
    """A hash of the files' texts (their UTF-8 bytes), in order."""
    h = hashlib.sha256()
    for source in sources:
        data = source.text.encode("utf-8")
        h.update(len(data).to_bytes(8, "big"))
        h.update(data)
    return h.hexdigest()


def descriptions_digest(sources: Sequence[Source], networks: Mapping[tuple[str, str], "NetworkText"]) -> str:
    """What a set of description files is: the hash of their texts and of the network files they name
    (each as ``(file, network as written)`` -> its text), in order.  A study's rows and a run's log carry
    it, so that what is learned from them is learned for the same files."""
    if not networks:
        return texts_digest(sources)
    return texts_digest((*sources, *(Source(f"{path} {written}", text.text, (0, 0))
                                     for (path, written), text in sorted(networks.items()))))


#: The byte-order marks of UTF-8 (read past) and of UTF-16 (refused).
UTF8_MARK = b"\xef\xbb\xbf"
UTF16_MARKS = (b"\xff\xfe", b"\xfe\xff")


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a directory; expected a description file"
    if stat.S_ISFIFO(mode):
        return "is a FIFO (named pipe); expected a regular description file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "is a device; expected a regular description file"
    if stat.S_ISSOCK(mode):
        return "is a socket; expected a regular description file"
    return "is not a regular file; expected a description file"


def _kind_of(limit: int) -> str:
    return "description files" if limit == MAX_FILE_BYTES else "these files"


def read_source(path: str | Path, limit: int = MAX_FILE_BYTES) -> Source:
    """Open ``path`` once and read it as UTF-8 text of at most ``limit`` bytes, or raise a DescriptionError
    saying why not."""
    name = str(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise DescriptionError.at(name, _kind(stat.S_IFDIR)) from None
    except OSError as exc:
        raise DescriptionError.at(name, f"cannot be read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise DescriptionError.at(name, _kind(info.st_mode))
        if info.st_size > limit:
            raise DescriptionError.at(name, f"is {info.st_size} bytes; {_kind_of(limit)} are limited to "
                                            f"{limit} bytes ({limit // 2**20} MiB)")
        os.set_blocking(fd, True)
        chunks: list[bytes] = []
        size = 0
        while size <= limit:  # a file may grow, or lie about its size (/proc)
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise DescriptionError.at(name, _kind(stat.S_IFDIR)) from None
        raise DescriptionError.at(name, f"cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise DescriptionError.at(name, f"is over {limit} bytes; {_kind_of(limit)} are limited to "
                                        f"{limit} bytes ({limit // 2**20} MiB)")
    data = b"".join(chunks)
    if data.startswith(UTF16_MARKS):
        raise DescriptionError.at(Location(name, 1, 1), "the file is UTF-16 text; save it as UTF-8")
    if data.startswith(UTF8_MARK):  # a byte-order mark some editors write: not part of the text
        data = data[len(UTF8_MARK):]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        column = exc.start - (before.rfind(b"\n") + 1) + 1
        raise DescriptionError.at(Location(name, line, column),
                                  f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x}); "
                                  "save it as UTF-8") from None
    return Source(name, text, (info.st_dev, info.st_ino))
