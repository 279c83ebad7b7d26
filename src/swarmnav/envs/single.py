"""Gymnasium views of a :class:`~swarmnav.envs.batched.BatchedEnv` that train one drone while the
others fly a built-in controller: :class:`DroneEnv` (one world, ``gymnasium.Env``) and
:class:`DroneVectorEnv` (B worlds, ``gymnasium.vector.VectorEnv``, reset in the same step)."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from swarmnav.envs.batched import BatchedEnv
from swarmnav.envs.spaces import action_space, observation_of, observation_space, split_action
from swarmnav.scenarios.model import Scenario


def _one_learner(drone: int, options: dict) -> dict:
    if "learners" in options:
        raise ValueError("learners: a one-drone environment names its drone with `drone`")
    return {**options, "learners": [int(drone)]}


class DroneEnv(gymnasium.Env):
    """Drone ``drone`` (1-based) of ``scenario`` learns; the others fly ``controller`` (the
    scenario's by default). Options: :class:`~swarmnav.envs.options.EnvOptions`."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, scenario: Scenario | str = "paper", drone: int = 1, render_mode: str | None = None,
                 **options: Any) -> None:  # fmt: skip
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: one of None, 'rgb_array'; got {render_mode!r}")
        self.batched = BatchedEnv(scenario, 1, **_one_learner(drone, options))
        self.render_mode = render_mode
        self.drone = int(drone)
        self._row = self.drone - 1
        self.observation_space = observation_space(self.batched)
        self.action_space = action_space(self.batched)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.batched.scenario.dt)}
        self._velocity = np.zeros((1, self.batched.n_drones, 2))
        self._modes = np.zeros((1, self.batched.n_drones), np.int64)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        obs, info = self.batched.reset(seed)
        return observation_of(self.batched, obs[0, self._row]), {"seed": int(info["seeds"][0])}

    def step(self, action) -> tuple[Any, float, bool, bool, dict]:
        self._velocity[0, self._row], self._modes[0, self._row] = split_action(self.batched, action)
        obs, reward, terminated, truncated, info = self.batched.step(
            self._velocity, self._modes if self.batched.options.modes else None)  # fmt: skip
        rows = info["final_observation"][0] if info["reset"][0] else obs[0]
        terms = dict(zip(self.batched.term_names, self.batched.reward_terms[0, self._row].tolist(), strict=True))
        return (observation_of(self.batched, rows[self._row]), float(reward[0, self._row]),
                bool(terminated[0, self._row]), bool(truncated[0, self._row]), {"reward_terms": terms})  # fmt: skip

    def render(self) -> np.ndarray | None:
        return None if self.render_mode is None else self.batched.render(0)


class DroneVectorEnv(VectorEnv):
    """``num_envs`` worlds of ``scenario``, drone ``drone`` learning in each, stepped together; a
    world whose episode ends starts the next in the same step (its last observation in
    ``infos["final_obs"]``, masked by ``infos["_final_obs"]``)."""

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, scenario: Scenario | str = "paper", num_envs: int = 8, drone: int = 1,
                 render_mode: str | None = None, **options: Any) -> None:  # fmt: skip
        self.batched = BatchedEnv(scenario, num_envs, **_one_learner(drone, options))
        if self.batched.options.observation != "flat" or self.batched.options.modes:
            raise ValueError("observation, modes: the vector environment takes flat observations and velocity actions")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self._row = int(drone) - 1
        self.single_observation_space = observation_space(self.batched)
        self.single_action_space = action_space(self.batched)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._velocity = np.zeros((self.num_envs, self.batched.n_drones, 2))

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        if isinstance(seed, list | tuple):
            seed = seed[0]
        obs, info = self.batched.reset(seed)
        return obs[:, self._row].copy(), {"seed": info["seeds"]}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 2):
            raise ValueError(f"actions: expected shape {(self.num_envs, 2)}, got {actions.shape}")
        self._velocity[:, self._row] = actions
        obs, reward, terminated, truncated, info = self.batched.step(self._velocity)
        infos: dict[str, Any] = {}
        if info["reset"].any():
            final = np.zeros_like(obs[:, self._row])
            final[info["reset"]] = info["final_observation"][:, self._row]
            infos = {"final_obs": final, "_final_obs": info["reset"].copy()}
        return (obs[:, self._row].copy(), reward[:, self._row].astype(np.float64), terminated[:, self._row].copy(),
                truncated[:, self._row].copy(), infos)  # fmt: skip

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            return None
        return tuple(self.batched.render(b) for b in range(self.num_envs))
