"""What a learning environment is asked for: which drones learn, what they observe and act, and the
weights of the reward's terms (docs/envs.md). Unknown names and NaN are refused, naming the field."""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field

from swarmnav.scenarios.model import Strict as ScenarioStrict


class Strict(ScenarioStrict):
    """A scenario model's strictness, frozen: an environment reads its options once, when it is made."""

    model_config = ConfigDict(**ScenarioStrict.model_config, frozen=True)


class RewardWeights(Strict):
    """Each term's weight; a drone's reward is their weighted sum (docs/envs.md, Rewards)."""

    progress: float = Field(1.0, description="per metre the step's move took the drone toward its target")
    formation: float = Field(0.2, description="per metre of slot error, per second (followers only)")
    clearance: float = Field(1.0, description="per second spent fully inside the safe distance, pro rata")
    contact: float = Field(10.0, description="per contact begun with an obstacle or a drone")
    energy: float = Field(0.05, description="per kJ the drone spent")
    arrival: float = Field(10.0, description="once, on the step the drone arrives")


class EnvOptions(Strict):
    """The options of :class:`~swarmnav.envs.batched.BatchedEnv` and the environments over it."""

    learners: list[int] | None = Field(
        None, description="1-based ids of the drones the policy flies; the others fly `controller` (default: all)"
    )
    controller: str | None = Field(
        None, description="the built-in controller of the drones that do not learn (default: the scenario's)"
    )
    neighbours: int | None = Field(
        None, ge=0, le=32, description="K, the nearest drones heard in an observation (default: min(N - 1, 4))"
    )
    observation: Literal["flat", "dict"] = Field("flat", description="one Box per drone, or a Dict of its fields")
    modes: bool = Field(False, description="the action holds the paper's mode too, as a Discrete")
    rewards: RewardWeights = RewardWeights()
    duration: float | None = Field(None, gt=0, description="s, truncation (default: the scenario's duration)")
