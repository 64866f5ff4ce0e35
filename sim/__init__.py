"""The world of appendices B-D: the pybullet scene, the robot and its sensors, the
purposive modules, the rule-based model world and the door scenarios.

What is exported here needs neither pybullet nor matplotlib; the pybullet world
(:mod:`sensorplan.sim.world`, :mod:`sensorplan.sim.robot`), its pictures and the
calibration are imported from their modules when wanted.
"""

from .door import TABLE_72, UNCERTAINTY, Episode, door_episode, run_door, table72
from .facts import MODULES, ModuleFacts
from .model_world import ModelRobot, ModelWorld
from .worlds import WORLDS, DoorWorld, open_world

__all__ = [
    "DoorWorld", "Episode", "MODULES", "ModelRobot", "ModelWorld", "ModuleFacts", "TABLE_72", "UNCERTAINTY",
    "WORLDS", "door_episode", "open_world", "run_door", "table72",
]
