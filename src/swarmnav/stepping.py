"""One simulation step as compiled phases, and the compiled loop that strings many together.

A step is: faults, then observe (:func:`begin_step`); decide (the controller); then check the
commands, adopt modes, record, integrate, check contacts, arrivals and metrics
(:func:`finish_step`). The engine either calls the phases from Python around any controller,
or, for the built-in compiled controllers, runs :func:`advance`, which does whole chunks of
steps in compiled code with the controller kernel inlined. Both paths call the very same
phase functions, so they give the same trajectory.

Arguments travel in tuples: ``S`` the swarm state, ``O`` the obstacles (as
:meth:`~swarmnav.world.Obstacles.kernel_args`), ``G`` the drones' grid
(:func:`~swarmnav.world.drone_grid`), ``F`` the fault table, ``E`` the event buffer, ``X`` the
observation arrays, ``K`` the contact memory (and the contact checks' scratch), ``M`` the
metric accumulators, ``R`` the recording buffers and ``T`` the step's own scratch
(:func:`new_step_scratch`), so that a step allocates nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from swarmnav.collisions import SLOTS, contacts
from swarmnav.controllers.base import HOLD_MODE, LOST_MODE, MODES, STUCK_MODE
from swarmnav.controllers.coaware import Coaware
from swarmnav.controllers.direct import Direct
from swarmnav.controllers.forcefield import Forcefield
from swarmnav.drones import ACTIVE, LOST, move
from swarmnav.faults import apply_faults, queue_links
from swarmnav.geometry import Parallel, bin_points, borrowing
from swarmnav.metrics import accumulate, note_fault
from swarmnav.sensors import new_sensor_scratch, sense_all

EV_MODE = 0
EV_ARRIVAL = 4
EV_LEADER = 5

# Commands beyond this speed (m/s) are taken as a broken controller, not a fast drone.
ABSURD_SPEED = 1e6

# the controllers advance() runs in compiled code, by name
COMPILED = {cls.name: cls for cls in (Direct, Coaware, Forcefield)}
# advance() is compiled once per controller: the class of the parameter tuple picks the kernel
# (see `decide`), so that a run compiles only the controller it uses, not all three
_CONTROLLER_OF_PARAMS = {cls.ParamsTuple: cls for cls in COMPILED.values()}
PARAMS_ARG = 13  # where a kernel takes its parameter tuple

# why advance() stopped
CHUNK_DONE, ALL_ARRIVED, BAD_COMMAND, EVENTS_FULL = range(4)


@njit(cache=True, _nrt=False, inline="always")  # inlined: a call per literal event kind compiled it three times
def _event(E, step, kind, drone, other, value):
    ev_step, ev_kind, ev_drone, ev_other, ev_value, ev_count = E
    e = ev_count[0]
    if e < ev_step.shape[0]:
        ev_step[e] = step
        ev_kind[e] = kind
        ev_drone[e] = drone
        ev_other[e] = other
        ev_value[e] = value
    ev_count[0] = e + 1


def decision_scratch(params, beam_angles):
    """The scratch the built-in controller whose parameter tuple ``params`` is works in (its
    ``new_scratch``), made once per :func:`advance` call; None if it has none."""
    cls = _CONTROLLER_OF_PARAMS[type(params)]
    return None if cls.new_scratch is None else cls.new_scratch(beam_angles)


@overload(decision_scratch, inline="always")
def _decision_scratch_compiled(params, beam_angles):
    new_scratch = _CONTROLLER_OF_PARAMS[params.instance_class].new_scratch
    if new_scratch is None:

        def impl(params, beam_angles):
            return None

    else:

        def impl(params, beam_angles):
            return new_scratch(beam_angles)

    return impl


def decide(split, scratch, *kernel_args):
    """The decisions of the built-in controller whose parameter tuple ``params`` is, given the
    arguments of its kernel (``t, position, ..., config, params, memory, out_velocity,
    out_mode, out_following``; see :class:`~swarmnav.controllers.base.CompiledController`): its
    ``parallel_kernel`` when ``split`` is :class:`~swarmnav.geometry.Parallel` and it has one,
    else its ``scratch_kernel`` in ``scratch`` (from :func:`decision_scratch`) if it has one."""
    cls = _CONTROLLER_OF_PARAMS[type(kernel_args[PARAMS_ARG])]
    if isinstance(split, Parallel) and cls.parallel_kernel is not None:
        cls.parallel_kernel(split.chunks, *kernel_args)
    elif scratch is not None and cls.scratch_kernel is not None:
        cls.scratch_kernel(scratch, *kernel_args)
    else:
        cls.kernel(*kernel_args)


# Spelled out, not `*kernel_args`: numba inlines only calls without star-arguments, and
# inlining the layers between advance() and the per-drone decisions saves their compilation.
@overload(decide, inline="always")
def _decide_compiled(split, scratch, t, position, velocity, heading, destination, leader_visible, leader_position,
                     leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
                     out_velocity, out_mode, out_following):  # fmt: skip
    cls = _CONTROLLER_OF_PARAMS[params.instance_class]
    if split.instance_class is Parallel and cls.parallel_kernel is not None:
        parallel_kernel = cls.parallel_kernel

        def impl(split, scratch, t, position, velocity, heading, destination, leader_visible, leader_position,
                 leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
                 out_velocity, out_mode, out_following):  # fmt: skip
            parallel_kernel(split.chunks, t, position, velocity, heading, destination, leader_visible,
                            leader_position, leader_velocity, leader_heading, ranges, beam_angles, active, config,
                            params, memory, out_velocity, out_mode, out_following)  # fmt: skip

    elif cls.scratch_kernel is not None and not isinstance(scratch, types.NoneType):
        scratch_kernel = cls.scratch_kernel

        def impl(split, scratch, t, position, velocity, heading, destination, leader_visible, leader_position,
                 leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
                 out_velocity, out_mode, out_following):  # fmt: skip
            scratch_kernel(scratch, t, position, velocity, heading, destination, leader_visible, leader_position,
                           leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
                           out_velocity, out_mode, out_following)  # fmt: skip

    else:
        kernel = cls.kernel

        def impl(split, scratch, t, position, velocity, heading, destination, leader_visible, leader_position,
                 leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
                 out_velocity, out_mode, out_following):  # fmt: skip
            kernel(t, position, velocity, heading, destination, leader_visible, leader_position, leader_velocity,
                   leader_heading, ranges, beam_angles, active, config, params, memory, out_velocity, out_mode,
                   out_following)  # fmt: skip

    return impl


@njit(cache=True)
def new_step_scratch(drones, cells):
    """``T``: the present and active masks, and scratch for binning ``drones`` drones into
    ``cells`` grid cells, for the contact checks and for the metrics."""
    return (np.zeros(drones, np.bool_), np.zeros(drones, np.bool_), np.empty(drones, np.int64),
            np.empty(cells, np.int64), np.empty(SLOTS, np.int64), np.empty(drones))  # fmt: skip


@njit(cache=True, inline="always")
def _masks(status, T):
    """Fill ``T``'s present and active masks from the drones' status; returns them."""
    present, active = T[0], T[1]
    for i in range(status.shape[0]):
        present[i] = status[i] != LOST
        active[i] = status[i] == ACTIVE
    return present, active


# begin_step and finish_step borrow (no reference counting): unpacking the state's tuples in
# them then costs no reference-count updates, which were a tenth of `paper`'s run time.
@borrowing
def begin_step(
    split,
    sense_scratch,
    step,
    seed,
    S,
    O,
    G,
    F,
    E,
    X,
    T,
    designated,
    reattach,
    beam_angles,
    dropout,
    sensor_range,
    neighbour_range,
    half_width,
):
    """Apply the step's faults and fill the observation arrays ``X`` (sensing split as
    ``split`` says, in ``sense_scratch`` from :func:`~swarmnav.sensors.new_sensor_scratch`),
    and ``T``'s present and active masks."""
    (pos, vel, heading, speed, status, energy, path, arrived, arrival_step, mode, following, followed,
     metric_leader, link_up, sensor_up, noise_std, base_noise) = S  # fmt: skip
    ev_step, ev_kind, ev_drone, ev_other, ev_value, ev_count = E
    f_start, f_drone, f_kind, f_end, f_value = F
    if apply_faults(
        step,
        f_start,
        f_drone,
        f_kind,
        f_end,
        f_value,
        status,
        link_up,
        sensor_up,
        noise_std,
        base_noise,
        vel,
        speed,
        ev_step,
        ev_kind,
        ev_drone,
        ev_other,
        ev_value,
        ev_count,
    ):
        queue_links(status, designated, reattach, followed, metric_leader)
    present, active = _masks(status, T)
    bin_points(pos, present, *G, T[2], T[3])
    ranges, lvis, lpos, lvel, lhead = X
    sense_all(split, sense_scratch, step, seed, pos, vel, heading, present, active, followed, link_up, sensor_up,
              noise_std, dropout, beam_angles, sensor_range, neighbour_range, half_width, O, G, ranges, lvis, lpos,
              lvel, lhead)  # fmt: skip


@njit(cache=True, inline="always")
def bad_command(velocity, mode, active):
    """The first active drone whose command cannot be flown (non-finite, absurd speed or an
    unknown mode), or -1."""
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


@borrowing
def finish_step(
    split,
    step,
    dt,
    record_every,
    S,
    O,
    G,
    F,
    E,
    K,
    M,
    R,
    T,
    cmd_velocity,
    cmd_mode,
    cmd_following,
    drone,
    destination,
    arrival_radius,
    hold,
    spacing,
    tolerance,
    width,
):
    """Everything after the decision (contact checks split as ``split`` says), with the masks
    :func:`begin_step` left in ``T``; returns whether every active drone has arrived (or none
    is left)."""
    (pos, vel, heading, speed, status, energy, path, arrived, arrival_step, mode, following, followed,
     metric_leader, link_up, sensor_up, noise_std, base_noise) = S  # fmt: skip
    n = pos.shape[0]
    # adopt the decided modes, an event for every switch
    for i in range(n):
        if status[i] == ACTIVE:
            new_mode = cmd_mode[i]
            new_following = cmd_following[i] and followed[i] >= 0
            if not sensor_up[i] and drone.hold_when_blind:
                # the autopilot's failsafe, below the controller: a blind drone hovers
                cmd_velocity[i, 0] = 0.0
                cmd_velocity[i, 1] = 0.0
                new_mode = HOLD_MODE
        else:
            new_mode = LOST_MODE if status[i] == LOST else STUCK_MODE
            new_following = False
        if new_mode != mode[i]:
            _event(E, step, EV_MODE, i, mode[i], new_mode)
            mode[i] = new_mode
        if new_following != following[i] and status[i] == ACTIVE:
            _event(E, step, EV_LEADER, i, followed[i] if new_following else i, 1.0 if new_following else 0.0)
        following[i] = new_following
    if step % record_every == 0:
        record(step * dt, S, R)
    present, active = T[0], T[1]  # begin_step's: only faults change a status, and they came before it
    move(split, dt, cmd_velocity, active, pos, vel, heading, speed, energy, path, drone)
    bin_points(pos, present, *G, T[2], T[3])
    obstacle_slots, drone_slots, clearance, separation, visited, new_contacts = K
    min_clear, min_sep, hits_o, hits_d = contacts(
        split,
        step + 1,
        pos,
        present,
        active,
        width,
        O,
        G,
        obstacle_slots,
        drone_slots,
        clearance,
        separation,
        E,
        T[4],
        visited,
        new_contacts,
    )
    # arrivals (SPEC §3), in queue order so that a whole queue can arrive in one step
    everyone = True
    any_active = False
    for i in range(n):
        if status[i] != ACTIVE:
            continue
        any_active = True
        if not arrived[i]:
            dx = destination[i, 0] - pos[i, 0]
            dy = destination[i, 1] - pos[i, 1]
            j = metric_leader[i]
            if j < 0 or not following[i]:
                reached = dx * dx + dy * dy <= arrival_radius * arrival_radius
            else:
                lx = pos[j, 0] - pos[i, 0]
                ly = pos[j, 1] - pos[i, 1]
                reached = arrived[j] and lx * lx + ly * ly <= hold * hold
            if reached:
                arrived[i] = True
                arrival_step[i] = step + 1
                _event(E, step + 1, EV_ARRIVAL, i, j, 0.0)
        everyone = everyone and arrived[i]
    per_drone, scalars = M
    f_start = F[0]
    for q in range(f_start.shape[0]):
        if f_start[q] == step:
            note_fault(step, scalars)
    accumulate(
        step + 1,
        dt,
        pos,
        active,
        metric_leader,
        spacing,
        tolerance,
        per_drone,
        scalars,
        min_clear,
        min_sep,
        hits_o,
        hits_d,
        T[5],
    )
    return everyone or not any_active


@borrowing
def record(t, S, R):
    """Snapshot every drone into the recording buffers (grown by the caller when full)."""
    (pos, vel, heading, speed, status, energy, path, arrived, arrival_step, mode, following, followed,
     metric_leader, link_up, sensor_up, noise_std, base_noise) = S  # fmt: skip
    rec_t, rec_values, rec_mode, rec_leader, rec_present, rec_count = R
    k = rec_count[0]
    if k >= rec_t.shape[0]:
        rec_count[0] = k + 1  # overflow: the caller sees count > capacity
        return
    rec_t[k] = t
    for i in range(pos.shape[0]):
        rec_values[k, 0, i] = pos[i, 0]
        rec_values[k, 1, i] = pos[i, 1]
        rec_values[k, 2, i] = vel[i, 0]
        rec_values[k, 3, i] = vel[i, 1]
        rec_values[k, 4, i] = math.degrees(heading[i])
        rec_mode[k, i] = max(mode[i], 0)
        rec_leader[k, i] = followed[i] + 1 if following[i] else i + 1
        rec_present[k, i] = status[i] != LOST
    rec_count[0] = k + 1


@njit(cache=True)
def advance(
    split,
    first,
    last,
    params,
    memory,
    out_velocity,
    out_mode,
    out_following,
    seed,
    dt,
    record_every,
    S,
    O,
    G,
    F,
    E,
    X,
    K,
    M,
    R,
    designated,
    reattach,
    beam_angles,
    dropout,
    sensor_range,
    neighbour_range,
    half_width,
    destination,
    config,
    drone,
    arrival_radius,
    hold,
    spacing,
    tolerance,
    width,
    event_limit,
):
    """Steps ``first`` .. ``last - 1`` in compiled code with the built-in controller whose
    parameter tuple ``params`` is, its per-drone loops split as ``split`` says (compiled once
    per controller and class of ``split``).

    Returns:
        (steps done, why it stopped): :data:`CHUNK_DONE`, :data:`ALL_ARRIVED`,
        :data:`BAD_COMMAND` (the step was not taken) or :data:`EVENTS_FULL`.
    """
    scratch = decision_scratch(params, beam_angles)
    sense_scratch = new_sensor_scratch(beam_angles, O[0].shape[0])
    T = new_step_scratch(S[0].shape[0], G[3] * G[4])
    ranges, lvis, lpos, lvel, lhead = X
    pos, vel, heading = S[0], S[1], S[2]
    for step in range(first, last):
        begin_step(
            split,
            sense_scratch,
            step,
            seed,
            S,
            O,
            G,
            F,
            E,
            X,
            T,
            designated,
            reattach,
            beam_angles,
            dropout,
            sensor_range,
            neighbour_range,
            half_width,
        )
        active = T[1]
        t = step * dt
        decide(
            split,
            scratch,
            t,
            pos,
            vel,
            heading,
            destination,
            lvis,
            lpos,
            lvel,
            lhead,
            ranges,
            beam_angles,
            active,
            config,
            params,
            memory,
            out_velocity,
            out_mode,
            out_following,
        )
        if bad_command(out_velocity, out_mode, active) >= 0:
            return step - first, BAD_COMMAND
        done = finish_step(
            split,
            step,
            dt,
            record_every,
            S,
            O,
            G,
            F,
            E,
            K,
            M,
            R,
            T,
            out_velocity,
            out_mode,
            out_following,
            drone,
            destination,
            arrival_radius,
            hold,
            spacing,
            tolerance,
            width,
        )
        if done:
            return step + 1 - first, ALL_ARRIVED
        if E[5][0] > event_limit or R[5][0] >= R[0].shape[0]:
            return step + 1 - first, EVENTS_FULL
    return last - first, CHUNK_DONE
