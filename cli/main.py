"""The ``sensorplan`` command: argument parsing, dispatch and exit status.

Exit status: 0 on success, 2 on bad input or usage, 1 on an internal failure.
Nothing here computes; every subcommand calls the packages and prints.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.suggestions import nearest
from sensorplan.influence.limits import TooLarge

from . import (
    calibrate_command,
    check_command,
    check_module_command,
    door_command,
    examples_command,
    export_command,
    learn_command,
    lookahead_command,
    query_command,
    run_command,
    sensitivity_command,
    study_command,
    sweep_command,
    table72_command,
    tree_command,
    voi_command,
)
from .console import RECEIVED, interrupt, interrupted_status, received_status, taken, terminate
from .errors import BadInput, described, printable

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT = 0, 1, 2


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # read only when asked: it is slow to import

    try:
        return version("sensorplan")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown"


class _VersionAction(argparse.Action):
    """``--version``: the installed version, printed and exit 0."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="show the program's version number and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        sys.stdout.write(f"{parser.prog} {_version()}\n")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    """argparse's parser, whose usage errors quote what was typed with its control characters escaped, and
    which takes an option only as spelled in full (a script's ``--dep`` would change meaning the day a
    second option begins so)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        super().error(printable(message))


def build_parser() -> argparse.ArgumentParser:
    """The ``sensorplan`` parser with every command registered."""
    parser = _Parser(
        prog="sensorplan",
        description="Sensor planning with Bayesian decision analysis: which module, granted "
        "which sensors, buys the most expected utility per second of sensing?",
        epilog="Run 'sensorplan COMMAND --help' for a command's options.",
    )
    parser.add_argument("--version", action=_VersionAction)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    door_command.register(commands)
    run_command.register(commands)
    table72_command.register(commands)
    sweep_command.register(commands)
    calibrate_command.register(commands)
    learn_command.register(commands)
    check_command.register(commands)
    check_module_command.register(commands)
    voi_command.register(commands)
    query_command.register(commands)
    sensitivity_command.register(commands)
    lookahead_command.register(commands)
    tree_command.register(commands)
    export_command.register(commands)
    examples_command.register(commands)
    study_command.register(commands)
    return parser


def _refuse_unknown(parser: argparse.ArgumentParser, argv: Sequence[str]) -> None:
    """A usage error (exit 2) for an option the command does not have, naming the nearest it has.

    Checked before parsing, so that ``--taks`` is reported as itself and not as a
    missing ``--task``.
    """
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    words = list(argv)
    command = next((word for word in words if not word.startswith("-")), None)
    before = words[:words.index(command)] if command is not None else words
    _refuse_unknown_options(parser, "sensorplan", before)
    if command not in sub.choices:
        return
    _refuse_unknown_options(sub.choices[command], f"'{command}'", words[words.index(command) + 1:])


def _refuse_unknown_options(parser: argparse.ArgumentParser, named: str, words: Sequence[str]) -> None:
    """A usage error for the first of ``words`` (up to ``--``) that is not one of ``parser``'s options in
    full."""
    options = sorted({o for a in parser._actions for o in a.option_strings})
    for word in words:
        if word == "--":
            return
        if not word.startswith("--"):
            continue
        flag = word.split("=", 1)[0]
        if flag in options:
            continue
        begun = [o for o in options if o.startswith(flag)]
        close = begun[0] if len(begun) == 1 else nearest(flag, options, cutoff=0.6)
        hint = f"did you mean {close}?" if close else f"{named} takes {', '.join(options)}"
        if begun:
            hint += " (an option is spelled in full)"
        parser.error(f"unrecognized argument {flag[:80]!r}; {hint}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (130 when interrupted by Ctrl-C, 143 by SIGTERM)."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        return _main(argv)
    # Our own handlers: Ctrl-C and SIGTERM raise at once, even inside asyncio.run (which would
    # otherwise only cancel the task at its next real suspension).
    previous = signal.signal(signal.SIGINT, interrupt), signal.signal(signal.SIGTERM, terminate)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGINT, previous[0])
        signal.signal(signal.SIGTERM, previous[1])


def _main(argv: Sequence[str] | None) -> int:
    signals_before = len(RECEIVED)
    parser = build_parser()
    words = list(sys.argv[1:] if argv is None else argv)
    try:
        _refuse_unknown(parser, words)
        args, extra = parser.parse_known_args(words)
        if extra:  # words after the options: a command that takes them says where (``query``'s variables)
            if not getattr(args, "trailing", None) or any(w.startswith("-") for w in extra):
                parser.error(f"unrecognized arguments: {' '.join(extra)[:200]}")
            setattr(args, args.trailing, [*getattr(args, args.trailing, []), *extra])
    except SystemExit as exc:  # argparse: 0 for --help/--version, 2 for usage errors
        return int(exc.code or 0)
    try:
        return int(args.run(args) or EXIT_OK)
    except BadInput as exc:
        print(printable(f"sensorplan {args.command}: {exc}"), file=sys.stderr)
        return EXIT_BAD_INPUT
    except DescriptionError as exc:
        print(printable(described(exc, args.command)), file=sys.stderr)
        return EXIT_BAD_INPUT
    except TooLarge as exc:
        print(printable(f"sensorplan {args.command}: {exc}"), file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (Terminated)
        taken()
        # What the interrupt left half done (an asyncio task, a coroutine) is not news to the user.
        logging.getLogger("asyncio").setLevel(logging.CRITICAL)
        warnings.simplefilter("ignore")
        print("interrupted", file=sys.stderr)
        return interrupted_status(exc)
    except BrokenPipeError:
        # The reader went away (e.g. '| head'); what was written stays valid.
        sys.stderr.close()
        return EXIT_OK
    except Exception as exc:  # noqa: BLE001 - the last line of defence: no traceback
        if len(RECEIVED) > signals_before:  # an interrupt that came out as another error (one arriving
            taken()                          # inside a C extension's import, which reports an ImportError)
            print("interrupted", file=sys.stderr)
            return received_status(signals_before)
        if os.environ.get("SENSORPLAN_TRACEBACK"):
            traceback.print_exc()
        print(
            printable(f"sensorplan {args.command}: internal error: {type(exc).__name__}: {exc}") + "\n"
            "(set SENSORPLAN_TRACEBACK=1 to see where)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
