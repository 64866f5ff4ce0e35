"""A study of a task whose network is a file: the client reads it once, the workers load that text, and the
study's identity covers it."""

import warnings

from sensorplan.descriptions.loader import load_sources
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.diagram_io import bn_text
from sensorplan.influence.network import ChanceNetwork
from sensorplan.sim.study.episodes import Files

TASK = '''%aa go stop
%%
sensor "eye" { 1 "stime" }
task "t" {
    network "world.bif"
    modules { look }
    actuator_actions { go stop }
    delta = "0.01"
    utilities { U( go , a = x ) = "1" U( go , a = y ) = "-1" U( stop , a = x ) = "0" U( stop , a = y ) = "0" }
}
mmodel "look_eye" { observes { a } asks { eye = 1 } }
'''


def network(p: float) -> str:
    import numpy as np

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bn_text(ChanceNetwork([ChanceVariable.root("a", ("x", "y"), np.array([p, 1 - p]))]), "bif")


def test_the_workers_load_the_network_text_the_client_read_and_the_digest_covers_it(tmp_path):
    (tmp_path / "t.desc").write_text(TASK)
    (tmp_path / "world.bif").write_text(network(0.3))
    files = Files.of([str(tmp_path / "t.desc")], False)
    (tmp_path / "world.bif").write_text(network(0.9))  # changed after the client read it
    loaded = load_sources(files.sources, files.trusted, dict(files.networks))
    assert loaded.tasks["t"].tables["a"].cpt.tolist() == [0.3, 0.7]
    (tmp_path / "world.bif").unlink()  # and gone: the workers never look
    assert files.load().tasks["t"].tables["a"].cpt.tolist() == [0.3, 0.7]
    (tmp_path / "world.bif").write_text(network(0.9))
    again = Files.of([str(tmp_path / "t.desc")], False)
    assert again.digest != files.digest  # a study of the new network is another study


def test_files_without_a_network_keep_the_digest_of_their_texts(tmp_path):
    from sensorplan.descriptions.loader import library_files
    from sensorplan.descriptions.source import texts_digest

    files = Files.of([str(p) for p in library_files("lottery")], False)
    assert files.networks == () and files.digest == texts_digest(files.sources)
