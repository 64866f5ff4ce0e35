"""The description language of chapter 6 and appendix A: sensor, task and module files.

Parsing, validation with FILE:LINE:COL messages, and compilation of a task with its
module models and the current state into :mod:`sensorplan.influence`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from sensorplan.influence.lazy_names import resolver

#: Where each public name lives; submodules are imported on first use, so that importing the
#: package (the command line's parser) loads no maths.
_WHERE = {
    "Compiled": "compile", "State": "compile", "TaskCompiler": "compile", "compile_task": "compile",
    "split_state": "compile", "take_report": "compile", "DescriptionError": "errors", "Given": "errors",
    "Problem": "errors", "LIBRARY_SETS": "loader", "Descriptions": "loader", "library_files": "loader",
    "load": "loader", "load_library": "loader", "Expression": "model", "Location": "model", "ModuleModel": "model",
    "Request": "model", "Sensor": "model", "Task": "model", "VariableDeclaration": "model", "parse_text": "parser",
}

__all__ = sorted(_WHERE, key=str)


__getattr__, __dir__ = resolver(__name__, _WHERE)


if TYPE_CHECKING:
    from .compile import Compiled, State, TaskCompiler, compile_task, split_state, take_report
    from .errors import DescriptionError, Given, Problem
    from .loader import LIBRARY_SETS, Descriptions, library_files, load, load_library
    from .model import Expression, Location, ModuleModel, Request, Sensor, Task, VariableDeclaration
    from .parser import parse_text
