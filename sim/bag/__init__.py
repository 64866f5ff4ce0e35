"""A bag of tricks (ch. 8): three more door modules, each with a sensor of its own, added as plug-ins.

The camera door detector (:mod:`.camera`), the laser scanner (:mod:`.lidar`) and
the touch probe (:mod:`.touch`) do the door task's job with other cues: a rendered
depth image, a planar scan by ray casts, a rod that touches the leaf.  Each is a
module plug-in registered by entry point (``pyproject.toml``), as any package's
would be; none changes the planner, the grant rule or the paper's three modules.
Their models are the ``door_bag`` description set's.
"""
