"""The bag's three modules: their names, models and the seconds they ask for (as Table 7.1 gives the paper's).

>>> [(m.name, m.model, m.duration) for m in BAG]
[('camera', 'camera_depthcam', 0.5), ('lidar', 'lidar_scanner', 1.0), ('touch', 'touch_probe', 14.0)]
"""

from __future__ import annotations

from ..facts import ModuleFacts

#: The camera door detector: half a second of the depth camera.
CAMERA = ModuleFacts("camera", "camera_depthcam", {"depthcam": 0.5})
#: The laser scanner: one second of the scanner and of the mast it shares with the sonars.
LIDAR = ModuleFacts("lidar", "lidar_scanner", {"lidar": 1.0, "sonars": 1.0})
#: The touch probe: fourteen seconds of the vehicle and the probe.
TOUCH = ModuleFacts("touch", "touch_probe", {"vehicle": 14.0, "probe": 14.0})
BAG = (CAMERA, LIDAR, TOUCH)
#: The description set of the door task with the bag (``descriptions/library/door_bag``), and its task.
LIBRARY = "door_bag"
TASK = "door_bag"
