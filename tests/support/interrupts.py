"""The command line's signal handlers, installed for a test: under them a real interrupt is told from a
module's made-up one."""

import signal
from contextlib import contextmanager

from sensorplan.cli.console import interrupt, terminate


@contextmanager
def command_line_handlers():
    previous = signal.signal(signal.SIGINT, interrupt), signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous[0])
        signal.signal(signal.SIGTERM, previous[1])
