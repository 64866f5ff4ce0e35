"""A study's episodes, seeds and keys, and the Saltelli design of its perturbed parameters."""

from hypothesis import given, strategies as st

from sensorplan.sim.study.design import Perturbation, StudyDesign, episode_key, spec_key


def test_episode_k_of_a_cell_uses_seed_s_plus_k_for_every_cell_and_point():
    d = StudyDesign("model", (5.0, 45.0), (0.05, 0.4), runs=4, seed=100,
                    perturbations=(Perturbation("delta", 0.01, 0.2),), samples=2)
    episodes = list(d.episodes())
    assert len(episodes) == d.size() == 2 * 3 * 2 * 2 * 4
    for b in (5.0, 45.0):
        for u in (0.05, 0.4):
            seeds = [e.seed for e in episodes if (e.beta, e.uncertainty) == (b, u)]
            assert seeds == [100, 101, 102, 103] * 6


def test_a_saltelli_sample_has_k_times_d_plus_2_points_inside_the_bounds():
    d = StudyDesign("model", (5.0,), (0.05,), 1, 3,
                    (Perturbation("delta", 0.01, 0.2), Perturbation("U(go, door_closed)", -60.0, 30.0)), samples=8)
    sample = d.sample()
    assert sample.shape == (8 * 4, 2)
    assert ((sample[:, 0] >= 0.01) & (sample[:, 0] <= 0.2)).all()
    assert ((sample[:, 1] >= -60) & (sample[:, 1] <= 30)).all()
    assert (d.sample() == sample).all()  # the same seed, the same sample


def test_keys_differ_with_every_input_and_not_with_the_runner():
    base = episode_key("model", "f", 5.0, 0.05, 3, (0.1,))
    assert base == episode_key("model", "f", 5.0, 0.05, 3, (0.1,))
    others = {episode_key("sim", "f", 5.0, 0.05, 3, (0.1,)), episode_key("model", "g", 5.0, 0.05, 3, (0.1,)),
              episode_key("model", "f", 5.000000001, 0.05, 3, (0.1,)), episode_key("model", "f", 5.0, 0.05, 4, (0.1,)),
              episode_key("model", "f", 5.0, 0.05, 3, (0.1 + 1e-17 + 2e-17,)), episode_key("model", "f", 5.0, 0.05, 3, ())}
    assert base not in others


@given(st.floats(0, 180), st.floats(0, 100), st.integers(0, 2**31), st.lists(st.floats(-1e6, 1e6), max_size=3))
def test_a_key_is_a_function_of_the_row_values_it_is_read_back_from(beta, uncertainty, seed, values):
    d = StudyDesign("model", (beta,), (uncertainty,), 1, seed)
    spec = next(d.episodes())
    assert spec_key(spec, "model", "x") == episode_key("model", "x", float(beta), float(uncertainty), seed, [])
    assert len(episode_key("model", "x", beta, uncertainty, seed, values)) == 64


def test_shared_pybullet_scenes_reuse_the_processs_one_connection():
    from sensorplan.sim.world import World

    first = World.at_door(45.0, 0.1, seed=1, shared=True)
    first.close()
    second = World.at_door(90.0, 0.3, seed=2, shared=True)
    try:
        assert second.client == first.client
        assert second.beta == 90.0 and second.position_error() >= 0.0
    finally:
        second.close()
    own = World.at_door(45.0, 0.1, seed=1)
    try:
        assert own.client != second.client  # a world of its own has its own connection
    finally:
        own.close()


@given(st.sampled_from(["model", "sim", 'a "quoted" world']), st.text(max_size=20),
       st.floats(allow_nan=False), st.floats(allow_nan=False), st.integers(0, 2 ** 40),
       st.lists(st.floats(allow_nan=False), max_size=4))
def test_an_episode_key_is_the_hash_of_its_inputs_json_as_folders_written_before_hold_it(
        world, digest, beta, uncertainty, seed, values):
    import hashlib
    import json

    text = json.dumps([world, digest, float(beta).hex(), float(uncertainty).hex(), seed, [v.hex() for v in values]])
    assert episode_key(world, digest, beta, uncertainty, seed, values) == hashlib.sha256(text.encode()).hexdigest()
