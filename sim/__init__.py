"""The world of appendices B-D: the pybullet scene, the robot and its sensors, the
purposive modules, the rule-based model world and the door scenarios."""
