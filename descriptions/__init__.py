"""The description language of chapter 6 and appendix A: sensor, task and module files.

Parsing, validation with FILE:LINE:COL messages, and compilation of a task with its
module models and the current state into :mod:`sensorplan.influence`.
"""
