"""A sweep's picture: a world state swept is labelled as the probability it is."""

from sensorplan.descriptions import Request, State, load_library
from sensorplan.planner.sweeps import figure, sweep


def test_a_swept_world_state_is_labelled_p_of_it_and_a_state_variable_by_its_name_and_unit():
    d = load_library("lottery")
    points = sweep(d, "lottery", "mood_good", [0.2, 0.5, 0.8], lambda _: [Request("loose", {"phone": 1})],
                   State(), None, "fast")
    (ax,) = figure(points, "mood_good", "lottery", belief=True).axes
    assert ax.get_xlabel() == "P(mood_good)" and ax.get_title().endswith("against P(mood_good)")
    (ax,) = figure(points, "uncertainty", "door_traverser", {"uncertainty": "m"}).axes
    assert ax.get_xlabel() == "uncertainty [m]"
