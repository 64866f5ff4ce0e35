"""The world of appendices B-D: the pybullet scene, the robot and its sensors, the
purposive modules, the rule-based model world and the door scenarios.

What is exported here needs neither pybullet nor matplotlib; the pybullet world
(:mod:`sensorplan.sim.world`, :mod:`sensorplan.sim.robot`), its pictures and the
calibration are imported from their modules when wanted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sensorplan.influence.lazy_names import resolver

#: Where each public name lives; submodules are imported on first use, so that importing the
#: package (the command line's parser) loads no maths.
_WHERE = {
    "TABLE_72": "door", "UNCERTAINTY": "door", "Episode": "door", "door_episode": "door", "run_door": "door",
    "table72": "door", "MODULES": "facts", "ModuleFacts": "facts", "ModelRobot": "model_world",
    "ModelWorld": "model_world", "WORLDS": "worlds", "DoorScene": "worlds", "open_world": "worlds",
}

__all__ = sorted(_WHERE, key=str)


__getattr__, __dir__ = resolver(__name__, _WHERE)


if TYPE_CHECKING:
    from .door import TABLE_72, UNCERTAINTY, Episode, door_episode, run_door, table72
    from .facts import MODULES, ModuleFacts
    from .model_world import ModelRobot, ModelWorld
    from .worlds import WORLDS, DoorScene, open_world
