"""``BatchedEnv``: B independent worlds of one scenario, stepped together in one compiled call
(swarmnav.envs.stepping), with numpy arrays of shape ``(B, N, ...)`` in and out. The PettingZoo and
Gymnasium environments (swarmnav.envs.parallel, swarmnav.envs.single) are views of it.

Episode ``k`` of world ``b`` flies seed ``seed + b + k B`` (``seed``: reset's, else the scenario's),
so that the same seeds give the same worlds, bit for bit, whatever else runs."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from pydantic import ValidationError

from swarmnav.controllers.base import CompiledController
from swarmnav.controllers.registry import make_controller
from swarmnav.core.jit import drone_split
from swarmnav.core.records import Serial
from swarmnav.envs.layout import ObservationField, observation_fields, row_size
from swarmnav.envs.options import EnvOptions
from swarmnav.envs.rewards import TERMS
from swarmnav.envs.stepping import POLICY_MODES, begin_worlds, step_worlds, world_split
from swarmnav.envs.worlds import EnvWorld, append_world, build_env_world, put_world, world_at, world_list
from swarmnav.errors import ScenarioError, format_validation_error
from swarmnav.scenarios.load import load_scenario
from swarmnav.scenarios.model import Scenario


def env_options(options: EnvOptions | Mapping[str, Any] | None, **more: Any) -> EnvOptions:
    """``options`` (and keyword options) validated.

    Raises:
        ScenarioError: one line per problem, naming the option.
    """
    if isinstance(options, EnvOptions) and not more:
        return options
    data = options.model_dump() if isinstance(options, EnvOptions) else dict(options or {})
    data.update(more)
    try:
        return EnvOptions(**data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, EnvOptions)) from None


class BatchedEnv:
    """B worlds of ``scenario``, each with N drones, stepped together.

    Args:
        scenario: a Scenario, a YAML path or a built-in name.
        num_worlds: B.
        options: :class:`~swarmnav.envs.options.EnvOptions` (or its fields as a mapping or keywords).
        overrides: ``KEY=VALUE`` strings, as ``--set`` takes them.

    Every drone is observed and scored, learner or not; ``learner`` says which drones the actions
    fly (rows of the others are ignored). Arrays returned are new each call.
    """

    def __init__(self, scenario: Scenario | str, num_worlds: int = 1, options: EnvOptions | Mapping | None = None,
                 overrides: Iterable[str] = (), **more: Any) -> None:  # fmt: skip
        self.options = env_options(options, **more)
        scn = load_scenario(scenario, overrides) if overrides or not isinstance(scenario, Scenario) else scenario
        if self.options.duration is not None:
            scn = scn.model_copy(update={"duration": float(self.options.duration)})
        if int(num_worlds) < 1:
            raise ScenarioError([f"num_worlds: must be at least 1, got {num_worlds}"])
        if scn.sensors.obstacle.model != "beams":
            raise ScenarioError([f"sensors.obstacle.model: a learner observes the range beams, not the "
                                 f"{scn.sensors.obstacle.model} model"])  # fmt: skip
        self.scenario = scn
        self.num_worlds = int(num_worlds)
        self.n_drones = n = scn.swarm.count
        learners = range(1, n + 1) if self.options.learners is None else self.options.learners
        bad = [d for d in learners if not 1 <= d <= n]
        if bad:
            raise ScenarioError([f"learners: drone {bad[0]} is not one of the scenario's 1 .. {n}"])
        self.learner = np.zeros(n, np.bool_)
        self.learner[[d - 1 for d in learners]] = True
        name = self.options.controller or scn.controller.name
        if self.learner.all() and self.options.controller is None:
            name = "direct"  # nobody flies it: the cheapest kernel to compile
        self.controller_name = name
        self._controller = self._make_controller(name, scn)
        k = self.options.neighbours
        self.neighbours = min(n - 1, 4) if k is None else k
        beams = scn.sensors.obstacle.beams
        self.fields: tuple[ObservationField, ...] = observation_fields(beams, self.neighbours,
                                                                       scn.sensors.obstacle.range)  # fmt: skip
        self.row_size = row_size(self.fields)
        self.max_speed = float(scn.swarm.drone.max_speed)
        self.policy_modes = POLICY_MODES
        w = self.options.rewards
        self._weights = np.array([getattr(w, term) for term in TERMS], np.float64)
        self._settings = np.array([self.options.modes, (~self.learner).any(), scn.steps, self.neighbours], np.int64)
        self._split = world_split(self.num_worlds)
        self._drones = drone_split(n) if self.num_worlds == 1 else Serial()
        self._base_seed = scn.seed
        self.episodes = np.zeros(self.num_worlds, np.int64)
        self.seeds = np.zeros(self.num_worlds, np.int64)
        self._worlds = None  # a numba typed list of EnvWorld (worlds.world_list)
        self.reward_terms = np.zeros((self.num_worlds, n, len(TERMS)), np.float32)
        self.last_observation = np.zeros((self.num_worlds, n, self.row_size), np.float32)
        # the velocity every drone was commanded in the last step (m/s): the policy's, cut to the
        # drone's limit, or its built-in controller's
        self.commanded = np.zeros((self.num_worlds, n, 2))
        # what the built-in controller would have commanded every drone, the learners too, in the
        # last step (m/s; zeros when every drone learns): an expert's labels, for DAgger
        self.advised = np.zeros((self.num_worlds, n, 2))

    @staticmethod
    def _make_controller(name: str, scn: Scenario) -> CompiledController:
        params = dict(scn.controller.params) if name == scn.controller.name else {}
        controller = make_controller(name, params)
        if not isinstance(controller, CompiledController):
            raise ScenarioError([f"controller: {name} is not a compiled controller; the batched worlds fly "
                                 "built-in (compiled) controllers only"])  # fmt: skip
        return controller

    # --- episodes ---------------------------------------------------------------------------------

    def _seed_of(self, b: int) -> int:
        return int(self._base_seed + b + self.episodes[b] * self.num_worlds)

    def _build(self, b: int) -> EnvWorld:
        self.seeds[b] = self._seed_of(b)
        return build_env_world(self.scenario, int(self.seeds[b]), self._controller, self.neighbours)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        """Every world starts an episode: with ``seed``, its first of that seed (world b's flies
        ``seed + b``); without, its next (the first reset's without flies the scenario's seed);
        returns the observations ``(B, N, D)`` float32 and an info dict (``seeds``)."""
        if seed is not None:
            self._base_seed = int(seed)
            self.episodes[:] = 0
        elif self._worlds is not None:
            self.episodes += 1
        worlds = world_list(self._build(0))
        for b in range(1, self.num_worlds):
            append_world(worlds, self._build(b))
        self._worlds = worlds
        obs = np.zeros((self.num_worlds, self.n_drones, self.row_size), np.float32)
        begin_worlds(self._drones, worlds, np.arange(self.num_worlds), self.neighbours, obs)
        self.last_observation = obs
        return obs, {"seeds": self.seeds.copy()}

    def step(self, actions: np.ndarray, modes: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """One step of every world.

        Args:
            actions: ``(B, N, 2)`` velocity commands, m/s (a learner's row beyond ``max_speed`` is
                cut to it, keeping its direction; other rows are ignored).
            modes: ``(B, N)`` mode codes below :data:`~swarmnav.envs.stepping.POLICY_MODES`, with
                the option ``modes``.

        Returns:
            ``obs (B, N, D)``, ``reward (B, N)``, ``terminated (B, N)``, ``truncated (B, N)`` and an
            info dict. A world whose episode ended starts its next one at once: its rows of ``obs``
            are the new episode's first, the ended episode's last are in ``info["final_observation"]``
            and ``info["reset"]`` (B,) says which worlds these are.

        Raises:
            ValueError: actions of the wrong shape or not finite, modes out of range, or a built-in
                controller's command that cannot be flown.
        """
        if self._worlds is None:
            raise RuntimeError("call reset() before step()")
        b, n = self.num_worlds, self.n_drones
        velocity = np.asarray(actions, dtype=np.float64)
        if velocity.shape != (b, n, 2):
            raise ValueError(f"actions: expected shape {(b, n, 2)}, got {velocity.shape}")
        if not np.isfinite(velocity[:, self.learner]).all():
            raise ValueError("actions: every learner's velocity must be finite")
        if modes is None:
            if self.options.modes:
                raise ValueError("modes: the option modes is on, so step() needs a (B, N) array of modes")
            mode_codes = np.zeros((b, n), np.int64)
        else:
            mode_codes = np.asarray(modes).astype(np.int64)
            if mode_codes.shape != (b, n):
                raise ValueError(f"modes: expected shape {(b, n)}, got {mode_codes.shape}")
            used = mode_codes[:, self.learner]
            if used.size and (used.min() < 0 or used.max() >= POLICY_MODES):
                raise ValueError(f"modes: a learner's mode must be 0 .. {POLICY_MODES - 1}")
        obs = np.zeros((b, n, self.row_size), np.float32)
        reward = np.zeros((b, n), np.float32)
        terms = np.zeros((b, n, len(TERMS)), np.float32)
        terminated = np.zeros((b, n), np.bool_)
        truncated = np.zeros((b, n), np.bool_)
        done = np.zeros(b, np.bool_)
        commanded, advised = np.zeros((b, n, 2)), np.zeros((b, n, 2))
        step_worlds(self._split, self._drones, self._worlds, velocity, mode_codes, self.learner, self._settings,
                    self._weights, obs, reward, terms, terminated, truncated, commanded, advised, done)  # fmt: skip
        self.reward_terms = terms
        self.commanded, self.advised = commanded, advised
        info: dict[str, Any] = {"reset": done}
        if done.any():
            self._check_errors(done)
            info["final_observation"] = obs[done].copy()
            self._restart(np.flatnonzero(done), obs)
        self.last_observation = obs
        return obs, reward, terminated, truncated, info

    def _check_errors(self, done: np.ndarray) -> None:
        for b in np.flatnonzero(done):
            world = world_at(self._worlds, int(b))
            bad = int(world.track.error[0])
            if bad >= 0:
                raise ValueError(f"controller {self.controller_name} returned a command that cannot be flown for "
                                 f"drone {bad + 1} in world {b} (seed {self.seeds[b]}) at step "
                                 f"{int(world.track.step[0])}")  # fmt: skip

    def _restart(self, which: np.ndarray, obs: np.ndarray) -> None:
        """The worlds ``which`` start their next episode; their rows of ``obs`` become its first."""
        for b in which.tolist():
            self.episodes[b] += 1
            put_world(self._worlds, b, self._build(b))
        begin_worlds(self._drones, self._worlds, which.astype(np.int64), self.neighbours, obs)

    # --- views ------------------------------------------------------------------------------------

    def world(self, b: int = 0) -> EnvWorld:
        """World ``b``'s records as they are now."""
        if self._worlds is None:
            raise RuntimeError("call reset() first")
        return world_at(self._worlds, int(b))

    @property
    def agents(self) -> list[str]:
        """The learners' names, ``drone_1`` … ``drone_N``."""
        return [f"drone_{i + 1}" for i in np.flatnonzero(self.learner)]

    @property
    def term_names(self) -> tuple[str, ...]:
        return TERMS

    def render(self, b: int = 0) -> np.ndarray:
        """World ``b`` now, drawn as the run's map draws it, as an ``(H, W, 3)`` uint8 array."""
        from swarmnav.envs.render import draw_world

        return draw_world(self.scenario, int(self.seeds[b]), self.world(b))
