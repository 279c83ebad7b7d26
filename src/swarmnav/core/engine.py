"""The engine: one step is observe, decide, integrate, check contacts, arrivals and faults,
record. A controller only ever receives :class:`~swarmnav.controllers.base.Observations`.

The state lives in numpy arrays (one per field, all drones). Each phase of a step is a numba
kernel (:mod:`swarmnav.core.stepping`); for the built-in controllers whole chunks of steps run in
compiled code, for any other controller a Python loop strings the phases together around its
``act``. This module handles interruption, errors, progress and the metrics.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import ExitStack

import numpy as np

from swarmnav.codes import ACTIVE, CRASHED, EV_CRASH, LANDED
from swarmnav.controllers.base import Controller
from swarmnav.controllers.cbf import barrier_params, filter_commands
from swarmnav.controllers.registry import is_builtin, make_controller, name_of, runs_in_compiled_loop
from swarmnav.core.collisions import SLOTS, new_contact_memory
from swarmnav.core.drones import new_swarm_state
from swarmnav.core.events import EventLog, new_event_buffer
from swarmnav.core.faults import fault_table, shape_offsets
from swarmnav.core.interrupt import stoppable
from swarmnav.core.jit import drone_split
from swarmnav.core.jitcache import jit_enabled, note_compiled
from swarmnav.core.recording import Recorder
from swarmnav.core.records import (
    Commands,
    Control,
    DroneConfig,
    DroneParams,
    EventBuffer,
    Fleet,
    FormationParams,
    Output,
    Params,
    ReshapeParams,
    Scratch,
    State,
    SwarmState,
    System,
    copy_memory,
)
from swarmnav.core.reshape import new_formation_state
from swarmnav.core.result import Result
from swarmnav.core.shapes import nearest_pair
from swarmnav.core.stepping import (
    ALL_ARRIVED,
    BAD_COMMAND,
    advance,
    advance_uncached,
    bad_command,
    begin_step_from_python,
    finish_step_from_python,
    new_scratch,
    observations_of,
    record,
)
from swarmnav.core.wind import new_wind, wind_params
from swarmnav.core.world import World, WorldError, build_world, drone_grid
from swarmnav.errors import ScenarioError
from swarmnav.metrics.fold import finalize, new_accumulators, squad_metrics
from swarmnav.scenarios.load import load_scenario
from swarmnav.scenarios.model import MAX_NEIGHBOURS, ControllerSpec, Scenario
from swarmnav.sensors.neighbours import neighbour_params, new_channel
from swarmnav.sensors.range import new_sensed, sensor_params

EVENT_BUFFER = 65536
EVENTS_PER_DRONE_STEP = 3 + 2 * SLOTS


class ControllerFault(RuntimeError):
    """A controller returned a command the engine cannot fly."""


def event_capacity(n_drones: int) -> int:
    """Events the buffer holds: drained whenever it is half full, so that one step's events
    always fit in the half left free (a drone raises at most ``EVENTS_PER_DRONE_STEP`` events a
    step: mode, leader, arrival, contacts)."""
    return EVENT_BUFFER + 2 * EVENTS_PER_DRONE_STEP * n_drones


def build_system(scn: Scenario, world: World, seed: int, record_every: int, neighbours_wanted: int = 0) -> System:
    """The static half of a run of ``scn`` in ``world`` with ``seed``, recording every
    ``record_every`` steps; ``neighbours_wanted``: the neighbours the controller asks to hear
    (:mod:`swarmnav.sensors.neighbours`)."""
    n = world.spawn.shape[0]
    params = Params(
        dt=float(scn.dt),
        record_every=int(record_every),
        arrival_radius=float(scn.arrival_radius),
        land_on_arrival=scn.on_arrival == "land",
        crash_on_obstacle=scn.collisions.obstacle == "crash",
        crash_on_drone=scn.collisions.drone == "crash",
        event_limit=event_capacity(n) // 2,
        drone=DroneParams.from_spec(scn.swarm.drone),
        sensor=sensor_params(scn, seed),
        formation=FormationParams(float(scn.formation.spacing), float(scn.formation.tolerance),
                                  bool(scn.formation.reattach), float(scn.safety.collision_radius),
                                  scn.formation.shape == "queue",
                                  float(scn.formation.shape_tolerance or np.nan)),  # fmt: skip
        reshape=reshape_params(scn, world),
        neighbour=neighbour_params(scn, max(neighbours_wanted, _filter_neighbours(scn), _reshape_neighbours(scn))),
        safety_filter=scn.controller.safety_filter == "cbf",
        barrier=barrier_params(scn.controller.safety_params),
        wind=wind_params(scn, seed),
    )
    fleet = Fleet(np.array(world.destination, dtype=np.float64), np.array(world.designated_leader, dtype=np.int64),
                  np.array(world.squad, dtype=np.int64), np.full(n, float(scn.sensors.obstacle.noise_std)),
                  np.array(world.places, dtype=np.float64), np.array(world.column, dtype=np.float64))  # fmt: skip
    return System(world.obstacles, fleet, fault_table(scn), params, DroneConfig.from_scenario(scn))


def reshape_params(scn: Scenario, world: World) -> ReshapeParams:
    """The reshaping of docs/method.md for ``scn``'s shape (that of a full squad): off for a queue
    and for a shape with nothing to either side of its leader."""
    f, r = scn.formation, scn.formation.reshape
    size = scn.squad_size
    p = world.places[:size]
    left, right = float(max(p[:, 1].max(), 0.0)), float(max(-p[:, 1].min(), 0.0))
    nearest = nearest_pair(p) if size > 1 else float(f.spacing)
    hold = r.hold if r.hold is not None else (size - 1) * f.spacing / scn.swarm.drone.cruise_speed
    return ReshapeParams(bool(r.enabled and f.shape != "queue" and left + right > 0.0),
                         float(r.lookahead if r.lookahead is not None else scn.sensors.obstacle.range),
                         float(r.min_spacing), float(hold), float(r.rate), float(scn.dt), left, right, nearest,
                         float(scn.safety.safe_distance + scn.swarm.drone.width / 2.0),
                         float(scn.swarm.drone.width / 2.0))  # fmt: skip


def _reshape_neighbours(scn: Scenario) -> int:
    """The neighbours a squad's head hears to tell its squad-mates from an opening (core/reshape.py)."""
    if scn.formation.shape == "queue" or not scn.formation.reshape.enabled:
        return 0
    return min(scn.squad_size - 1, MAX_NEIGHBOURS)


def _filter_neighbours(scn: Scenario) -> int:
    """The neighbours the safety filter asks to hear (none without one)."""
    if scn.controller.safety_filter is None:
        return 0
    return int(barrier_params(scn.controller.safety_params).max_neighbours)


def new_state(world: World, system: System) -> State:
    """The dynamic half of a run before its first step."""
    n = world.spawn.shape[0]
    fleet, formation, reshape = system.fleet, system.params.formation, system.params.reshape
    sensor = system.params.sensor
    swarm = new_swarm_state(world.spawn, fleet.destination, fleet.designated, fleet.base_noise)
    shape = new_formation_state(n)
    shape_offsets(swarm, fleet, system.params.formation, shape)
    return State(
        swarm=swarm,
        formation=shape,
        sensed=new_sensed(n, sensor.beam_angles.shape[0], system.params.neighbour.max_neighbours, sensor.max_edges,
                          sensor.max_discs),
        contacts=new_contact_memory(n, world.obstacles.count),
        metrics=new_accumulators(n, fleet.squad, fleet.places, fleet.column, formation.tolerance,
                                 None if np.isnan(formation.shape_band) else formation.shape_band,
                                 reshape.hold + 1.0 / reshape.rate),
        drone_grid=drone_grid(world.obstacles, n),
        channel=new_channel(n, system.params.neighbour),
        wind=new_wind(system.params.wind),
    )


# bytes a drone's state, sensing and scratch take (a 1,000-drone fleet: 1.09 kB measured), and
# what one recorded frame takes of a drone (x, y, vx, vy, heading, slot and shape errors and the
# mode, 8 bytes each)
STATE_BYTES_PER_DRONE = 1_100
FRAME_BYTES_PER_DRONE = 64


def memory_needed(scenario: Scenario, record_every: int | None = None) -> int:
    """About how many bytes a run of ``scenario`` holds at once: every drone's state and its
    recorded trajectory (swarmnav.core.recording preallocates the frames of the whole run)."""
    frames = scenario.steps // (record_every or scenario.record_every) + 2
    return scenario.swarm.count * (STATE_BYTES_PER_DRONE + FRAME_BYTES_PER_DRONE * frames)


def available_memory() -> int | None:
    """Bytes this machine can give a run now (``MemAvailable``), or None where it cannot tell."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def refuse_beyond_memory(scenario: Scenario, record_every: int | None = None) -> None:
    """Refuse, before anything is built, a run that cannot fit in this machine's memory.

    Raises:
        WorldError: naming swarm.count, what the run would need and what there is.
    """
    need, have = memory_needed(scenario, record_every), available_memory()
    if have is not None and need > have:
        raise WorldError("swarm.count", f"{scenario.swarm.count:,} drones for {scenario.duration:g} s need about "
                         f"{need / 1e9:.1f} GB (state and recorded trajectory), and this machine has "
                         f"{have / 1e9:.1f} GB available; fewer drones, a shorter duration or a larger "
                         "record_every would fit")  # fmt: skip


def refuse_unsensed(scenario: Scenario, controller: Controller) -> None:
    """Refuse a controller that cannot read the scenario's obstacle sensor (``obstacle_models``).

    Raises:
        ScenarioError: naming sensors.obstacle.model and what the controller reads.
    """
    model = scenario.sensors.obstacle.model
    if model not in controller.obstacle_models:
        raise ScenarioError([f"sensors.obstacle.model: {name_of(controller)} reads the obstacle model "
                             f"{' or '.join(controller.obstacle_models)}, not {model}"])  # fmt: skip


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
        refuse_unsensed(scenario, self.controller)

    def run(self, progress: Callable[[int, int], None] | None = None) -> Result:
        """Simulate until every live drone has arrived or ``duration`` is reached.

        A controller error or Ctrl-C ends the run early; what was recorded is kept and the
        result's ``status`` says how it ended (``completed``, ``error``, ``interrupted``).
        Built-in compiled controllers run in :func:`~swarmnav.core.stepping.advance` (chunks of
        steps in compiled code); any other controller is called from Python every step.
        """
        scn = self.scenario
        refuse_beyond_memory(scn, self.record_every)
        world = build_world(scn, self.seed)
        n = world.spawn.shape[0]
        split = drone_split(n)
        system = build_system(scn, world, self.seed, self.record_every, self.controller.wanted_neighbours)
        state = new_state(world, system)
        beams = (scn.record_beams, scn.sensors.obstacle.beams)
        recorder = Recorder(n, scn.steps // self.record_every + 2, *beams)
        events = new_event_buffer(event_capacity(n))
        self.controller.reset(n, system.config)
        compiled = runs_in_compiled_loop(self.controller)
        builtin = is_builtin(type(self.controller))
        self._advance_loop = advance if builtin else advance_uncached
        decision_ns: list[float] = []
        log = EventLog(scn.dt)
        status, error = "completed", None
        steps_done = 0
        total = scn.steps
        t_start = time.perf_counter()
        control = Control(getattr(self.controller, "kernel_params", None), getattr(self.controller, "memory", None),
                          Commands.empty(n))  # fmt: skip
        scratch = new_scratch(system, state, control) if compiled else new_scratch(system, state, None)
        if compiled:
            self._warm_up(split, system, state, control, Output(events, recorder.buffers()), scratch)
            if builtin:
                note_compiled(self.controller.name, n)
            t_start = time.perf_counter()
        try:
            if compiled:
                run = self._run_compiled
                steps_done = run(split, (system, state, control, scratch), events, recorder, log, decision_ns, progress)
            else:
                steps_done = self._run_stepwise(split, (system, state, scratch), events, recorder, log, decision_ns,
                                                progress)  # fmt: skip
        except KeyboardInterrupt:
            status = "interrupted"
            steps_done = max(steps_done, self._steps_so_far)
        except ControllerFault as exc:
            status, error = "error", str(exc)
            steps_done = max(steps_done, self._steps_so_far)
        wall = time.perf_counter() - t_start
        if recorder.full:
            recorder.grow()
        record(steps_done * scn.dt, state.swarm, state.sensed.ranges, state.metrics.shape.drones, recorder.buffers())
        _drain(events, log)
        if progress is not None and status == "completed":
            progress(steps_done, total)
        metrics = self._metrics(world, state, steps_done, wall, decision_ns, status, error)
        metrics.update(crash_metrics(log, state.swarm, scn.dt))
        ran = scn.model_copy(update={"seed": self.seed}, deep=True)
        # the scenario.yaml of the run names what flew, by a name another process resolves
        ran.controller = ControllerSpec(name=name_of(self.controller), params=self.controller.params.model_dump(),
                                        safety_filter=scn.controller.safety_filter,
                                        safety_params=dict(scn.controller.safety_params))  # fmt: skip
        trajectory, beams = recorder.table(), recorder.beam_table()
        return Result(ran, self.controller.name, self.seed, metrics, trajectory, log, world, beams)

    _steps_so_far = 0

    def _run_stepwise(self, split, records, events, recorder, log, decision_ns, progress) -> int:
        """Any controller, called from Python every step around the same compiled phases;
        ``records`` are the run's (system, state, scratch)."""
        scn = self.scenario
        system, state, all_scratch = records
        sense_scratch, scratch = all_scratch.sensor, all_scratch.step
        total = scn.steps
        last_progress = time.perf_counter()
        steps_done = 0
        with ExitStack() as region:
            for step in range(total):
                if step == 1:  # after the first step, which compiles (or loads) the phases and warms the controller
                    region.enter_context(stoppable())
                self._steps_so_far = step
                begin_step_from_python(split, sense_scratch, step, system, state, events, scratch)
                obs = observations_of(step, system, state, scratch.active)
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
                if system.params.safety_filter:
                    filter_commands(obs, system.params.barrier, commands)
                elapsed = time.perf_counter_ns() - tick
                n_active = int(scratch.active.sum())
                if n_active:
                    decision_ns.append(elapsed / n_active)
                self._check(commands, scratch.active, step)
                done = finish_step_from_python(
                    split, step, system, state, commands, Output(events, recorder.buffers()), scratch
                )
                steps_done = step + 1
                if events.count[0] > system.params.event_limit:
                    _drain(events, log)
                if recorder.full:
                    recorder.grow()
                if done:
                    break
                if progress is not None and time.perf_counter() - last_progress > 0.2:
                    last_progress = time.perf_counter()
                    progress(steps_done, total)
        return steps_done

    def _check(self, commands: Commands, active: np.ndarray, step: int) -> None:
        i = bad_command(commands, active)
        if i >= 0:
            self._steps_so_far = step
            raise ControllerFault(
                f"controller returned velocity {commands.velocity[i].tolist()} (mode {int(commands.mode[i])}) for "
                f"drone {i + 1} at step {step} (t = {step * self.scenario.dt:g} s)"
            )

    def _run_compiled(self, split, records, events, recorder, log, decision_ns, progress) -> int:
        """Chunks of steps in compiled code; between chunks: events, progress, a timing sample.
        ``records`` are the run's (system, state, control, scratch)."""
        system, state, control, scratch = records
        scn = self.scenario
        n = state.swarm.position.shape[0]
        chunk = int(min(256, max(16, 400_000 // max(1, n))))
        step = 0
        total = scn.steps
        with stoppable():  # in a batch, Ctrl-C stops a run here, never in the compile before (swarmnav.core.interrupt)
            while step < total:
                self._steps_so_far = step
                # the recorder's buffers may have grown
                done, why = self._advance(split, step, self._chunk_end(step, chunk, total), records,
                                          Output(events, recorder.buffers()))  # fmt: skip
                step += done
                self._steps_so_far = step
                if why == BAD_COMMAND:
                    self._check(control.commands, state.swarm.status == ACTIVE, step)
                if events.count[0] > system.params.event_limit:
                    _drain(events, log)
                if recorder.full:
                    recorder.grow()
                decision_ns.append(self._time_decision(system, state, control, scratch))
                if why == ALL_ARRIVED:
                    break
                if progress is not None:
                    progress(step, total)
        return step

    def _chunk_end(self, step: int, chunk: int, total: int) -> int:
        """The step at which the compiled chunk that begins at ``step`` ends (swarmnav.experiments.capture
        steps one at a time through its window)."""
        return min(total, step + chunk)

    def _advance(self, split, first, last, records, output) -> tuple[int, int]:
        """Steps ``first`` .. ``last - 1`` in compiled code (:func:`~swarmnav.core.stepping.advance`);
        ``records`` are the run's (system, state, control, scratch)."""
        system, state, control, scratch = records
        return self._advance_loop(split, first, last, system, state, control, output, scratch)

    def _warm_up(self, split, system, state, control, output, scratch) -> None:
        """Compile (or load from cache) advance() with a zero-step call, so that wall_time_s
        measures simulation, not compilation."""
        self._advance_loop(split, 0, 0, system, state, control, output, scratch)
        self._time_decision(system, state, control, scratch)  # loads the kernel as called on its own, too

    def _time_decision(self, system: System, state: State, control: Control, scratch: Scratch) -> float:
        """Wall time of one decision per active drone, sampled on the current observations
        (a copy of the controller's memory, so the run is not disturbed), with the kernel the
        compiled loop calls where the controller has one that works in the run's scratch."""
        active = state.swarm.status == ACTIVE
        count = int(active.sum())
        if count == 0:
            return float("nan")
        memory = copy_memory(control.memory)
        out = Commands.empty(active.shape[0])
        cls = type(self.controller)
        obs = observations_of(0, system, state, active)
        tick = time.perf_counter_ns()
        if cls.scratch_kernel is not None and scratch.decision is not None:
            cls.scratch_kernel(scratch.decision, obs, control.params, memory, out)
        else:
            cls.kernel(obs, control.params, memory, out)
        return (time.perf_counter_ns() - tick) / count

    def _metrics(self, world, state, steps, wall, decision_ns, status, error) -> dict:
        """The ``metrics.json`` mapping (seven parameters: what the run measured and how it ended)."""
        scn = self.scenario
        swarm = state.swarm
        live = (swarm.status == ACTIVE) | (swarm.status == LANDED) | (swarm.status == CRASHED)
        all_arrived = bool(live.any() and swarm.arrived[live].all())
        last = swarm.arrival_step[live].max() if all_arrived else -1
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
            "arrived": int(swarm.arrived[live].sum()),
            "all_arrived": all_arrived,
            "time_to_destination_s": float(last * scn.dt) if all_arrived else None,
            "decision_us_mean": float(decisions.mean()) if decisions.size else None,
            "decision_us_p99": float(np.percentile(decisions, 99)) if decisions.size else None,
        }
        metrics.update(finalize(state.metrics, scn.dt, scn.formation.spacing, swarm.path_length, swarm.energy))
        metrics.update(squad_metrics(state.metrics, scn.dt, metrics["per_drone"], live, swarm.arrival_step,
                                     swarm.arrived))  # fmt: skip
        if error is not None:
            metrics["error"] = error
        return metrics


def crash_metrics(log: EventLog, swarm: SwarmState, dt: float) -> dict:
    """``crashed_drones`` and ``crashes`` of ``metrics.json``: each crash's time, drone, where it
    stays and what it hit."""
    steps, drones, others, _ = log.of_kind(EV_CRASH)
    crashes = []
    for step, i, other in zip(steps.tolist(), drones.tolist(), others.tolist(), strict=True):
        into = {"obstacle": other} if other >= 0 else {"other": -1 - other}
        crashes.append({"t": round(step * dt, 9), "drone": i + 1, "x": float(swarm.position[i, 0]),
                        "y": float(swarm.position[i, 1]), **into})  # fmt: skip
    return {"crashed_drones": len(crashes), "crashes": crashes}


def _drain(events: EventBuffer, log: EventLog) -> None:
    count = int(events.count[0])
    if count > events.step.shape[0]:
        raise RuntimeError("event buffer overflowed between drains")
    log.append(events, count)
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
    """Run a scenario and return its :class:`~swarmnav.core.result.Result`.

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
