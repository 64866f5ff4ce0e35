"""A factory floor for the inspect_machine task: a machine that wears, and a thermometer read with care."""
