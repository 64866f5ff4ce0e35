"""``python -m sensorplan.cli``: the same as the ``sensorplan`` command."""

from .main import run

run()
