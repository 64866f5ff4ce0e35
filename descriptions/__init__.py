"""The description language of chapter 6 and appendix A: sensor, task and module files.

Parsing, validation with FILE:LINE:COL messages, and compilation of a task with its
module models and the current state into :mod:`sensorplan.influence`.
"""

from .compile import Compiled, State, TaskCompiler, compile_task, split_state, take_report
from .errors import DescriptionError, Given, Problem
from .loader import LIBRARY_SETS, Descriptions, library_files, load, load_library
from .model import Expression, Location, ModuleModel, Request, Sensor, Task, VariableDeclaration
from .parser import parse_text

__all__ = [
    "Compiled", "DescriptionError", "Descriptions", "Expression", "Given", "LIBRARY_SETS", "Location",
    "ModuleModel", "Problem", "Request", "Sensor", "State", "Task", "TaskCompiler", "VariableDeclaration",
    "compile_task", "library_files", "load", "load_library", "parse_text", "split_state",
    "take_report",
]
