"""The PettingZoo ``ParallelEnv`` of a scenario: the B = 1 view of a :class:`~swarmnav.envs.batched.BatchedEnv`,
its learners the agents ``drone_1`` … ``drone_N``. An agent leaves ``agents`` once it has arrived,
crashed or been lost, or at truncation."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from swarmnav.envs.batched import BatchedEnv
from swarmnav.envs.spaces import action_space, observation_of, observation_space, split_action
from swarmnav.scenarios.model import Scenario


class SwarmParallelEnv(ParallelEnv):
    """A scenario's drones as PettingZoo agents (options: :class:`~swarmnav.envs.options.EnvOptions`)."""

    metadata = {"name": "swarmnav_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, scenario: Scenario | str = "open", render_mode: str | None = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: one of None, 'rgb_array'; got {render_mode!r}")
        self.batched = BatchedEnv(scenario, 1, **options)
        if not self.batched.learner.any():
            raise ValueError("learners: a PettingZoo environment needs at least one learning drone")
        self.render_mode = render_mode
        self.possible_agents = self.batched.agents
        self.agents: list[str] = []
        self._row = dict(zip(self.possible_agents, np.flatnonzero(self.batched.learner).tolist(), strict=True))
        self._observation_space = observation_space(self.batched)
        self._action_space = action_space(self.batched)
        self._velocity = np.zeros((1, self.batched.n_drones, 2))
        self._modes = np.zeros((1, self.batched.n_drones), np.int64)

    def observation_space(self, agent: str):
        return self._observation_space

    def action_space(self, agent: str):
        return self._action_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, _ = self.batched.reset(seed)
        self.agents = list(self.possible_agents)
        return self._observations(obs[0]), {a: {} for a in self.agents}

    def _observations(self, rows: np.ndarray) -> dict:
        return {a: observation_of(self.batched, rows[self._row[a]]) for a in self.agents}

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        velocity, modes = self._velocity, self._modes
        velocity[:] = 0.0
        for agent, action in actions.items():
            if agent not in self._row:
                raise ValueError(f"actions: {agent!r} is not one of the agents {self.possible_agents}")
            i = self._row[agent]
            velocity[0, i], modes[0, i] = split_action(self.batched, action)
        obs, reward, terminated, truncated, info = self.batched.step(velocity,
                                                                     modes if self.batched.options.modes else None)
        rows = info["final_observation"][0] if info["reset"][0] else obs[0]
        agents = self.agents
        observations = self._observations(rows)
        rewards = {a: float(reward[0, self._row[a]]) for a in agents}
        terminations = {a: bool(terminated[0, self._row[a]]) for a in agents}
        truncations = {a: bool(truncated[0, self._row[a]]) for a in agents}
        infos = {a: {} for a in agents}
        self.agents = [a for a in agents if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self.batched.render(0)

    def state(self) -> np.ndarray:
        """Every drone's observation row, stacked: what a centralised critic may see."""
        return self.batched.last_observation[0].reshape(-1)

    def close(self) -> None:
        pass


def parallel_env(scenario: Scenario | str = "open", render_mode: str | None = None, **options: Any) -> SwarmParallelEnv:
    """A scenario's drones as a PettingZoo ``ParallelEnv`` (docs/envs.md)."""
    return SwarmParallelEnv(scenario, render_mode, **options)
