"""The Python module: observations as numpy arrays, the executor and the judge of the CLI."""
import os

import numpy as np
import pytest

import simip

SRC = os.environ.get("SIMIP_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SCENE = os.path.join(SRC, "scenes", "three_objects.json")


@pytest.fixture(scope="module")
def env():
    return simip.Env(SCENE)


def test_observation_is_numpy_arrays_of_the_top_view(env):
    obs = env.reset()
    assert obs["rgb"].shape == (768, 1024, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (768, 1024) and obs["depth"].dtype == np.float32
    assert obs["instance"].dtype == np.uint16
    # The table is about 1 m below the top camera; every object id has a name.
    assert 0.9 < float(np.median(obs["depth"])) < 1.1
    ids = set(np.unique(obs["instance"])) - {0}
    assert ids and ids <= set(obs["names"].keys())
    assert len(obs["camera"]["K"]) == 3 and len(obs["camera"]["X_WC"]) == 4


def test_plan_then_step_packs_the_scene_as_simip_run_does(env):
    env.reset()
    before = env.judge()
    assert not before["all_packed"]
    plan = env.plan("simip")
    assert plan["status"] == "solved" and plan["steps"]
    info = None
    for step in plan["steps"]:
        obs, info = env.step(step)
        assert info["grasped"] == step["object"]
    assert env.steps == len(plan["steps"])
    run = simip.run(SCENE, "simip")
    assert info["judge"]["all_packed"] == run["executed_success"]
    assert info["judge"]["objects_packed"] == run["objects_packed_count"]


def test_same_seed_same_pixels():
    a = simip.Env("", seed=7).observation()
    b = simip.Env("", seed=7).observation()
    c = simip.Env("", seed=8).observation()
    assert np.array_equal(a["rgb"], b["rgb"])
    assert not np.array_equal(a["rgb"], c["rgb"])


def test_a_grasp_where_nothing_is_moves_nothing(env):
    env.reset()
    before = env.observation()["rgb"]
    obs, info = env.step({"grasp_world": [0.45, 0.35, 0.0], "place_gripper_world": [0, 0, 0.005]})
    assert info["grasped"] is None
    assert np.array_equal(obs["rgb"], before)


def test_bad_input_is_a_clear_error(env):
    with pytest.raises(ValueError, match="grasp_world"):
        env.step({"place_gripper_world": [0, 0, 0]})
    # What `simip execute` refuses, step() refuses: a misspelt key, a plan without the
    # gripper's target.
    with pytest.raises(ValueError, match="objekt"):
        env.step({"grasp_world": [0, 0, 0], "place_gripper_world": [0, 0, 0], "objekt": "x"})
    with pytest.raises(ValueError, match="place_gripper_world"):
        env.step({"grasp_world": [0, 0, 0], "place_world": [0, 0, 0]})
    with pytest.raises(ValueError, match="no_such_scene.json"):
        simip.Env("no_such_scene.json")
    with pytest.raises(ValueError, match="unknown method"):
        env.plan("telepathy")
