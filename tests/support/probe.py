"""The probe task of the planner tests: one two-state variable, actions act and skip, models by name.

``probe_files(models)`` gives the three description files of a task ``probe`` whose
modules are named after the models (``slow_eye`` belongs to module ``slow``), each
model a yes/no report with P(yes | on) = P(no | off) = its accuracy.
"""

from pathlib import Path

from sensorplan.descriptions.loader import Descriptions, load

TASK = '''%aa act skip
%ws on off
%%
task "probe" {{
    modules {{ {modules} }}
    actuator_actions {{ act skip }}
    world_states {{ on off }}
    delta = "0.01"{cost_rule}
    utilities {{ U( act , on ) = "10" U( act , off ) = "-10" U( skip , on ) = "0" U( skip , off ) = "0" }}
    priors {{ P( on ) = "0.5" P( off ) = "0.5" }}
}}
'''


def yes_no_model(name: str, accuracy: float) -> str:
    miss = round(1.0 - accuracy, 12)
    return (f'mmodel "{name}" {{ reports {{ yes no }} world_states {{ on off }}\n'
            f'    probs {{ P( yes | on ) = "{accuracy:g}" P( no | on ) = "{miss:g}" '
            f'P( yes | off ) = "{miss:g}" P( no | off ) = "{accuracy:g}" }} }}\n')


def probe_files(models: dict[str, float], modules: list[str] | None = None, sensors: tuple[str, ...] = ("arm",),
                extra_models: str = "", cost_rule: str | None = None) -> dict[str, str]:
    """The probe task's files: ``models`` by accuracy, the task's ``modules`` (default: the models' names)."""
    names = modules or [m for m in models if "_" not in m]
    rule = f'\n    cost_rule = "{cost_rule}"' if cost_rule is not None else ""
    return {
        "sensors.desc": "%% " + " ".join(f'sensor "{s}" {{ 1 "stime" }}' for s in sensors) + "\n",
        "task.desc": TASK.format(modules=" ".join(names), cost_rule=rule),
        "models.desc": "%r yes no maybe\n%%\n" + "".join(yes_no_model(n, a) for n, a in models.items()) + extra_models,
    }


def write_set(folder: Path, files: dict[str, str]) -> Descriptions:
    for name, text in files.items():
        (folder / name).write_text(text)
    return load(sorted(folder.glob("*.desc")))
