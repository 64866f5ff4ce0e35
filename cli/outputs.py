"""Files the commands write: checked before the work starts, installed only when complete.

:func:`open_output` refuses a path that cannot be written (a directory, a device,
a missing folder, the shipped library) as bad input naming the flag, and makes a
temporary file beside it at once, so that a long command fails before it starts.
The temporary file replaces the target by a rename only when the output is
complete; on any failure or Ctrl-C it is removed and an existing file is left as
it was.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from sensorplan.descriptions.code import library_root

from .errors import BadInput


#: The subpackages of ``sensorplan``, whose folders no command writes into.
PACKAGES = ("influence", "descriptions", "planner", "learning", "sim", "cli")


def _refuse(flag: str, path: Path, why: str) -> BadInput:
    return BadInput(f"{flag} {str(path)[:200]}: {why}")


def check_output(flag: str, path: str | Path) -> Path:
    """``path`` as a place a file can be written, or :class:`BadInput` naming ``flag``."""
    if not str(path).strip():
        raise BadInput(f"{flag} '': give a file name")
    target = Path(path)
    if target.is_dir():
        raise _refuse(flag, target, "is a directory; give a file name")
    if target.exists() and not stat.S_ISREG(target.stat().st_mode):
        raise _refuse(flag, target, "is not a regular file (a device or pipe); give a file name")
    folder = target.parent
    if not folder.is_dir():
        raise _refuse(flag, target, f"folder {str(folder)[:200]} does not exist")
    _outside_library(flag, target, folder)
    return target


def _outside_library(flag: str, path: Path, folder: Path) -> None:
    """:class:`BadInput` when ``folder`` is, or is inside, the installed package: its code or the shipped
    description library."""
    resolved = folder.resolve()
    library = library_root()
    if resolved == library or library in resolved.parents:
        raise _refuse(flag, path, "is inside the shipped description library; write somewhere else")
    for package in package_folders():
        if resolved == package or package in resolved.parents:
            raise _refuse(flag, path, "is inside the installed sensorplan package; write somewhere else")


def package_folders() -> tuple[Path, ...]:
    """The folders of the installed package's code, one per subpackage, found without importing them."""
    import importlib.util

    out = []
    for name in PACKAGES:
        spec = importlib.util.find_spec(f"sensorplan.{name}")
        out += [Path(p).resolve() for p in (spec.submodule_search_locations or [])] if spec else []
    return tuple(out)


def output_file(text: str) -> str:
    """An output file flag's value (argparse ``type``): an empty one is a usage error, never stdout."""
    if not text.strip():
        raise argparse.ArgumentTypeError("give a file name, not an empty one")
    return text


def check_output_folder(flag: str, path: str | Path) -> Path:
    """``path`` as a folder a command may make or add files to (a study's dataset), or :class:`BadInput`."""
    if not str(path).strip():
        raise BadInput(f"{flag} '': give the folder to keep the dataset in")
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise _refuse(flag, folder, "is not a folder; the dataset is a folder of Parquet files")
    if not folder.parent.is_dir():
        raise _refuse(flag, folder, f"the folder {str(folder.parent)[:200]} does not exist")
    _outside_library(flag, folder, folder)
    return folder


@contextlib.contextmanager
def open_output(flag: str, path: str | Path) -> Iterator[Path]:
    """A temporary file beside ``path``, renamed to it when the block ends without error.

    Yields the temporary file's path (with ``path``'s suffix, for writers that go
    by it).
    """
    target = check_output(flag, path)
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name[:100]}.", suffix=target.suffix, dir=target.parent)
    except OSError as exc:
        raise _refuse(flag, target, f"cannot be written: {exc.strerror or exc}") from None
    os.close(fd)
    temporary = Path(name)
    try:
        yield temporary
        try:
            if target.exists():
                os.chmod(temporary, stat.S_IMODE(target.stat().st_mode))
            else:
                mask = os.umask(0)
                os.umask(mask)
                os.chmod(temporary, 0o666 & ~mask)
            os.replace(temporary, target)
        except OSError as exc:
            raise _refuse(flag, target, f"cannot be written: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def emit(text: str, output: str | None, flag: str = "-o") -> None:
    """``text`` to the file ``output`` (written whole, then renamed into place), or to stdout without one."""
    if output:
        with open_output(flag, output) as temporary:
            temporary.write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
