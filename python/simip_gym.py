"""simip as a Gymnasium environment: `simip_gym.PackEnv`, registered as "simip/Pack-v0".

Needs `gymnasium` (not packaged in Debian 12: `pip install gymnasium` into the interpreter the
module was built for) beside the compiled module `simip` (build/python/). It wraps simip.Env:

- observation: a Dict of the top view's arrays (rgb, depth, instance, class, affordance, part)
  exactly as simip.Env gives them; `names` and `camera` are in `info`;
- action: a Dict of gripper poses, as a plan step (docs/protocol.md): `grasp_world`,
  `place_gripper_world`, `place_world` (3 floats each, world metres), `rotate_deg`, `flip`
  (0/1; the roll is about world x) and `release_height_m`;
- reward: the objects newly packed by the step under the strict judge; `terminated` when every
  object is packed, `truncated` after `max_steps` steps;
- an action simip's executor refuses (a value out of range) changes nothing: reward 0, and
  `info["invalid_action"]` says why.
"""
import gymnasium
import numpy as np
from gymnasium import spaces

import simip

IMAGES = ("rgb", "depth", "instance", "class", "affordance", "part")


def _box(description):
    return spaces.Box(low=description["low"], high=description["high"],
                      shape=tuple(description["shape"]), dtype=np.dtype(description["dtype"]))


class PackEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, scene="", seed=0, scale=0.5, max_steps=16, assets=(),
                 render_mode="rgb_array"):
        self._env = simip.Env(scene, seed=seed, scale=scale, max_steps=max_steps,
                              assets=list(assets))
        self.render_mode = render_mode
        described = self._env.observation_space["spaces"]
        self.observation_space = spaces.Dict({k: _box(described[k]) for k in IMAGES})
        point = spaces.Box(low=-10.0, high=10.0, shape=(3,), dtype=np.float64)
        self.action_space = spaces.Dict({
            "grasp_world": point,
            "place_gripper_world": point,
            "place_world": point,
            "rotate_deg": spaces.Box(low=-3600.0, high=3600.0, shape=(), dtype=np.float64),
            "flip": spaces.Discrete(2),
            "release_height_m": spaces.Box(low=0.0, high=0.1, shape=(), dtype=np.float64),
        })
        self._obs = None

    def _split(self, obs, info):
        info = dict(info)
        info["names"] = obs.get("names")
        info["camera"] = obs.get("camera")
        self._obs = {k: obs[k] for k in IMAGES}
        return self._obs, info

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        obs, info = self._env.reset(seed=seed, options=options)
        return self._split(obs, info)

    def step(self, action):
        step = {
            "grasp_world": [float(v) for v in np.asarray(action["grasp_world"])],
            "place_gripper_world": [float(v) for v in np.asarray(action["place_gripper_world"])],
            "place_world": [float(v) for v in np.asarray(action["place_world"])],
            "rotate_deg": float(np.asarray(action["rotate_deg"])),
            "flip": bool(int(action["flip"])),
            "release_height_m": float(np.asarray(action["release_height_m"])),
        }
        if step["flip"]:
            step["flip_axis"] = [1.0, 0.0, 0.0]
        try:
            obs, reward, terminated, truncated, info = self._env.step(step)
        except ValueError as e:  # refused as `simip execute` refuses it: nothing moves
            return self._obs, 0.0, False, False, {"invalid_action": str(e)}
        obs, info = self._split(obs, info)
        return obs, float(reward), bool(terminated), bool(truncated), info

    def render(self):
        return self._env.render()

    def close(self):
        self._env.close()


if "simip/Pack-v0" not in gymnasium.registry:
    gymnasium.register(id="simip/Pack-v0", entry_point="simip_gym:PackEnv")
