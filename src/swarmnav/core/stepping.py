"""One simulation step as compiled phases, and the compiled loop that strings many together.

A step is: faults, then observe (:func:`begin_step`); decide (the controller); then check the
commands, adopt modes, record, integrate, check contacts, arrivals and metrics
(:func:`finish_step`). The engine either calls the phases from Python around any controller,
or, for the built-in compiled controllers, runs :func:`advance`, which does whole chunks of
steps in compiled code with the controller kernel inlined. Both paths call the very same
phase functions, so they give the same trajectory.

The phases take the records of :mod:`swarmnav.core.records`: the static :class:`System`, the
dynamic :class:`State`, the controller's :class:`Control`, what the run leaves behind
(:class:`Output`) and the step's own :class:`StepScratch` (:func:`new_step_scratch`), so that
a step allocates nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from swarmnav.codes import (
    ACTIVE,
    CRASHED,
    CRASHED_MODE,
    EV_ARRIVAL,
    EV_LEADER,
    EV_MODE,
    HOLD_MODE,
    LANDED,
    LANDED_MODE,
    LOST,
    LOST_MODE,
    MODES,
    STUCK_MODE,
)
from swarmnav.controllers.cbf import filter_commands
from swarmnav.core.collisions import SLOTS, contacts, crash_on_contact
from swarmnav.core.drones import move, stop_for_good
from swarmnav.core.events import raise_event
from swarmnav.core.faults import apply_faults, queue_links
from swarmnav.core.geometry import bin_points, norm
from swarmnav.core.jit import borrowing, borrowing_inline, callable_copy, compiled_only, uncached_copy
from swarmnav.core.records import Observations, Parallel, Scene, Scratch, StepScratch
from swarmnav.core.reshape import reshape_formation
from swarmnav.core.wind import blow
from swarmnav.metrics.clearance import MIN_CLEAR, MIN_SEP
from swarmnav.metrics.fold import accumulate, note_fault
from swarmnav.metrics.shape import SHAPE_NOW, SLOT_NOW
from swarmnav.sensors import sense
from swarmnav.sensors.range import new_sensor_scratch

# Commands beyond this speed (m/s) are taken as a broken controller, not a fast drone.
ABSURD_SPEED = 1e6

# advance() is compiled once per controller: the class of the parameter tuple picks the kernel
# (its `controller`, set by CompiledController; see `decide`), so that a run compiles only the
# controller it uses (a controller with the same parameter tuple as another, coaware-literal,
# shares its code)

# why advance() stopped
CHUNK_DONE, ALL_ARRIVED, BAD_COMMAND, EVENTS_FULL = range(4)


def decision_scratch(params, beam_angles):
    """The scratch the built-in controller whose parameter tuple ``params`` is works in (its
    ``new_scratch``), made once per run; None if it has none."""
    cls = type(params).controller
    return None if cls.new_scratch is None else cls.new_scratch(beam_angles)


def decide(split, scratch, obs, control):
    """The decisions of the built-in controller whose parameter tuple ``control.params`` is, on
    the observations ``obs``, into ``control.commands``: its ``parallel_kernel`` when ``split``
    is :class:`~swarmnav.core.records.Parallel` and it has one, else its ``scratch_kernel`` in
    ``scratch`` (from :func:`decision_scratch`) if it has one, else its ``kernel``."""
    cls = type(control.params).controller
    if isinstance(split, Parallel) and cls.parallel_kernel is not None:
        cls.parallel_kernel(split.chunks, obs, control.params, control.memory, control.commands)
    elif scratch is not None and cls.scratch_kernel is not None:
        cls.scratch_kernel(scratch, obs, control.params, control.memory, control.commands)
    else:
        cls.kernel(obs, control.params, control.memory, control.commands)


@overload(decide, inline="always")
def _decide_compiled(split, scratch, obs, control):
    cls = control.types[0].instance_class.controller
    if split.instance_class is Parallel and cls.parallel_kernel is not None:
        parallel_kernel = cls.parallel_kernel

        def impl(split, scratch, obs, control):
            parallel_kernel(split.chunks, obs, control.params, control.memory, control.commands)

    elif cls.scratch_kernel is not None and not isinstance(scratch, types.NoneType):
        scratch_kernel = cls.scratch_kernel

        def impl(split, scratch, obs, control):
            scratch_kernel(scratch, obs, control.params, control.memory, control.commands)

    else:
        kernel = cls.kernel

        def impl(split, scratch, obs, control):
            kernel(obs, control.params, control.memory, control.commands)

    return impl


@njit(cache=True)
def new_step_scratch(drones, cells, squads):
    """A :class:`~swarmnav.core.records.StepScratch` for ``drones`` drones binned into ``cells`` cells,
    in ``squads`` squads."""
    return StepScratch(np.zeros(drones, np.bool_), np.zeros(drones, np.bool_), np.empty(drones, np.int64),
                       np.empty(cells, np.int64), np.empty(SLOTS, np.int64), np.empty(drones),
                       np.zeros(squads, np.int64))  # fmt: skip


@njit(cache=True, inline="always")
def _masks(status, scratch):
    """Fill the scratch's present and active masks from the drones' status; returns them. A
    landed drone is not present: it has left the airspace."""
    present, active = scratch.present, scratch.active
    for i in range(status.shape[0]):
        present[i] = status[i] != LOST and status[i] != LANDED
        active[i] = status[i] == ACTIVE
    return present, active


def observations_of(step, system, state, active):
    """The :class:`~swarmnav.core.records.Observations` of this step: the drones' GPS, their
    destinations and what their sensors returned (views of the state, no copies). The one place
    the record is made from the state: compiled as :func:`observe`, called as it is from Python."""
    swarm, sensed = state.swarm, state.sensed
    return Observations(step * system.params.dt, swarm.position, swarm.velocity, swarm.heading,
                        system.fleet.destination, sensed.leader_visible, sensed.leader_position,
                        sensed.leader_velocity, sensed.leader_heading, sensed.ranges,
                        system.params.sensor.beam_angles, active, system.config, sensed.neighbour_count,
                        sensed.neighbour_id, sensed.neighbour_position, sensed.neighbour_velocity,
                        state.formation.slot_offset, sensed.edge_count, sensed.edges, sensed.disc_count,
                        sensed.discs)  # fmt: skip


observe = njit(cache=True, inline="always")(observations_of)


# begin_step and finish_step borrow (no reference counting): unpacking the records in them then
# costs no reference-count updates, which were a tenth of `paper`'s run time.
@compiled_only
def begin_step(split, sense_scratch, step, system, state, events, scratch):
    """Apply the step's faults, fill the scratch's present and active masks, and sense: the
    observation arrays ``state.sensed`` (sensing split as ``split`` says, in ``sense_scratch``
    from :func:`~swarmnav.sensors.range.new_sensor_scratch`)."""
    swarm = state.swarm
    if apply_faults(step, system.faults, swarm, system.fleet.base_noise, events):
        queue_links(swarm, system.fleet, system.params.formation, state.formation)
    present, active = _masks(swarm.status, scratch)
    bin_points(swarm.position, present, state.drone_grid, scratch.cells, scratch.fill)
    scene = Scene(system.obstacles, state.drone_grid, swarm.position, present)
    sense(split, sense_scratch, step, scene, swarm, present, active, system, state)
    if system.params.reshape.enabled:
        reshape_formation(step, swarm, state.sensed, system.params.sensor.beam_angles, system.params.reshape,
                          state.formation, events)  # fmt: skip


@njit(cache=True, inline="always")
def bad_command(commands, active):
    """The first active drone whose command cannot be flown (non-finite, absurd speed or an
    unknown mode), or -1."""
    velocity, mode = commands.velocity, commands.mode
    for i in range(velocity.shape[0]):
        if not active[i]:
            continue
        vx = velocity[i, 0]
        vy = velocity[i, 1]
        if not (math.isfinite(vx) and math.isfinite(vy)) or abs(vx) >= ABSURD_SPEED or abs(vy) >= ABSURD_SPEED:
            return i
        if mode[i] < 0 or mode[i] >= len(MODES):
            return i
    return -1


@compiled_only
def finish_step(split, step, system, state, commands, output, scratch):
    """Everything after the decision (contact checks split as ``split`` says), with the masks
    :func:`begin_step` left in ``scratch``; returns whether every active drone has arrived (or
    none is left)."""
    params, swarm, events = system.params, state.swarm, output.events
    adopt_modes(step, swarm, commands, params.drone.hold_when_blind, events)
    if step % params.record_every == 0:
        record(step * params.dt, swarm, state.sensed.ranges, state.metrics.shape.drones, output.recording)
    present, active = (
        scratch.present,
        scratch.active,
    )  # begin_step's: only faults change a status, and they came before it
    blow(step, params.dt, params.wind, state.wind)
    move(split, params.dt, commands.velocity, active, swarm, params.drone, state.wind)
    bin_points(swarm.position, present, state.drone_grid, scratch.cells, scratch.fill)
    scene = Scene(system.obstacles, state.drone_grid, swarm.position, present)
    # who reads a clearance: the jam (R_c), the learners' reward (f_s), the least so far (metrics)
    lowest = state.metrics.clearance[MIN_CLEAR] if params.measure else -np.inf
    state.contacts.exact_below[0] = max(params.formation.jam_clearance, system.config.safe_distance, lowest) + 1e-6
    # who reads a separation: the learners' reward (f_s), the least so far (metrics)
    nearest = state.metrics.clearance[MIN_SEP] if params.measure else -np.inf
    state.contacts.apart_below[0] = max(system.config.safe_distance, nearest) + 1e-6
    summary = contacts(split, step + 1, scene, active, params.drone.width, state.contacts, events, scratch.touching)
    if (params.crash_on_obstacle or params.crash_on_drone) and (summary[2] > 0 or summary[3] > 0):
        if crash_on_contact(step + 1, swarm, state.contacts, params.crash_on_obstacle, params.crash_on_drone, events):
            queue_links(swarm, system.fleet, params.formation, state.formation)
    everyone_arrived = arrivals(step + 1, swarm, system.fleet, params, state.formation, scratch.unarrived, events)
    starts = system.faults.start
    for q in range(starts.shape[0]):
        if starts[q] == step:
            note_fault(step, state.metrics.recovery)
    if params.measure:
        accumulate(step + 1, params.dt, swarm, active, params.formation, state.formation, state.metrics, summary,
                   state.contacts.clearance, scratch.error)  # fmt: skip
    return everyone_arrived


@borrowing_inline
def adopt_modes(step, swarm, commands, hold_when_blind, events):
    """Take the decided modes and following flags, an event for every switch. A drone whose range
    sensor is down hovers (the autopilot's failsafe below the controller) when ``hold_when_blind``;
    a drone that no longer flies takes the mode of its status."""
    status, mode, following = swarm.status, swarm.mode, swarm.following
    for i in range(status.shape[0]):
        if status[i] == ACTIVE:
            new_mode = commands.mode[i]
            new_following = commands.following[i] and swarm.followed[i] >= 0
            if not swarm.sensor_up[i] and hold_when_blind:
                commands.velocity[i, 0] = 0.0
                commands.velocity[i, 1] = 0.0
                new_mode = HOLD_MODE
        else:
            new_mode = (LOST_MODE if status[i] == LOST else LANDED_MODE if status[i] == LANDED
                        else CRASHED_MODE if status[i] == CRASHED else STUCK_MODE)  # fmt: skip
            new_following = False
        if new_mode != mode[i]:
            raise_event(events, step, EV_MODE, i, mode[i], new_mode)
            mode[i] = new_mode
        if new_following != following[i] and status[i] == ACTIVE:
            raise_event(events, step, EV_LEADER, i, swarm.followed[i] if new_following else i,
                        1.0 if new_following else 0.0)  # fmt: skip
        following[i] = new_following


@compiled_only
def arrivals(step, swarm, fleet, params, shape, unarrived, events):
    """Mark the drones that arrive at ``step`` (docs/outputs.md): a drone leading itself within
    ``arrival_radius`` of its destination, a follower once its leader has arrived and it holds
    its place within its distance in the shape (``shape.metric_offset``; a queue's ``spacing``)
    plus ``tolerance`` of it. In queue order, so that a whole queue can
    arrive in one step. With ``params.land_on_arrival``, a squad whose every active drone has
    arrived then lands (:func:`land_squads`; ``unarrived``, one per squad, then counts each
    squad's active drones yet to arrive). Returns whether every active drone has arrived (or none is
    left)."""
    status, arrived, pos, destination = swarm.status, swarm.arrived, swarm.position, fleet.destination
    arrival_radius = params.arrival_radius
    tolerance = params.formation.tolerance
    everyone = True
    any_active = False
    landing = params.land_on_arrival
    if landing:
        unarrived[:] = 0
    for i in range(status.shape[0]):
        if status[i] != ACTIVE:
            continue
        any_active = True
        if not arrived[i]:
            dx = destination[i, 0] - pos[i, 0]
            dy = destination[i, 1] - pos[i, 1]
            j = swarm.metric_leader[i]
            if j < 0 or not swarm.following[i]:
                reached = dx * dx + dy * dy <= arrival_radius * arrival_radius
            else:
                lx = pos[j, 0] - pos[i, 0]
                ly = pos[j, 1] - pos[i, 1]
                hold = norm(shape.metric_offset[i, 0], shape.metric_offset[i, 1]) + tolerance
                reached = arrived[j] and lx * lx + ly * ly <= hold * hold
            if reached:
                arrived[i] = True
                swarm.arrival_step[i] = step
                raise_event(events, step, EV_ARRIVAL, i, j, 0.0)
            elif landing:
                unarrived[fleet.squad[i]] += 1
        everyone = everyone and arrived[i]
    if landing and any_active:
        land_squads(swarm, fleet.squad, unarrived)
    return everyone or not any_active


@borrowing_inline
def land_squads(swarm, squad, unarrived):
    """Land every squad whose active drones have all arrived (``unarrived[s] == 0``): each of its
    drones becomes LANDED and stops. The whole squad at once, so that no follower is left behind
    a leader that has gone (its followers would take it as lost and re-link)."""
    status = swarm.status
    for i in range(status.shape[0]):
        if status[i] == ACTIVE and unarrived[squad[i]] == 0:
            stop_for_good(swarm, i, LANDED)


# the phases as Python calls them around a Python controller (the engine's step-by-step path)
begin_step_from_python = callable_copy(begin_step)
finish_step_from_python = callable_copy(finish_step)


@borrowing
def record(t, swarm, ranges, shape_now, recording):
    """Snapshot every drone, with its slot and shape errors (``shape_now``, the shape family's
    per-drone accumulator, metrics/shape.py), and the beam returns (``ranges``, this step's scan) of
    the drones that record them, into the recording buffers (grown by the caller when full)."""
    k = recording.count[0]
    if k >= recording.t.shape[0]:
        recording.count[0] = k + 1  # overflow: the caller sees count > capacity
        return
    values = recording.values
    pos, vel = swarm.position, swarm.velocity
    recording.t[k] = t
    for i in range(pos.shape[0]):
        values[k, 0, i] = pos[i, 0]
        values[k, 1, i] = pos[i, 1]
        values[k, 2, i] = vel[i, 0]
        values[k, 3, i] = vel[i, 1]
        values[k, 4, i] = math.degrees(swarm.heading[i])
        values[k, 5, i] = shape_now[i, SLOT_NOW]
        values[k, 6, i] = shape_now[i, SHAPE_NOW]
        recording.mode[k, i] = max(swarm.mode[i], 0)
        recording.leader[k, i] = swarm.followed[i] + 1 if swarm.following[i] else i + 1
        recording.present[k, i] = swarm.status[i] != LOST
    for j in range(recording.beam_drones.shape[0]):
        i = recording.beam_drones[j]
        for b in range(ranges.shape[1]):
            recording.beams[k, j, b] = ranges[i, b]
    recording.count[0] = k + 1


def new_scratch(system, state, control) -> Scratch:
    """A run's scratch (:class:`~swarmnav.core.records.Scratch`), made once: the built-in controller's
    (its ``new_scratch``; None for another ``control``), the sensor's and the step's."""
    beam_angles = system.params.sensor.beam_angles
    grid = state.drone_grid
    compiled = control is not None and hasattr(type(control.params), "controller")
    return Scratch(decision_scratch(control.params, beam_angles) if compiled else None,
                   new_sensor_scratch(beam_angles, system.obstacles.count),
                   new_step_scratch(state.swarm.position.shape[0], grid.nx * grid.ny,
                                    state.metrics.squads.shape[0]))  # fmt: skip


# advance borrows: every record field it reads in compiled code would otherwise cost a reference
# count up and down (the controller's per-drone code, inlined here, did, at a fifth of `paper`'s
# run time), so its scratch is made outside, once per run (new_scratch).
@borrowing
def advance(split, first, last, system, state, control, output, scratch):
    """Steps ``first`` .. ``last - 1`` in compiled code with the built-in controller whose
    parameter tuple ``control.params`` is, its per-drone loops split as ``split`` says (compiled
    once per controller and class of ``split``), in the run's ``scratch`` (:func:`new_scratch`).

    Returns:
        (steps done, why it stopped): :data:`CHUNK_DONE`, :data:`ALL_ARRIVED`,
        :data:`BAD_COMMAND` (the step was not taken) or :data:`EVENTS_FULL`.
    """
    step_scratch = scratch.step
    events, recording = output
    for step in range(first, last):
        begin_step(split, scratch.sensor, step, system, state, events, step_scratch)
        obs = observe(step, system, state, step_scratch.active)
        decide(split, scratch.decision, obs, control)
        if system.params.safety_filter:
            filter_commands(obs, system.params.barrier, control.commands)
        if bad_command(control.commands, step_scratch.active) >= 0:
            return step - first, BAD_COMMAND
        if finish_step(split, step, system, state, control.commands, output, step_scratch):
            return step + 1 - first, ALL_ARRIVED
        if events.count[0] > system.params.event_limit or recording.count[0] >= recording.t.shape[0]:
            return step + 1 - first, EVENTS_FULL
    return last - first, CHUNK_DONE



# a user's compiled controller runs in this twin, which no process caches (see uncached_copy: the
# cache would also name the user's module to every later process)
advance_uncached = uncached_copy(advance)
