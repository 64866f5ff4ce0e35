"""The purposive modules of appendices B-D, working from simulated sensor data."""

from .purposive import SimBetaEstimator, SimFinder, SimPinger, modules

__all__ = [
    "SimBetaEstimator", "SimFinder", "SimPinger", "modules",
]
