"""The module conformance checker: the six door modules and the bag's three keep the protocol, broken modules
are caught."""

import pytest

from sensorplan.descriptions.loader import load_library
from sensorplan.descriptions.model import Request
from sensorplan.planner.conformance import ModuleCheckError, check_module
from sensorplan.planner.modules import Requested
from sensorplan.sim.asking import AskingModule
from sensorplan.sim.facts import MODULES, PINGER
from sensorplan.sim.model_world import ModelRobot, ModelWorld

DOOR = load_library("door")
TASK = "door_traverser"


def check(module, world):
    return check_module(module, DOOR, TASK, world.variables())


@pytest.mark.parametrize("index", range(3))
def test_each_model_world_module_keeps_the_protocol(index):
    world = ModelWorld(beta=90.0, uncertainty=0.05)
    module = world.modules()[index]
    result = check(module, world)
    assert result.module == MODULES[index].name and result.preempted
    assert {r.model for r in result.requests} == {MODULES[index].model}
    assert result.reports and set(result.reports.values()) <= set(DOOR.models[MODULES[index].model].report_names())


@pytest.mark.slow
@pytest.mark.parametrize("index", range(3))
def test_each_pybullet_world_module_keeps_the_protocol(index):
    from sensorplan.sim.world import World

    with World.at_door(90.0, 0.05, seed=1) as world:
        module = world.modules()[index]
        result = check(module, world)
    assert result.module == MODULES[index].name
    assert result.reports and set(result.reports.values()) <= set(DOOR.models[MODULES[index].model].report_names())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["camera", "lidar", "touch"])
def test_each_module_of_the_bag_keeps_the_protocol(name):
    from sensorplan.sim.plugin_api import ModuleContext
    from sensorplan.sim.plugins import Plugins
    from sensorplan.sim.robot import Robot
    from sensorplan.sim.world import World

    bag = load_library("door_bag")
    factory = Plugins.find().module(name).load()
    with World.at_door(30.0, 0.05, seed=2) as world:
        module = factory(ModuleContext(name, (), Robot(world)))
        result = check_module(module, bag, "door_bag", world.variables())
    assert result.module == name and result.preempted
    assert {r.model for r in result.requests} == {module.facts.model}
    assert set(result.reports.values()) == {"shut"}  # a door at 30 degrees, seen from 5 cm


class Pinger(AskingModule):
    """A pinger that reports without sensing; subclasses break one rule each."""

    facts = PINGER

    def work(self):
        return "up", {}


def problems(module, world=None):
    world = world or ModelWorld(beta=90.0, uncertainty=0.05)
    with pytest.raises(ModuleCheckError) as info:
        check(module, world)
    return " | ".join(info.value.problems)


def robot():
    return ModelRobot(ModelWorld(beta=90.0, uncertainty=0.05))


def test_a_well_behaved_minimal_module_passes():
    assert check(Pinger(robot()), ModelWorld(beta=90.0, uncertainty=0.05)).reports


def test_a_module_reaching_for_the_true_door_angle_fails():
    class Peeking(Pinger):
        def work(self):
            return ("shut" if self.robot.beta < 60 else "up"), {}

    with pytest.raises(AttributeError):
        robot().beta  # noqa: B018 - the truth is not there
    assert "granted() raised AttributeError" in problems(Peeking(robot()))


def test_a_pybullet_module_reaching_for_the_true_pose_or_door_angle_fails():
    from sensorplan.sim.robot import Robot
    from sensorplan.sim.world import World

    with World.at_door(45.0, 0.05, seed=0) as world:
        view = Robot(world)
        assert view.belief is world.belief and view.doorway == world.doorway
        for truth in ("pose", "beta", "door", "rng", "client", "set_door"):
            with pytest.raises(AttributeError):
                getattr(view, truth)
        with pytest.raises(AttributeError):
            view.pose = world.pose  # nor can a module give itself one


@pytest.mark.parametrize("broken, expected", [
    ("raises", "granted() raised RuntimeError: boom"),
    ("foreign", "a request for a model that is not its own: pinger asked for 'finder_sonars'"),
    ("silent", "no report by its deadline"),
    ("twice", "reported twice on grant"),
    ("after_stop", "asked for 'pinger_sonars' after stop"),
    ("bad_report", "a report its model does not have: 'maybe' is not one of shut, up"),
    ("bad_change", "'door_angle' is not a state variable of the world (uncertainty, heading_uncertainty)"),
    ("late", "past its deadline"),
    # Behind check_module's deadline a module's line is a copy with no way to post in another's name.
    ("impostor", "granted() raised AttributeError: '_Line' object has no attribute '_post'"),
    ("junk", "granted() raised AttributeError: '_Line' object has no attribute '_post'"),
    ("flood", "granted() raised RuntimeError: more than 10000 messages in one call"),
    ("exits", "granted() raised SystemExit"),
    ("generator_exit", "granted() raised GeneratorExit"),
    ("nan_delay", "granted() raised ValueError: a message's delay must be from 0 to"),
    ("huge_time", "pinger_sonars: sonars for 1e+308 seconds; expected 1e-06 to 86400"),
    ("tiny_time", "pinger_sonars: sonars for 1e-300 seconds; expected 1e-06 to 86400"),
    ("shifty_report", "a report its model does not have: 'maybe' is not one of shut, up"),
])
def test_a_module_that_breaks_the_protocol_is_caught(broken, expected):
    class Always(str):
        def __eq__(self, other):
            return True

        __hash__ = str.__hash__

    class Broken(Pinger):
        def granted(self, grant, link):
            if broken == "raises":
                raise RuntimeError("boom")
            if broken == "exits":
                raise SystemExit(0)
            if broken == "generator_exit":
                raise GeneratorExit
            if broken == "nan_delay":
                link.report(grant, "up", float("nan"))
                return
            if broken in ("huge_time", "tiny_time"):
                link.request(Request("pinger_sonars", {"sonars": 1e308 if broken == "huge_time" else 1e-300}))
                return
            if broken == "shifty_report":
                link.report(grant, Always("maybe"), grant.duration)
                return
            if broken == "silent":
                return
            if broken == "twice":
                link.report(grant, "up", grant.duration)
                link.report(grant, "up", grant.duration + 1)
                return
            if broken == "bad_report":
                link.report(grant, "maybe", grant.duration)
                return
            if broken == "bad_change":
                link.report(grant, "up", grant.duration, {"door_angle": 3.0})
                return
            if broken == "late":
                link.report(grant, "up", 15.0)  # the deadline is 3 x 1 s + 10 s
                return
            if broken == "impostor":
                link._post(0.1, Requested("finder", Request("finder_sonars", {"vehicle": 1.0})))
                return
            if broken == "junk":
                link._post(0.1, "hello")
                return
            if broken == "flood":
                for k in range(20_000):
                    link.request(Request("pinger_sonars", {"sonars": 1.0}), 0.001 * k)
                return
            super().granted(grant, link)

        def start(self, link):
            if broken == "foreign":
                link.request(Request("finder_sonars", {"vehicle": 1.0}))
            super().start(link)

        def stop(self, link):
            super().stop(link)
            if broken == "after_stop":
                link.request(Request("pinger_sonars", {"sonars": 1.0}), 1.0)

    assert expected in problems(Broken(robot()))


def test_a_module_whose_name_raises_is_refused_not_crashed_on():
    class Nameless(Pinger):
        @property
        def name(self):
            raise SystemExit("no name")

    assert problems(Nameless(robot())) == "reading its name raised SystemExit"


def test_a_module_with_a_wrong_name_or_missing_methods_is_refused_before_it_runs():
    class Nameless:
        name = "door_opener"

    text = problems(Nameless())
    assert "'door_opener' is not a module of task 'door_traverser' (finder, beta_est, pinger)" in text
    assert "has no start, granted, rejected, preempted, updated, stop methods" in text


def test_a_module_that_never_asks_is_told_to_be_checked_where_it_wants_sensors():
    world = ModelWorld(beta=90.0, uncertainty=0.4)  # the pinger's beam cannot clear the posts
    assert "asked for no sensors after start" in problems(world.modules()[2], world)
