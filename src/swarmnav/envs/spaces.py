"""The Gymnasium spaces of a drone of a :class:`~swarmnav.envs.batched.BatchedEnv`: its observation
(a flat Box, or a Dict of its fields) and its action (a velocity Box, with a Discrete mode if asked)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from swarmnav.envs.batched import BatchedEnv
from swarmnav.envs.layout import bounds, split_row


def observation_space(env: BatchedEnv) -> spaces.Space:
    low, high = bounds(env.fields)
    if env.options.observation == "flat":
        return spaces.Box(low, high, dtype=np.float32)
    parts = split_row(env.fields, np.stack([low, high]), env.neighbours)
    return spaces.Dict({name: spaces.Box(part[0], part[1], dtype=np.float32) for name, part in parts.items()})


def action_space(env: BatchedEnv) -> spaces.Space:
    velocity = spaces.Box(-env.max_speed, env.max_speed, shape=(2,), dtype=np.float32)
    if not env.options.modes:
        return velocity
    return spaces.Dict({"velocity": velocity, "mode": spaces.Discrete(env.policy_modes)})


def observation_of(env: BatchedEnv, row: np.ndarray) -> np.ndarray | dict[str, np.ndarray]:
    """A drone's row (or rows) as its space holds it."""
    if env.options.observation == "flat":
        return row
    return split_row(env.fields, row, env.neighbours)


def split_action(env: BatchedEnv, action) -> tuple[np.ndarray, int]:
    """An action as (velocity (2,), mode code); the mode the engine's default when not asked.

    Raises:
        ValueError: an action that is not of the action space's form.
    """
    if env.options.modes:
        try:
            return np.asarray(action["velocity"], dtype=np.float64).reshape(2), int(action["mode"])
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f"action: expected {{'velocity': (2,), 'mode': int}}, got {action!r}") from exc
    velocity = np.asarray(action, dtype=np.float64)
    if velocity.shape != (2,):
        raise ValueError(f"action: expected a velocity of shape (2,), got shape {velocity.shape}")
    return velocity, 0
