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
    obs, info = env.reset()
    assert "judge" in info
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
    assert plan["nodes"] >= 1 and plan["checks"] >= 1
    info, total, terminated = None, 0, False
    for step in plan["steps"]:
        obs, reward, terminated, truncated, info = env.step(step)
        assert info["grasped"] == step["object"]
        assert not truncated
        total += reward
    assert terminated == info["judge"]["all_packed"]
    # Reward: objects newly packed, so the episode's sum is what the plan packed.
    assert total == info["judge"]["objects_packed"] - before["objects_packed"]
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
    # reset(seed=...) draws the random scene again, as Gymnasium's reset does.
    e = simip.Env("", seed=8)
    obs, _ = e.reset(seed=7)
    assert np.array_equal(obs["rgb"], a["rgb"])
    assert np.array_equal(e.render(), obs["rgb"])


def test_a_grasp_where_nothing_is_moves_nothing(env):
    env.reset()
    before = env.observation()["rgb"]
    obs, reward, terminated, truncated, info = env.step(
        {"grasp_world": [0.45, 0.35, 0.0], "place_gripper_world": [0, 0, 0.005],
         "place_world": [0, 0, 0.005]})
    assert info["grasped"] is None and reward == 0 and not terminated
    assert np.array_equal(obs["rgb"], before)


def test_bad_input_is_a_clear_error(env):
    with pytest.raises(ValueError, match="grasp_world"):
        env.step({"place_gripper_world": [0, 0, 0], "place_world": [0, 0, 0]})
    # What `simip execute` refuses, step() refuses: a misspelt key, a plan without the
    # gripper's target.
    with pytest.raises(ValueError, match="objekt"):
        env.step({"grasp_world": [0, 0, 0], "place_gripper_world": [0, 0, 0],
                  "place_world": [0, 0, 0], "objekt": "x"})
    with pytest.raises(ValueError, match="place_gripper_world"):
        env.step({"grasp_world": [0, 0, 0], "place_world": [0, 0, 0]})
    with pytest.raises(ValueError, match="no_such_scene.json"):
        simip.Env("no_such_scene.json")
    with pytest.raises(ValueError, match="unknown method"):
        env.plan("telepathy")


def test_a_random_agent_loop_as_gymnasium_users_write_it():
    env = simip.Env(SCENE, max_steps=5)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=3)
    episodes, steps = 0, 0
    while episodes < 2:
        ids = [i for i in np.unique(obs["instance"]) if i and obs["names"][int(i)] != "box_a"]
        v, u = np.argwhere(obs["instance"] == rng.choice(ids))[0] if ids else (0, 0)
        d = float(obs["depth"][v, u]) or 1.0
        k = np.array(obs["camera"]["K"])
        x = np.array(obs["camera"]["X_WC"])
        p_c = d * np.linalg.solve(k, [u, v, 1.0])
        grasp = (x[:3, :3] @ p_c + x[:3, 3]).tolist()
        place = [float(rng.uniform(-0.4, 0.0)), float(rng.uniform(-0.1, 0.2)), grasp[2] + 0.01]
        obs, reward, terminated, truncated, info = env.step(
            {"grasp_world": grasp, "place_gripper_world": place, "place_world": place,
             "rotate_deg": float(rng.choice([0, 15, 90]))})
        steps += 1
        assert isinstance(reward, int) and -10 < reward < 10
        if terminated or truncated:
            episodes += 1
            obs, info = env.reset()
    assert steps <= 10
    assert env.action_space["spaces"]["grasp_world"]["shape"] == [3]
    assert env.observation_space["spaces"]["rgb"]["shape"] == [768, 1024, 3]
    env.close()
    with pytest.raises(ValueError, match="closed"):
        env.judge()



def test_your_own_mesh_assets_beside_the_bundled_ones():
    scene = os.path.join(SRC, "scenes", "examples", "mesh_objects.json")
    e = simip.Env(scene, assets=[os.path.join(SRC, "assets", "examples")])
    obs, info = e.reset()
    names = set(obs["names"].values())
    assert {"mug", "tray", "crate", "bottle_1", "bottle_2"} <= names
    plan = e.plan("simip")
    assert plan["status"] == "solved"
    for step in plan["steps"]:
        obs, reward, terminated, truncated, info = e.step(step)
    assert terminated and info["judge"]["all_packed"]
    with pytest.raises(ValueError):
        simip.Env(scene)  # the bundled catalogue alone has no mug
