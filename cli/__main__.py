"""``python -m sensorplan.cli``: the same as the ``sensorplan`` command."""

from .console import run

run()
