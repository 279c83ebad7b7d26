"""Learning environments over batched worlds (docs/envs.md).

- :class:`~swarmnav.envs.batched.BatchedEnv`: B worlds of a scenario stepped in one compiled call,
  numpy arrays ``(B, N, ...)`` in and out (needs nothing beyond swarmnav);
- :func:`parallel_env`: a PettingZoo ``ParallelEnv``, its agents ``drone_1`` … ``drone_N``;
- :class:`DroneEnv`, :class:`DroneVectorEnv`: Gymnasium views training one drone beside built-in
  controllers (registered as ``swarmnav/Drone-v0``).

PettingZoo and Gymnasium come with the ``rl`` extra: ``pip install 'swarmnav[rl]'``.
"""

from __future__ import annotations

from typing import Any

from swarmnav.envs.batched import BatchedEnv
from swarmnav.envs.options import EnvOptions, RewardWeights
from swarmnav.envs.rewards import TERMS

_EXTRA = {"parallel_env": "parallel", "SwarmParallelEnv": "parallel", "DroneEnv": "single", "DroneVectorEnv": "single"}


def __getattr__(name: str) -> Any:
    if name not in _EXTRA:
        raise AttributeError(f"module 'swarmnav.envs' has no attribute {name!r}")
    try:
        module = __import__(f"swarmnav.envs.{_EXTRA[name]}", fromlist=[name])
    except ImportError as exc:
        raise ImportError(f"swarmnav.envs.{name} needs the rl extra: pip install 'swarmnav[rl]' ({exc})") from None
    return getattr(module, name)


def _register() -> None:
    try:
        import gymnasium
    except ImportError:
        return
    if "swarmnav/Drone-v0" not in gymnasium.registry:
        gymnasium.register("swarmnav/Drone-v0", entry_point="swarmnav.envs.single:DroneEnv",
                           vector_entry_point="swarmnav.envs.single:DroneVectorEnv")  # fmt: skip


_register()

__all__ = ["BatchedEnv", "EnvOptions", "RewardWeights", "TERMS", "parallel_env", "SwarmParallelEnv", "DroneEnv",
           "DroneVectorEnv"]  # fmt: skip
