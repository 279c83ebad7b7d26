"""The engine: one step is observe, decide, integrate, check contacts, arrivals and faults,
record. A controller only ever receives :class:`~swarmnav.controllers.base.Observations`.

The state lives in numpy arrays (one per field, all drones). Each phase of a step is a numba
kernel (:mod:`swarmnav.stepping`); for the built-in controllers whole chunks of steps run in
compiled code, for any other controller a Python loop strings the phases together around its
``act``. This module handles interruption, errors, progress and the metrics.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from swarmnav.collisions import SLOTS
from swarmnav.controllers import controller_names, make_controller
from swarmnav.controllers.base import Commands, CompiledController, Controller, DroneConfig, Observations
from swarmnav.drones import ACTIVE, DroneParams, initial_headings
from swarmnav.events import EventLog
from swarmnav.faults import fault_table
from swarmnav.geometry import drone_split
from swarmnav.metrics import finalize, new_accumulators
from swarmnav.recording import Recorder
from swarmnav.result import Result
from swarmnav.scenarios.load import load_scenario
from swarmnav.scenarios.model import ControllerSpec, Scenario
from swarmnav.sensors import beam_angles, new_sensor_scratch
from swarmnav.stepping import (
    ALL_ARRIVED,
    BAD_COMMAND,
    COMPILED,
    advance,
    bad_command,
    begin_step,
    finish_step,
    new_step_scratch,
    record,
)
from swarmnav.tiers import jit_enabled, note_compiled
from swarmnav.world import World, build_world, drone_grid

EVENT_BUFFER = 65536
EVENTS_PER_DRONE_STEP = 3 + 2 * SLOTS


class ControllerFault(RuntimeError):
    """A controller returned a command the engine cannot fly."""


@dataclass
class SwarmState:
    """Every drone's dynamic state; row ``i`` is drone ``i + 1``."""

    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    status: np.ndarray
    energy: np.ndarray
    path_length: np.ndarray
    arrived: np.ndarray
    arrival_step: np.ndarray
    mode: np.ndarray
    following: np.ndarray
    followed: np.ndarray
    metric_leader: np.ndarray
    link_up: np.ndarray
    sensor_up: np.ndarray
    noise_std: np.ndarray

    base_noise: np.ndarray | None = None

    def as_tuple(self) -> tuple:
        """The state as the compiled phases take it (see :mod:`swarmnav.stepping`)."""
        return (
            self.position,
            self.velocity,
            self.heading,
            self.speed,
            self.status,
            self.energy,
            self.path_length,
            self.arrived,
            self.arrival_step,
            self.mode,
            self.following,
            self.followed,
            self.metric_leader,
            self.link_up,
            self.sensor_up,
            self.noise_std,
            self.base_noise,
        )

    @classmethod
    def initial(cls, world: World, noise_std: float) -> SwarmState:
        n = world.spawn.shape[0]
        return cls(
            position=world.spawn.copy(),
            velocity=np.zeros((n, 2)),
            heading=initial_headings(world.spawn, world.destination),
            speed=np.zeros(n),
            status=np.full(n, ACTIVE, np.int64),
            energy=np.zeros(n),
            path_length=np.zeros(n),
            arrived=np.zeros(n, np.bool_),
            arrival_step=np.full(n, -1, np.int64),
            mode=np.full(n, -1, np.int64),
            following=np.zeros(n, np.bool_),
            followed=world.designated_leader.copy(),
            metric_leader=world.designated_leader.copy(),
            link_up=np.ones(n, np.bool_),
            sensor_up=np.ones(n, np.bool_),
            noise_std=np.full(n, noise_std),
            base_noise=np.full(n, noise_std),
        )


class EventBuffer:
    """Events raised inside kernels, drained into dictionaries whenever it is half full.

    Sized so that one step's events always fit in the half left free: a drone raises at most
    ``EVENTS_PER_DRONE_STEP`` events a step (mode, leader, arrival, contacts)."""

    def __init__(self, n_drones: int) -> None:
        self.capacity = EVENT_BUFFER + 2 * EVENTS_PER_DRONE_STEP * n_drones
        self.step = np.zeros(self.capacity, np.int64)
        self.kind = np.zeros(self.capacity, np.int64)
        self.drone = np.zeros(self.capacity, np.int64)
        self.other = np.zeros(self.capacity, np.int64)
        self.value = np.zeros(self.capacity)
        self.count = np.zeros(1, np.int64)

    @property
    def limit(self) -> int:
        return self.capacity // 2

    def args(self) -> tuple:
        return self.step, self.kind, self.drone, self.other, self.value, self.count


def _runs_compiled(controller: Controller) -> bool:
    """Whether :func:`~swarmnav.stepping.advance` can run ``controller``: a built-in, not a
    subclass that changes its kernel or how it acts."""
    cls = type(controller)
    if not isinstance(controller, CompiledController) or cls.act is not CompiledController.act:
        return False
    builtin = COMPILED.get(controller.name)
    return builtin is not None and cls.kernel is builtin.kernel and cls.ParamsTuple is builtin.ParamsTuple


class Simulation:
    """One run of a scenario with a controller and a seed, stepped by :meth:`run`.

    Args:
        scenario: a validated scenario.
        controller: a controller instance (default: the scenario's ``controller``).
        seed: the run's seed (default: the scenario's ``seed``).
        record_every: record the trajectory every this many steps (default: the scenario's).
    """

    def __init__(
        self,
        scenario: Scenario,
        controller: Controller | None = None,
        seed: int | None = None,
        record_every: int | None = None,
    ) -> None:
        self.scenario = scenario
        self.seed = scenario.seed if seed is None else int(seed)
        self.controller = controller or make_controller(scenario.controller.name, scenario.controller.params)
        self.record_every = record_every or scenario.record_every

    def run(self, progress: Callable[[int, int], None] | None = None) -> Result:
        """Simulate until every live drone has arrived or ``duration`` is reached.

        A controller error or Ctrl-C ends the run early; what was recorded is kept and the
        result's ``status`` says how it ended (``completed``, ``error``, ``interrupted``).
        Built-in compiled controllers run in :func:`~swarmnav.stepping.advance` (chunks of
        steps in compiled code); any other controller is called from Python every step.
        """
        scn = self.scenario
        world = build_world(scn, self.seed)
        n = world.spawn.shape[0]
        split = drone_split(n)
        config = DroneConfig.from_scenario(scn)
        drone = DroneParams.from_spec(scn.swarm.drone)
        sensor = scn.sensors.obstacle
        angles = beam_angles(sensor.beams, sensor.fov)
        self._angles = angles
        state = SwarmState.initial(world, sensor.noise_std)
        S = state.as_tuple()
        O = world.obstacles.kernel_args()
        G = drone_grid(world.obstacles, n)
        F = fault_table(scn)
        events = EventBuffer(n)
        E = events.args()
        X = (
            np.full((n, angles.shape[0]), np.inf),
            np.zeros(n, np.bool_),
            np.zeros((n, 2)),
            np.zeros((n, 2)),
            np.zeros(n),
        )
        K = (
            -np.ones((n, SLOTS), np.int64),
            -np.ones((n, SLOTS), np.int64),
            np.zeros(n),
            np.zeros(n),
            -np.ones(world.obstacles.count, np.int64),
            -np.ones((n, 2 * SLOTS), np.int64),
        )
        M = new_accumulators(n)
        recorder = Recorder(n, scn.steps // self.record_every + 2)
        sensing = (
            world.designated_leader,
            scn.formation.reattach,
            angles,
            sensor.dropout,
            sensor.range,
            scn.sensors.neighbour.range,
            scn.swarm.drone.width / 2.0,
        )
        finishing = (
            drone,
            world.destination,
            scn.arrival_radius,
            scn.formation.spacing + scn.formation.tolerance,
            scn.formation.spacing,
            scn.formation.tolerance,
            scn.swarm.drone.width,
        )
        self.controller.reset(n, config)
        compiled = _runs_compiled(self.controller)
        decision_ns: list[float] = []
        log = EventLog(scn.dt)
        status, error = "completed", None
        steps_done = 0
        total = scn.steps
        t_start = time.perf_counter()
        last_progress = t_start
        if compiled:
            self._warm_up(split, S, O, G, F, E, X, K, M, recorder, sensing, finishing, config)
            note_compiled(self.controller.name, n)
            t_start = last_progress = time.perf_counter()
        try:
            if compiled:
                steps_done = self._run_compiled(
                    split,
                    S,
                    O,
                    G,
                    F,
                    E,
                    X,
                    K,
                    M,
                    recorder,
                    sensing,
                    finishing,
                    config,
                    events,
                    log,
                    decision_ns,
                    progress,
                )
            else:
                sense_scratch = new_sensor_scratch(angles, world.obstacles.count)
                T = new_step_scratch(n, G[3] * G[4])
                for step in range(total):
                    begin_step(split, sense_scratch, step, self.seed, S, O, G, F, E, X, T, *sensing)
                    active = T[1]
                    ranges, lvis, lpos, lvel, lhead = X
                    obs = Observations(
                        step * scn.dt,
                        state.position,
                        state.velocity,
                        state.heading,
                        world.destination,
                        lvis,
                        lpos,
                        lvel,
                        lhead,
                        ranges,
                        angles,
                        active,
                        config,
                    )
                    tick = time.perf_counter_ns()
                    try:
                        commands = self.controller.act(obs)
                    except (KeyboardInterrupt, ControllerFault):
                        raise
                    except Exception as exc:
                        raise ControllerFault(
                            f"controller {self.controller.name} raised {type(exc).__name__}: {exc} "
                            f"at step {step} (t = {step * scn.dt:g} s)"
                        ) from exc
                    elapsed = time.perf_counter_ns() - tick
                    n_active = int(active.sum())
                    if n_active:
                        decision_ns.append(elapsed / n_active)
                    self._check(commands.velocity, commands.mode, active, step)
                    done = finish_step(
                        split,
                        step,
                        scn.dt,
                        self.record_every,
                        S,
                        O,
                        G,
                        F,
                        E,
                        K,
                        M,
                        recorder.buffers(),
                        T,
                        commands.velocity,
                        commands.mode,
                        commands.following,
                        *finishing,
                    )
                    steps_done = step + 1
                    if events.count[0] > events.limit:
                        _drain(events, log)
                    if recorder.full:
                        recorder.grow()
                    if done:
                        break
                    if progress is not None and time.perf_counter() - last_progress > 0.2:
                        last_progress = time.perf_counter()
                        progress(steps_done, total)
        except KeyboardInterrupt:
            status = "interrupted"
            steps_done = max(steps_done, self._steps_so_far)
        except ControllerFault as exc:
            status, error = "error", str(exc)
            steps_done = max(steps_done, self._steps_so_far)
        wall = time.perf_counter() - t_start
        if recorder.full:
            recorder.grow()
        record(steps_done * scn.dt, S, recorder.buffers())
        _drain(events, log)
        if progress is not None and status == "completed":
            progress(steps_done, total)
        metrics = self._metrics(world, state, *M, steps_done, wall, decision_ns, status, error)
        ran = scn.model_copy(update={"seed": self.seed}, deep=True)
        if self.controller.name in controller_names():
            ran.controller = ControllerSpec(name=self.controller.name, params=self.controller.params.model_dump())
        return Result(ran, self.controller.name, self.seed, metrics, recorder.table(), log, world)

    _steps_so_far = 0

    def _check(self, velocity: np.ndarray, mode: np.ndarray, active: np.ndarray, step: int) -> None:
        i = bad_command(velocity, mode, active)
        if i >= 0:
            self._steps_so_far = step
            raise ControllerFault(
                f"controller returned velocity {velocity[i].tolist()} (mode {int(mode[i])}) for drone {i + 1} "
                f"at step {step} (t = {step * self.scenario.dt:g} s)"
            )

    def _run_compiled(
        self,
        split,
        S,
        O,
        G,
        F,
        E,
        X,
        K,
        M,
        recorder,
        sensing,
        finishing,
        config,
        events,
        log,
        decision_ns,
        progress,
    ) -> int:
        """Chunks of steps in compiled code; between chunks: events, progress, a timing sample."""
        scn = self.scenario
        n = S[0].shape[0]
        out = Commands.empty(n)
        chunk = int(min(256, max(16, 400_000 // max(1, n))))
        step = 0
        total = scn.steps
        while step < total:
            self._steps_so_far = step
            args = self._advance_args(S, O, G, F, E, X, K, M, recorder, sensing, finishing, config, out)
            done, why = advance(split, step, min(total, step + chunk), *args)
            step += done
            self._steps_so_far = step
            if why == BAD_COMMAND:
                self._check(out.velocity, out.mode, S[4] == ACTIVE, step)
            if events.count[0] > events.limit:
                _drain(events, log)
            if recorder.full:
                recorder.grow()
            decision_ns.append(self._time_decision(X, S, config, finishing[1]))
            if why == ALL_ARRIVED:
                break
            if progress is not None:
                progress(step, total)
        return step

    def _warm_up(self, split, S, O, G, F, E, X, K, M, recorder, sensing, finishing, config) -> None:
        """Compile (or load from cache) advance() with a zero-step call, so that wall_time_s
        measures simulation, not compilation."""
        out = Commands.empty(S[0].shape[0])
        args = self._advance_args(S, O, G, F, E, X, K, M, recorder, sensing, finishing, config, out)
        advance(split, 0, 0, *args)
        self._time_decision(X, S, config, finishing[1])  # loads the kernel as called on its own, too

    def _advance_args(self, S, O, G, F, E, X, K, M, recorder, sensing, finishing, config, out) -> tuple:
        """advance()'s arguments after the step range (the recorder's buffers may have grown)."""
        scn = self.scenario
        return (self.controller.kernel_params, self.controller.memory, out.velocity, out.mode, out.following, self.seed,
                scn.dt, self.record_every, S, O, G, F, E, X, K, M, recorder.buffers(), *sensing, finishing[1], config,
                finishing[0], *finishing[2:], E[0].shape[0] // 2)  # fmt: skip

    def _time_decision(self, X, S, config, destination) -> float:
        """Wall time of one decision per active drone, sampled on the current observations
        (a copy of the controller's memory, so the run is not disturbed)."""
        active = S[4] == ACTIVE
        count = int(active.sum())
        if count == 0:
            return float("nan")
        memory = self.controller.memory.copy()
        scratch = Commands.empty(active.shape[0])
        kernel = type(self.controller).kernel
        tick = time.perf_counter_ns()
        ranges, lvis, lpos, lvel, lhead = X
        kernel(
            0.0,
            S[0],
            S[1],
            S[2],
            destination,
            lvis,
            lpos,
            lvel,
            lhead,
            ranges,
            self._angles,
            active,
            config,
            self.controller.kernel_params,
            memory,
            scratch.velocity,
            scratch.mode,
            scratch.following,
        )
        return (time.perf_counter_ns() - tick) / count

    def _metrics(self, world, state, per_drone, scalars, steps, wall, decision_ns, status, error) -> dict:
        scn = self.scenario
        live = state.status == ACTIVE
        all_arrived = bool(live.any() and state.arrived[live].all())
        last = state.arrival_step[live].max() if all_arrived else -1
        decisions = np.array([d for d in decision_ns if np.isfinite(d)]) / 1000.0
        metrics = {
            "scenario": scn.name,
            "controller": self.controller.name,
            "seed": self.seed,
            "status": status,
            "steps": int(steps),
            "sim_time_s": steps * scn.dt,
            "wall_time_s": wall,
            "execution": "compiled" if jit_enabled() else "interpreted",
            "drones": int(world.spawn.shape[0]),
            "obstacles": world.obstacles.count,
            "arrived": int(state.arrived[live].sum()),
            "all_arrived": all_arrived,
            "time_to_destination_s": float(last * scn.dt) if all_arrived else None,
            "decision_us_mean": float(decisions.mean()) if decisions.size else None,
            "decision_us_p99": float(np.percentile(decisions, 99)) if decisions.size else None,
        }
        metrics.update(finalize(per_drone, scalars, scn.dt, scn.formation.spacing, state.path_length, state.energy))
        if error is not None:
            metrics["error"] = error
        return metrics


def _drain(events: EventBuffer, log: EventLog) -> None:
    count = int(events.count[0])
    if count > events.capacity:
        raise RuntimeError("event buffer overflowed between drains")
    log.append(events.args(), count)
    events.count[0] = 0


def simulate(
    scenario: Scenario | str,
    controller: Controller | str | None = None,
    seed: int | None = None,
    *,
    record_every: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    **params,
) -> Result:
    """Run a scenario and return its :class:`~swarmnav.result.Result`.

    Args:
        scenario: a Scenario, a YAML path or a built-in name.
        controller: a Controller instance or a registered name (default: the scenario's).
        seed: the run's seed (default: the scenario's).
        record_every: trajectory recording interval in steps (default: the scenario's).
        progress: called as ``progress(steps_done, steps_total)`` now and then.
        **params: controller parameters when ``controller`` is a name.
    """
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if isinstance(controller, str):
        merged = dict(scn.controller.params) if controller == scn.controller.name else {}
        merged.update(params)
        controller = make_controller(controller, merged)
    elif controller is None and params:
        controller = make_controller(scn.controller.name, {**scn.controller.params, **params})
    return Simulation(scn, controller, seed, record_every).run(progress)


__all__ = ["simulate", "Simulation", "SwarmState", "ControllerFault"]
