"""Opening a file that is read as untrusted input (a log, a learning state): a regular file only, never
through a symlink, and never waiting on a FIFO or a device."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import BinaryIO

from .learner import LearnError


def open_regular(path: Path, what: str) -> BinaryIO:
    """``path`` opened for reading in binary; anything but a regular file is a :class:`LearnError` that says
    ``what`` was expected."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise LearnError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise LearnError(f"{path}: not a regular file; give {what}")
    return os.fdopen(fd, "rb")
