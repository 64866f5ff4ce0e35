"""The ``sensorplan`` command line: argument parsing and output, nothing else."""
