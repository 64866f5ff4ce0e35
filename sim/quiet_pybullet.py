"""pybullet, imported without the build-time banner its C code prints to standard error.

A study's workers, and any command whose messages are read by a program, must not
print a line nobody asked for.  The banner is written by C code while the module
initialises, so standard error's descriptor is pointed at /dev/null for that moment,
and C's buffers are flushed before it is given back.
"""

from __future__ import annotations

import ctypes
import os
import sys


def _load():
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no standard error to protect
        import pybullet

        return pybullet
    libc = ctypes.CDLL(None)
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
        import pybullet

        libc.fflush(None)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


pb = _load()
