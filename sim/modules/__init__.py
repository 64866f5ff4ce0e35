"""The purposive modules of appendices B-D, working from simulated sensor data."""
