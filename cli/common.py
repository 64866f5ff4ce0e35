"""Options shared by the commands that read description files, and their parsing."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from sensorplan.descriptions.errors import Given, shown
from sensorplan.descriptions.model import Request
from sensorplan.descriptions.suggestions import hint_for
from sensorplan.influence import registry as engines
from sensorplan.influence.choices import SEMANTICS
from sensorplan.planner.grant_rules import GrantRule

from .errors import BadInput

if TYPE_CHECKING:  # the maths is imported by the commands that run, not by the parser
    from sensorplan.descriptions.compile import Compiled, State
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.descriptions.model import Task
    from sensorplan.descriptions.variables import Grouping
    from sensorplan.influence.sensing import Finding
    from sensorplan.sim.plugin_api import ModuleFactory, WorldFactory, WorldSpec
    from sensorplan.sim.plugins import Plugins


MAX_SEED = 2**32 - 1
MAX_RUNS = 1_000_000
MAX_HORIZON = 1000
#: Levels a tree may be folded to at most (``--depth``).
MAX_DEPTH = 1000


def _whole_number(text: str, low: int, high: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number; give {what}") from None
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"{value} is out of range; give {what}")
    return value


def seed(text: str) -> int:
    """An argparse type: a seed of the worlds' noise, a whole number from 0 to 2**32 - 1."""
    return _whole_number(text, 0, MAX_SEED, f"a seed from 0 to {MAX_SEED}")


def runs(text: str) -> int:
    """An argparse type: a number of runs, from 1 to :data:`MAX_RUNS`."""
    return _whole_number(text, 1, MAX_RUNS, f"at least 1 and at most {MAX_RUNS} runs")


def horizon(text: str) -> int:
    """An argparse type: a plan's horizon, from 0 to :data:`MAX_HORIZON` requests."""
    return _whole_number(text, 0, MAX_HORIZON, f"a horizon from 0 to {MAX_HORIZON} requests")


def depth(text: str) -> int:
    """An argparse type: the depth a tree is folded below, from 1 to :data:`MAX_DEPTH` levels."""
    return _whole_number(text, 1, MAX_DEPTH, f"a depth from 1 to {MAX_DEPTH} levels below the root")


def collapse_below(text: str) -> float:
    """An argparse type: the probability below which a chance node's branches merge, in [0, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number; give a probability in [0, 1), "
                                         "such as 0.05") from None
    if not (math.isfinite(value) and 0.0 <= value < 1.0):
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a probability in [0, 1); give one such as 0.05")
    return value


def add_files(parser: argparse.ArgumentParser) -> None:
    """The description files argument (default: the shipped door library) and ``--trust``."""
    parser.add_argument("files", nargs="*", metavar="FILE",
                        help="description files (default: the shipped door library)")
    parser.add_argument("--trust", action="store_true",
                        help="run the Python code in these files (preambles and functions sections)")


def add_task(parser: argparse.ArgumentParser, requests: bool = True, semantics: bool = True,
             beliefs: bool = True, task_required: bool = True) -> None:
    """``--task``, ``--state`` (state variables, and beliefs unless ``beliefs`` is false) and, as asked,
    ``--request`` and ``--semantics``; ``--task`` is checked by the command when not ``task_required``."""
    parser.add_argument("--task", required=task_required, metavar="NAME",
                        help="the task to evaluate" + ("" if task_required else " (not with a diagram file)"))
    parser.add_argument("--state", action="append", default=[], metavar="KEY=VALUE",
                        help=("a state variable (e.g. uncertainty=0.3) or a belief in a world state "
                              "(e.g. door_open=0.7); repeat for more") if beliefs else
                        "a state variable, e.g. uncertainty=0.3; repeat for more")
    if beliefs:
        add_evidence(parser)
    if requests:
        parser.add_argument("--request", action="append", default=[], metavar="MODEL:SENSOR=SECONDS[+...]",
                            help="a sensor request: the module model and the seconds asked for each sensor, "
                                 "e.g. beta_est_linestriper:vehicle=8+linestriper=8; repeat for more")
    if semantics:
        parser.add_argument("--semantics", choices=SEMANTICS, default=None,
                            help="value a report in the exact diagram over all variables (joint) or over the "
                                 "variables its model speaks of (paper, fig. 4.4); default: as the task declares "
                                 "(joint unless it says semantics = \"paper\")")


def add_evidence(parser: argparse.ArgumentParser) -> None:
    """``--evidence VAR=STATE`` (hard) and ``--likelihood VAR=STATE:P,...`` (virtual), both repeatable."""
    parser.add_argument("--evidence", action="append", default=[], metavar="VAR=STATE",
                        help="hard evidence: the variable is in that state, e.g. either=yes; repeat for more")
    parser.add_argument("--likelihood", action="append", default=[], metavar="VAR=STATE:P[,STATE:P...]",
                        help="virtual evidence: P(e | state) for states of the variable (the others 0), e.g. "
                             "dysp=yes:0.9,no:0.2; repeat for more")


def parse_evidence(args: argparse.Namespace, grouping: Grouping, task: Task) -> list[tuple[Given, Finding]]:
    """``--evidence`` and ``--likelihood`` as findings on the task's variables, each variable at most once,
    hard evidence first, each in the order given."""
    from sensorplan.descriptions.evidence import UnknownState, hard_evidence, virtual_evidence

    out: list[tuple[Given, Finding]] = []
    seen: dict[str, str] = {}
    for flag, items in (("--evidence", getattr(args, "evidence", [])), ("--likelihood", getattr(args, "likelihood", []))):
        for item in items:
            name, sep, rest = (part.strip() for part in item.partition("="))
            if not sep or not name or not rest:
                first = grouping.variables[0] if grouping.variables else None
                state = first.labels[0] if first else "STATE"
                example = (f"{first.name if first else 'VAR'}={state}" if flag == "--evidence"
                           else f"{first.name if first else 'VAR'}={state}:0.9")
                raise BadInput(f"{flag} {shown(item)}: expected {'VAR=STATE' if flag == '--evidence' else 'VAR=STATE:P,...'}, "
                               f"e.g. {flag} {example}")
            try:
                if flag == "--evidence":
                    finding, given = hard_evidence(grouping, task.name, name, rest), Given.EVIDENCE
                else:
                    weights = []
                    for part in rest.split(","):
                        state, colon, number = (p.strip() for p in part.rpartition(":"))
                        if not colon or not state:
                            raise BadInput(f"{flag} {shown(item)}: {shown(part)} should be STATE:P, e.g. yes:0.9")
                        weights.append((state, _number(number, f"{flag} {shown(item)}: {state}")))
                    finding, given = virtual_evidence(grouping, task.name, name, weights), Given.LIKELIHOOD
            except UnknownState as exc:
                raise BadInput(f"{flag} {shown(item)}: {exc}") from None
            variable = finding.variables[0]
            if variable in seen:
                raise BadInput(f"{flag} {shown(item)}: variable {variable} already has evidence ({seen[variable]}); "
                               "give each variable's evidence once")
            seen[variable] = f"{flag} {item}"
            out.append((given, finding))
    return out


def run_evidence(args: argparse.Namespace, descriptions: Descriptions, task: Task,
                 state: Mapping[str, float]) -> tuple[Finding, ...]:
    """``--evidence`` and ``--likelihood`` for a run: what is known before it starts, checked possible; in
    the model world only, the one world whose truth is drawn given it."""
    evidence = parse_evidence(args, descriptions.variables(task), task)
    if not evidence:
        return ()
    if getattr(args, "world", "model") != "model":
        raise BadInput(f"--evidence and --likelihood: the world {args.world} draws its own truth; evidence is "
                       "taken in the model world only (--world model)")
    from sensorplan.descriptions.compile import State, with_evidence

    return with_evidence(descriptions, task.name, State(state), evidence, getattr(args, "engine", engines.AUTO)).findings


def load_files(args: argparse.Namespace, library: str | None = None) -> Descriptions:
    """The files given, or else the shipped set ``library`` (default: the door library)."""
    from sensorplan.descriptions.loader import load, load_library

    return load(args.files, trust=args.trust) if args.files else load_library(library or "door")


def world_spec_of(args: argparse.Namespace) -> "WorldSpec":
    """What the ``--world`` plug-in declares of itself: its options, and its own description set and task."""
    from sensorplan.sim.plugins import PluginError, Plugins

    try:
        return Plugins.find(plugin_files(args)).world_spec(args.world)
    except PluginError as exc:
        raise BadInput(str(exc)) from None


def add_grant_rule(parser: argparse.ArgumentParser) -> None:
    """``--grant-rule``: the paper's myopic rule (the default) or the joint one (sec. 4.4.1)."""
    parser.add_argument("--grant-rule", choices=[r.value for r in GrantRule], default=GrantRule.MYOPIC.value,
                        help="grant each request by its own ratio (myopic, the paper's) or greedily by the marginal "
                             "value of the requests together (joint)")


def add_engine(parser: argparse.ArgumentParser) -> None:
    """``--engine``: what computes the values (sensorplan.influence.engines)."""
    parser.add_argument("--engine", choices=engines.names(), default=engines.AUTO,
                        help="compute values with numpy (fast), with pgmpy's inference (pgmpy), with another "
                             "registered engine, or with the fastest exact one for the task's size (auto, the "
                             f"default: fast up to {engines.AUTO_DENSE_LIMIT} entries of the joint belief, pgmpy "
                             "beyond)")


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise BadInput(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise BadInput(f"{what}: {text!r} is not a finite number")
    return value


def parse_state(items: Sequence[str]) -> dict[str, float]:
    """``KEY=VALUE`` items as a dict of floats."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.rpartition("=")  # a belief in a qualified state: VAR=STATE=P
        key = key.strip()
        if not sep or not all(part.strip() for part in key.split("=")) or key.count("=") > 1 \
                or not key.split("=")[0].strip().isidentifier():
            raise BadInput(f"--state {item!r}: expected KEY=VALUE, e.g. --state uncertainty=0.3")
        if key in out:
            raise BadInput(f"--state {key} is given twice")
        out[key] = _number(value, f"--state {key}")
    return out


def parse_request(text: str) -> Request:
    """``MODEL:SENSOR=SECONDS[+SENSOR=SECONDS]`` as a :class:`Request`."""
    model, sep, rest = text.partition(":")
    if not sep or not model.strip() or not rest.strip():
        raise BadInput(f"--request {text!r}: expected MODEL:SENSOR=SECONDS[+SENSOR=SECONDS], "
                       "e.g. pinger_sonars:sonars=1")
    times: dict[str, float] = {}
    for part in rest.split("+"):
        sensor, eq, seconds = part.partition("=")
        sensor = sensor.strip()
        if not eq or not sensor:
            raise BadInput(f"--request {text!r}: {part!r} should be SENSOR=SECONDS")
        if sensor in times:
            raise BadInput(f"--request {text!r}: sensor {sensor!r} is named twice")
        times[sensor] = _number(seconds, f"--request {text!r}: {sensor}")
    return Request(model.strip(), times)


def compile_from_args(args: argparse.Namespace) -> tuple[Descriptions, Compiled, State, list[Request]]:
    """Load the files, read --state and --request, and compile ``args.task`` (with --engine and --semantics)."""
    from sensorplan.descriptions.compile import compile_task

    descriptions = load_files(args)
    state, requests = task_inputs(args, descriptions)
    compiled = compile_task(descriptions, args.task, state, requests, getattr(args, "engine", engines.AUTO),
                            getattr(args, "semantics", None))
    return descriptions, compiled, state, requests


def task_inputs(args: argparse.Namespace, descriptions: Descriptions) -> tuple[State, list[Request]]:
    """The state and requests given on the command line for ``args.task``."""
    from sensorplan.descriptions.compile import split_state

    task = descriptions.task(args.task)
    state = split_state(parse_state(args.state), descriptions, task)
    evidence = parse_evidence(args, descriptions.variables(task), task)
    if evidence:
        from sensorplan.descriptions.compile import with_evidence

        state = with_evidence(descriptions, task.name, state, evidence, getattr(args, "engine", engines.AUTO))
    return state, [parse_request(r) for r in getattr(args, "request", [])]


def add_truth(parser: argparse.ArgumentParser) -> None:
    """``--truth VAR=STATE``, repeatable: world variables' true states in a model world."""
    parser.add_argument("--truth", action="append", default=[], metavar="VAR=STATE",
                        help="the true state of a world variable, e.g. mood=mood_good; repeat for more; the "
                             "others are drawn from the task's network given these")


def parse_truth(items: Sequence[str], descriptions: Descriptions, task: Task) -> dict[str, str]:
    """``VAR=STATE`` items as the states of the task's variables, each named once, with suggestions."""
    from sensorplan.descriptions.evidence import UnknownState, state_of

    grouping = descriptions.variables(task)
    out: dict[str, str] = {}
    for item in items:
        name, sep, state = (part.strip() for part in item.partition("="))
        if not sep or not name or not state:
            first = grouping.variables[0] if grouping.variables else None
            example = f"{first.name}={first.labels[0]}" if first else "VAR=STATE"
            raise BadInput(f"--truth {shown(item)}: expected VAR=STATE, e.g. --truth {example}")
        try:
            variable, k = state_of(grouping, task.name, name, state)
        except UnknownState as exc:
            raise BadInput(f"--truth {shown(item)}: {exc}") from None
        if name in out:
            raise BadInput(f"--truth {name} is given twice")
        out[name] = variable.states[k]
    return out


def task_requests(args: argparse.Namespace, descriptions: Descriptions, task: Task) -> list[Request]:
    """``--request``s, or the task's models' declared ones; a model asked for twice is refused."""
    if args.request:
        requests = [parse_request(r) for r in args.request]
    else:
        requests = [r for m in descriptions.models_for(task) if (r := m.default_request()) is not None]
    seen: set[str] = set()
    for r in requests:
        if r.model in seen:
            raise BadInput(f"--request {r.label()}: model {r.model} is asked for twice; a module makes one "
                           "request per model")
        seen.add(r.model)
    return requests


def add_plugins(parser: argparse.ArgumentParser, world: bool = True) -> None:
    """``--plugin FILE.py``, ``--module NAME[=PLUGIN]`` and, as asked, ``--world NAME`` (sensorplan.sim.plugins)."""
    parser.add_argument("--plugin", action="append", default=[], metavar="FILE.py",
                        help="a Python script whose MODULES and WORLDS dicts declare plug-ins (its code runs); "
                             "repeat for more. Installed packages' plug-ins need no flag")
    parser.add_argument("--module", action="append", default=[], metavar="NAME[=PLUGIN]",
                        help="let the module plug-in PLUGIN (default: NAME) stand for the task's module NAME; "
                             "repeat for more")
    if world:
        parser.add_argument("--world", default="model", metavar="NAME",
                            help="the world plug-in to run in (default: model, the task's model world)")


def parse_modules(items: Sequence[str], task: Task) -> dict[str, str]:
    """``--module NAME[=PLUGIN]`` items as the task's module -> plug-in name, each module named once."""
    out: dict[str, str] = {}
    names = [m.text for m in task.modules]
    for item in items:
        name, sep, plugin = (part.strip() for part in item.partition("="))
        plugin = plugin if sep else name
        if not name or not plugin:
            raise BadInput(f"--module {shown(item)}: expected NAME or NAME=PLUGIN, e.g. --module "
                           f"{next(iter(names), 'finder')}=my_plugin")
        if name not in task.module_set():
            raise BadInput(f"--module {shown(item)}: task '{task.name}' has no module {shown(name)}; "
                           f"{hint_for(name, names, 'its modules are')}")
        if name in out:
            raise BadInput(f"--module {name} is given twice")
        out[name] = plugin
    return out


def plugin_files(args: argparse.Namespace) -> tuple[str, ...]:
    """The ``--plugin`` files, resolved (a study's workers import them by the same path)."""
    from pathlib import Path

    return tuple(str(Path(p).resolve()) for p in args.plugin)


def world_state(args: argparse.Namespace, descriptions: Descriptions, task: Task, who: str,
                truth_flag: bool = True) -> dict[str, float]:
    """``--state`` as the world's state variables; a belief is refused, since ``who`` (the command, as the
    message names it) draws the truth from the task's priors."""
    from sensorplan.descriptions.compile import split_state

    given = split_state(parse_state(args.state), descriptions, task)
    if given.beliefs:
        fix = "fix some with --truth, or change" if truth_flag else "change"
        raise BadInput(f"--state {next(iter(given.beliefs))}: a belief in a world state; {who} draws the truth "
                       f"from the task's priors ({fix} the priors in the task)")
    return dict(given.variables)


def named_plugins(args: argparse.Namespace, chosen: Mapping[str, str]) -> tuple[Plugins, WorldFactory,
                                                                                  dict[str, ModuleFactory]]:
    """The plug-ins installed and in ``--plugin`` files, the factory of ``--world`` and those of the module
    plug-ins ``chosen``, loaded; a plug-in that cannot be is a usage error naming it."""
    from sensorplan.sim.plugins import PluginError, Plugins

    try:
        plugins = Plugins.find(plugin_files(args))
        return plugins, plugins.world_factory(args.world), plugins.module_factories(chosen)
    except PluginError as exc:
        raise BadInput(str(exc)) from None


def module_plugins(args: argparse.Namespace, chosen: Mapping[str, str]) -> dict[str, ModuleFactory]:
    """The factories of the module plug-ins ``chosen``, installed or in ``--plugin`` files, for a command
    whose world is its own (``door``); a plug-in that cannot be loaded is a usage error naming it."""
    from sensorplan.sim.plugins import PluginError, Plugins

    try:
        return Plugins.find(plugin_files(args)).module_factories(chosen)
    except PluginError as exc:
        raise BadInput(str(exc)) from None
