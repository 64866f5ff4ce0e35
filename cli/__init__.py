"""The ``sensorplan`` command line: argument parsing and output, nothing else.

``run()`` is the console script; ``sensorplan.cli.main.main(argv)`` returns the exit
status instead of exiting.
"""

import importlib

__all__ = ["run"]


def __getattr__(name: str) -> object:
    # Importing the package alone stays free of the commands' imports.
    if name == "run":
        return importlib.import_module(".console", __name__).run
    raise AttributeError(f"module 'sensorplan.cli' has no attribute {name!r}")
