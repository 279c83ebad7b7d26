"""The engine: one step is observe, decide, integrate, check contacts, arrivals and faults,
record. A controller only ever receives :class:`~swarmnav.controllers.base.Observations`.

The state lives in numpy arrays (one per field, all drones). Each phase of a step is a numba
kernel; the Python loop here strings them together around the controller call and the
recorder, and handles interruption, errors and progress.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from swarmnav.collisions import SLOTS, check_contacts
from swarmnav.controllers import make_controller
from swarmnav.controllers.base import (
    LOST_MODE,
    MODES,
    STUCK_MODE,
    Commands,
    Controller,
    DroneConfig,
    Observations,
)
from swarmnav.drones import ACTIVE, LOST, DroneParams, initial_headings, integrate
from swarmnav.faults import apply_faults, fault_table, queue_links
from swarmnav.geometry import bin_points
from swarmnav.metrics import accumulate, finalize, new_accumulators
from swarmnav.recording import Recorder
from swarmnav.result import Result
from swarmnav.scenarios.load import load_scenario
from swarmnav.scenarios.model import Scenario
from swarmnav.sensors import beam_angles, sense_all
from swarmnav.world import World, build_world

EV_MODE = 0
EV_ARRIVAL = 4
EV_LEADER = 5
EVENT_BUFFER = 65536

# Commands beyond this speed (m/s) are taken as a broken controller, not a fast drone.
ABSURD_SPEED = 1e6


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
        )


@dataclass
class EventBuffer:
    """Events raised inside kernels, drained into dictionaries between steps."""

    step: np.ndarray = field(default_factory=lambda: np.zeros(EVENT_BUFFER, np.int64))
    kind: np.ndarray = field(default_factory=lambda: np.zeros(EVENT_BUFFER, np.int64))
    drone: np.ndarray = field(default_factory=lambda: np.zeros(EVENT_BUFFER, np.int64))
    other: np.ndarray = field(default_factory=lambda: np.zeros(EVENT_BUFFER, np.int64))
    value: np.ndarray = field(default_factory=lambda: np.zeros(EVENT_BUFFER))
    count: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))

    def args(self) -> tuple:
        return self.step, self.kind, self.drone, self.other, self.value, self.count


@njit(cache=True)
def _settle_modes(
    step,
    status,
    cmd_mode,
    cmd_following,
    mode,
    following,
    followed,
    ev_step,
    ev_kind,
    ev_drone,
    ev_other,
    ev_value,
    ev_count,
):
    """Adopt the step's decided modes, raising an event for every switch."""
    for i in range(status.shape[0]):
        if status[i] == ACTIVE:
            new_mode = cmd_mode[i]
            new_following = cmd_following[i] and followed[i] >= 0
        else:
            new_mode = LOST_MODE if status[i] == LOST else STUCK_MODE
            new_following = False
        if new_mode != mode[i]:
            e = ev_count[0]
            if e < ev_step.shape[0]:
                ev_step[e] = step
                ev_kind[e] = EV_MODE
                ev_drone[e] = i
                ev_other[e] = mode[i]
                ev_value[e] = new_mode
            ev_count[0] = e + 1
            mode[i] = new_mode
        if new_following != following[i] and status[i] == ACTIVE:
            e = ev_count[0]
            if e < ev_step.shape[0]:
                ev_step[e] = step
                ev_kind[e] = EV_LEADER
                ev_drone[e] = i
                ev_other[e] = followed[i] if new_following else i
                ev_value[e] = 1.0 if new_following else 0.0
            ev_count[0] = e + 1
        following[i] = new_following


@njit(cache=True)
def _arrivals(
    step,
    pos,
    status,
    destination,
    metric_leader,
    following,
    arrived,
    arrival_step,
    arrival_radius,
    hold_distance,
    ev_step,
    ev_kind,
    ev_drone,
    ev_other,
    ev_value,
    ev_count,
):
    """Mark arrivals (SPEC §3) in queue order; return whether every active drone has arrived."""
    n = pos.shape[0]
    everyone = True
    any_active = False
    for i in range(n):
        if status[i] != ACTIVE:
            continue
        any_active = True
        if not arrived[i]:
            dx = destination[i, 0] - pos[i, 0]
            dy = destination[i, 1] - pos[i, 1]
            near_goal = dx * dx + dy * dy <= arrival_radius * arrival_radius
            j = metric_leader[i]
            if j < 0 or not following[i]:
                reached = near_goal
            else:
                lx = pos[j, 0] - pos[i, 0]
                ly = pos[j, 1] - pos[i, 1]
                reached = arrived[j] and lx * lx + ly * ly <= hold_distance * hold_distance
            if reached:
                arrived[i] = True
                arrival_step[i] = step
                e = ev_count[0]
                if e < ev_step.shape[0]:
                    ev_step[e] = step
                    ev_kind[e] = EV_ARRIVAL
                    ev_drone[e] = i
                    ev_other[e] = j
                    ev_value[e] = 0.0
                ev_count[0] = e + 1
        everyone = everyone and arrived[i]
    return everyone and any_active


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
        """
        scn = self.scenario
        world = build_world(scn, self.seed)
        n = world.spawn.shape[0]
        config = DroneConfig.from_scenario(scn)
        drone = DroneParams.from_spec(scn.swarm.drone)
        sensor = scn.sensors.obstacle
        angles = beam_angles(sensor.beams, sensor.fov)
        state = SwarmState.initial(world, sensor.noise_std)
        base_noise = state.noise_std.copy()
        faults = fault_table(scn)
        events = EventBuffer()
        obstacle_args = world.obstacles.kernel_args()
        nx, ny = world.obstacles.grid_shape
        (gx0, gy0), cell = world.obstacles.grid_origin, world.obstacles.grid_cell
        d_start = np.zeros(nx * ny + 1, np.int64)
        d_items = np.zeros(n, np.int64)
        drone_grid = (gx0, gy0, cell, nx, ny, d_start, d_items)
        ranges = np.full((n, angles.shape[0]), np.inf)
        leader_visible = np.zeros(n, np.bool_)
        leader_position = np.zeros((n, 2))
        leader_velocity = np.zeros((n, 2))
        leader_heading = np.zeros(n)
        obstacle_slots = -np.ones((n, SLOTS), np.int64)
        drone_slots = -np.ones((n, SLOTS), np.int64)
        clearance = np.zeros(n)
        separation = np.zeros(n)
        per_drone, scalars = new_accumulators(n)
        recorder = Recorder(n, scn.steps // self.record_every + 2)
        hold = scn.formation.spacing + scn.formation.tolerance
        self.controller.reset(n, config)
        decision_ns: list[float] = []
        log: list[dict] = []
        status, error = "completed", None
        steps_done = 0
        total = scn.steps
        t_start = time.perf_counter()
        last_progress = t_start
        try:
            for step in range(total):
                if apply_faults(
                    step,
                    *faults,
                    state.status,
                    state.link_up,
                    state.sensor_up,
                    state.noise_std,
                    base_noise,
                    state.velocity,
                    state.speed,
                    *events.args(),
                ):
                    queue_links(
                        state.status,
                        world.designated_leader,
                        scn.formation.reattach,
                        state.followed,
                        state.metric_leader,
                    )
                present = state.status != LOST
                active = state.status == ACTIVE
                bin_points(state.position, present, *drone_grid[:5], d_start, d_items)
                sense_all(
                    step,
                    self.seed,
                    state.position,
                    state.velocity,
                    state.heading,
                    present,
                    active,
                    state.followed,
                    state.link_up,
                    state.sensor_up,
                    state.noise_std,
                    sensor.dropout,
                    angles,
                    sensor.range,
                    scn.sensors.neighbour.range,
                    scn.swarm.drone.width / 2.0,
                    *obstacle_args,
                    *drone_grid,
                    ranges,
                    leader_visible,
                    leader_position,
                    leader_velocity,
                    leader_heading,
                )
                obs = Observations(
                    step * scn.dt,
                    state.position,
                    state.velocity,
                    state.heading,
                    world.destination,
                    leader_visible,
                    leader_position,
                    leader_velocity,
                    leader_heading,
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
                _check_commands(commands, active, step, scn.dt)
                _settle_modes(
                    step,
                    state.status,
                    commands.mode,
                    commands.following,
                    state.mode,
                    state.following,
                    state.followed,
                    *events.args(),
                )
                if step % self.record_every == 0:
                    recorder.record(step * scn.dt, state, world)
                integrate(
                    scn.dt,
                    commands.velocity,
                    active,
                    state.position,
                    state.velocity,
                    state.heading,
                    state.speed,
                    state.energy,
                    state.path_length,
                    drone,
                )
                bin_points(state.position, present, *drone_grid[:5], d_start, d_items)
                min_clear, min_sep, hits_o, hits_d = check_contacts(
                    step + 1,
                    state.position,
                    present,
                    active,
                    scn.swarm.drone.width,
                    *obstacle_args,
                    *drone_grid,
                    obstacle_slots,
                    drone_slots,
                    clearance,
                    separation,
                    *events.args(),
                )
                done = _arrivals(
                    step + 1,
                    state.position,
                    state.status,
                    world.destination,
                    state.metric_leader,
                    state.following,
                    state.arrived,
                    state.arrival_step,
                    scn.arrival_radius,
                    hold,
                    *events.args(),
                )
                accumulate(
                    step + 1,
                    scn.dt,
                    state.position,
                    active,
                    state.metric_leader,
                    scn.formation.spacing,
                    scn.formation.tolerance,
                    per_drone,
                    scalars,
                    min_clear,
                    min_sep,
                    hits_o,
                    hits_d,
                )
                steps_done = step + 1
                if events.count[0] > EVENT_BUFFER // 2:
                    log += _drain(events, scn.dt)
                if done or not active.any():
                    break
                if progress is not None and time.perf_counter() - last_progress > 0.2:
                    last_progress = time.perf_counter()
                    progress(steps_done, total)
        except KeyboardInterrupt:
            status = "interrupted"
        except ControllerFault as exc:
            status, error = "error", str(exc)
        wall = time.perf_counter() - t_start
        recorder.record(steps_done * scn.dt, state, world)
        log += _drain(events, scn.dt)
        if progress is not None:
            progress(steps_done, total)
        metrics = self._metrics(world, state, per_drone, scalars, steps_done, wall, decision_ns, status, error)
        return Result(
            scn.model_copy(update={"seed": self.seed}),
            self.controller.name,
            self.seed,
            metrics,
            recorder.table(),
            log,
            world,
        )

    def _metrics(self, world, state, per_drone, scalars, steps, wall, decision_ns, status, error) -> dict:
        scn = self.scenario
        live = state.status == ACTIVE
        all_arrived = bool(live.any() and state.arrived[live].all())
        last = state.arrival_step[live].max() if all_arrived else -1
        decisions = np.array(decision_ns) / 1000.0
        metrics = {
            "scenario": scn.name,
            "controller": self.controller.name,
            "seed": self.seed,
            "status": status,
            "steps": int(steps),
            "sim_time_s": steps * scn.dt,
            "wall_time_s": wall,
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


def _check_commands(commands: Commands, active: np.ndarray, step: int, dt: float) -> None:
    v = commands.velocity
    bad = active & ~(np.isfinite(v).all(axis=1) & (np.abs(v).max(axis=1) < ABSURD_SPEED))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ControllerFault(
            f"controller returned velocity {v[i].tolist()} for drone {i + 1} at step {step} (t = {step * dt:g} s)"
        )
    mode_ok = (commands.mode >= 0) & (commands.mode < len(MODES))
    if not mode_ok[active].all():
        i = int(np.flatnonzero(active & ~mode_ok)[0])
        raise ControllerFault(f"controller returned mode {commands.mode[i]} for drone {i + 1} at step {step}")


def _drain(events: EventBuffer, dt: float) -> list[dict]:
    from swarmnav.faults import FAULT_KINDS

    count = int(events.count[0])
    if count > EVENT_BUFFER:
        raise RuntimeError("event buffer overflowed between drains")
    out = []
    for e in range(count):
        kind = int(events.kind[e])
        i = int(events.drone[e])
        other = int(events.other[e])
        t = round(int(events.step[e]) * dt, 9)
        if kind == EV_MODE:
            out.append(
                {
                    "t": t,
                    "event": "mode",
                    "drone": i + 1,
                    "from": MODES[other] if other >= 0 else None,
                    "to": MODES[int(events.value[e])],
                }
            )
        elif kind == 1:
            out.append(
                {
                    "t": t,
                    "event": "fault",
                    "drone": i + 1,
                    "kind": FAULT_KINDS[other],
                    "duration_s": round(float(events.value[e]) * dt, 9) or None,
                }
            )
        elif kind == 6:
            out.append({"t": t, "event": "fault_end", "drone": i + 1, "kind": FAULT_KINDS[other]})
        elif kind == 2:
            out.append(
                {
                    "t": t,
                    "event": "obstacle_collision",
                    "drone": i + 1,
                    "obstacle": other,
                    "clearance_m": float(events.value[e]),
                }
            )
        elif kind == 3:
            out.append({"t": t, "event": "drone_collision", "drone": i + 1, "other": other + 1})
        elif kind == EV_ARRIVAL:
            out.append({"t": t, "event": "arrival", "drone": i + 1})
        elif kind == EV_LEADER:
            out.append(
                {
                    "t": t,
                    "event": "leader",
                    "drone": i + 1,
                    "leader": other + 1,
                    "following": bool(events.value[e]),
                }
            )
    events.count[0] = 0
    return out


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
