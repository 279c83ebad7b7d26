"""Drones: the kinematic point mass with heading, and its energy (docs/energy.md).

A drone flies along its heading, through the air: a wind carries it along (its GPS velocity is the
sum), and its speed, its turns and its energy are the air's. Each step the heading turns toward the commanded velocity's
direction by at most ``max_turn_rate·dt``; the speed moves toward the commanded speed by at most
``max_accel·dt`` and never exceeds ``max_speed``. Only the part of the command along the new
heading is flown (the commanded speed times the cosine of the heading error still to turn,
floored at zero), so a drone told to reverse stops and turns instead of flying on.

Energy per step is ``P(V)·dt`` with the rotary-wing power model of Zeng, Xu and Zhang (2019),
plus the work of acceleration ``max(0, ½·m·(V₁² − V₀²))`` (braking is not recovered).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.codes import ACTIVE, LANDED, LOST, STUCK
from swarmnav.core.geometry import wrap_angle
from swarmnav.core.jit import borrowing, borrowing_inline, compiled_only, inlined_copy
from swarmnav.core.records import GRAVITY, DroneParams, Parallel, SwarmState


@njit(cache=True)
def propulsion_power(v, power, thrust=1.0):
    """P(V) in watts for horizontal airspeed ``v`` (docs/energy.md), with the model's parameters in
    ``power`` (a :class:`~swarmnav.core.records.DroneParams`); the induced power scaled by
    ``thrust`` (T / mg) to the power 3/2, as momentum theory has it (1: level flight, the
    kinematic drone's)."""
    P0, Pi, U_tip, v0, d0, rho, s, A = power.P0, power.Pi, power.U_tip, power.v0, power.d0, power.rho, power.s, power.A
    v2 = v * v
    blade = P0 * (1.0 + 3.0 * v2 / (U_tip * U_tip))
    induced = Pi * (thrust * math.sqrt(thrust)) * math.sqrt(
        math.sqrt(1.0 + v2 * v2 / (4.0 * (v0 * v0) * (v0 * v0))) - v2 / (2.0 * v0 * v0))
    parasite = 0.5 * d0 * rho * s * A * v2 * v
    return blade + induced + parasite


@borrowing
def integrate(dt, command, active, swarm, p, wind):
    """Advance every active drone of ``swarm`` (:class:`~swarmnav.core.records.SwarmState`) by one
    step toward its commanded velocity ``command`` (N, 2), with the limits of ``p``
    (:class:`~swarmnav.core.records.DroneParams`), drifting with the ``wind`` (2,) m/s."""
    _integrate_chunk_inline(0 * swarm.position.shape[0], swarm.position.shape[0], dt, command, active, swarm, p,
                            wind)  # fmt: skip


# _nrt=True said outright: numba's callees inherit the caller's setting (stepping's phases borrow)
@njit(cache=True, parallel=True, _nrt=True)
def integrate_parallel(chunks, dt, command, active, swarm, p, wind):
    """:func:`integrate` on numba's threads, the drones split into ``chunks`` chunks: each drone
    moves on its own, so the result is the same."""
    n = swarm.position.shape[0]
    for c in prange(chunks):
        integrate_chunk(c * n // chunks, (c + 1) * n // chunks, dt, command, active, swarm, p, wind)


# eight parameters: integrate's and the chunk's bounds
@compiled_only
def integrate_chunk(first, last, dt, command, active, swarm, p, wind):
    """Drones ``first`` .. ``last - 1`` of :func:`integrate`."""
    for i in range(first, last):
        _integrate_one(i, dt, command, active, swarm, p, wind)


def move(split, dt, command, active, swarm, p, wind):
    """:func:`integrate`, or :func:`integrate_parallel` when ``split`` is
    :class:`~swarmnav.core.records.Parallel` (on one thread it held the other one up: a
    10,000-drone fleet runs 3 % faster on both)."""
    if isinstance(split, Parallel):
        integrate_parallel(split.chunks, dt, command, active, swarm, p, wind)
    else:
        integrate(dt, command, active, swarm, p, wind)


@overload(move, inline="always")
def _move_compiled(split, dt, command, active, swarm, p, wind):
    if split.instance_class is Parallel:

        def impl(split, dt, command, active, swarm, p, wind):
            integrate_parallel(split.chunks, dt, command, active, swarm, p, wind)

    else:

        def impl(split, dt, command, active, swarm, p, wind):
            integrate(dt, command, active, swarm, p, wind)

    return impl


@borrowing_inline
def turn_and_speed(error, wanted, speed, turn_limit, accel_limit, max_speed):
    """One step of a drone's flight toward a command ``error`` rad off its heading, of speed
    ``wanted``: the turn, at most ``turn_limit``, and the new speed, toward the command's part
    along the turned heading and at most ``accel_limit`` from ``speed``. The simulator's step
    (:func:`integrate`) and a controller's prediction of it (``controllers.common.heard_clearance``)
    are this one function."""
    turn = min(turn_limit, max(-turn_limit, error))
    target = wanted * max(0.0, math.cos(error - turn))
    return turn, min(max_speed, max(0.0, speed + min(accel_limit, max(-accel_limit, target - speed))))


@borrowing_inline
def _integrate_one(i, dt, command, active, swarm, p, wind):
    if not active[i]:
        return
    if p.multirotor:
        _fly_multirotor(i, dt, command, swarm, p, wind)
        return
    pos, vel, heading, speed = swarm.position, swarm.velocity, swarm.heading, swarm.speed
    energy, path_length = swarm.energy, swarm.path_length
    turn_limit = p.max_turn_rate * dt
    accel_limit = p.max_accel * dt
    cx = command[i, 0]
    cy = command[i, 1]
    wanted = min(math.sqrt(cx * cx + cy * cy), p.max_speed)
    error = wrap_angle(math.atan2(cy, cx) - heading[i]) if wanted > 1e-9 else 0.0
    v_old = speed[i]
    turn, v_new = turn_and_speed(error, wanted, v_old, turn_limit, accel_limit, p.max_speed)
    heading[i] = wrap_angle(heading[i] + turn)
    speed[i] = v_new
    vel[i, 0] = v_new * math.cos(heading[i])
    vel[i, 1] = v_new * math.sin(heading[i])
    if wind[0] != 0.0 or wind[1] != 0.0:  # the kinematic drone drifts with the air: its GPS sees both
        vel[i, 0] += wind[0]
        vel[i, 1] += wind[1]
        path_length[i] += math.sqrt(vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]) * dt
    else:
        path_length[i] += v_new * dt
    pos[i, 0] += vel[i, 0] * dt
    pos[i, 1] += vel[i, 1] * dt
    energy[i] += propulsion_power(v_new, p) * dt
    energy[i] += max(0.0, 0.5 * p.mass * (v_new * v_new - v_old * v_old))


@borrowing_inline
def _fly_multirotor(i, dt, command, swarm, p, wind):
    """One step of drone ``i`` as a translational multirotor (docs/method.md, Dynamics): the heading
    turns toward the command at ``max_turn_rate``, and the velocity loop flies the command scaled by
    the cosine of its angle off the turned heading (none beyond 90°), as the kinematic drone does;
    it asks for the tilt acceleration ``velocity_gain (v_cmd - v)``, at most ``g tan(max_tilt)``; the
    tilt answers in first order (``tilt_time_constant``, ``tilt_gain``), exactly over the step; drag
    acts on the airspeed. The energy is the power at the airspeed with the induced part scaled by the
    thrust, ``(T / mg)^(3/2)``."""
    pos, vel, tilt = swarm.position, swarm.velocity, swarm.tilt
    cx, cy = command[i, 0], command[i, 1]
    wanted = math.sqrt(cx * cx + cy * cy)
    if wanted > p.max_speed:
        cx, cy = cx * p.max_speed / wanted, cy * p.max_speed / wanted
    # the sensor looks along the heading, and the heading follows where the drone flies (its
    # command, when nearly still); the velocity loop flies only the command's share that the
    # nose can see, so a drone never speeds up toward what it has not sensed
    ground = math.sqrt(vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
    aim = swarm.heading[i]
    if ground > 0.3:
        aim = math.atan2(vel[i, 1], vel[i, 0])
    elif wanted > 1e-9:
        aim = math.atan2(cy, cx)
    turn_limit = p.max_turn_rate * dt
    turn = min(turn_limit, max(-turn_limit, wrap_angle(aim - swarm.heading[i])))
    swarm.heading[i] = wrap_angle(swarm.heading[i] + turn)
    if wanted > 1e-9:
        share = max(0.0, math.cos(math.atan2(cy, cx) - swarm.heading[i]))
        cx, cy = cx * share, cy * share
    ax, ay = p.velocity_gain * (cx - vel[i, 0]), p.velocity_gain * (cy - vel[i, 1])
    reach = math.sqrt(ax * ax + ay * ay)
    if reach > p.max_tilt_accel:
        ax, ay = ax * p.max_tilt_accel / reach, ay * p.max_tilt_accel / reach
    follow = 1.0 - math.exp(-dt / p.tilt_time_constant)
    tilt[i, 0] += follow * (p.tilt_gain * ax - tilt[i, 0])
    tilt[i, 1] += follow * (p.tilt_gain * ay - tilt[i, 1])
    air_x, air_y = vel[i, 0] - wind[0], vel[i, 1] - wind[1]
    vel[i, 0] += (tilt[i, 0] - p.drag * air_x) * dt
    vel[i, 1] += (tilt[i, 1] - p.drag * air_y) * dt
    pos[i, 0] += vel[i, 0] * dt
    pos[i, 1] += vel[i, 1] * dt
    ground = math.sqrt(vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
    swarm.speed[i] = ground
    air_x, air_y = vel[i, 0] - wind[0], vel[i, 1] - wind[1]
    thrust = math.sqrt(1.0 + (tilt[i, 0] * tilt[i, 0] + tilt[i, 1] * tilt[i, 1]) / (GRAVITY * GRAVITY))
    swarm.path_length[i] += ground * dt
    swarm.energy[i] += propulsion_power(math.sqrt(air_x * air_x + air_y * air_y), p, thrust) * dt


@borrowing_inline
def stop_for_good(swarm, i, status):
    """Drone ``i`` stops where it is, with ``status`` (STUCK, LANDED), and never flies again."""
    swarm.status[i] = status
    swarm.velocity[i, 0] = 0.0
    swarm.velocity[i, 1] = 0.0
    swarm.speed[i] = 0.0
    swarm.tilt[i, 0] = 0.0
    swarm.tilt[i, 1] = 0.0


def new_swarm_state(spawn: np.ndarray, destination: np.ndarray, designated: np.ndarray,
                    noise_std: np.ndarray) -> SwarmState:  # fmt: skip
    """The swarm at rest on its spawn positions, facing its destinations, every drone active,
    its range sensors' noise ``noise_std`` (N,)."""
    n = spawn.shape[0]
    return SwarmState(
        position=np.array(spawn, dtype=np.float64),
        velocity=np.zeros((n, 2)),
        heading=initial_headings(spawn, destination),
        speed=np.zeros(n),
        status=np.full(n, ACTIVE, np.int64),
        energy=np.zeros(n),
        path_length=np.zeros(n),
        arrived=np.zeros(n, np.bool_),
        arrival_step=np.full(n, -1, np.int64),
        mode=np.full(n, -1, np.int64),
        following=np.zeros(n, np.bool_),
        followed=np.array(designated, dtype=np.int64),
        metric_leader=np.array(designated, dtype=np.int64),
        link_up=np.ones(n, np.bool_),
        sensor_up=np.ones(n, np.bool_),
        noise_std=np.array(noise_std, dtype=np.float64),
        tilt=np.zeros((n, 2)),
    )


_integrate_chunk_inline = inlined_copy(integrate_chunk)


def initial_headings(spawn: np.ndarray, destination: np.ndarray) -> np.ndarray:
    """Drones start at rest, facing their destination.

    ``math.atan2`` (the C library's), not ``np.arctan2``: numpy computes the latter with SVML on
    CPUs with AVX-512 and with libm elsewhere, which differ in the last bit, so the same scenario and
    seed flew differently on two machines of the same kind (the golden digests moved between an
    AVX-512 host and an AVX2 one)."""
    d = destination - spawn
    return np.array([math.atan2(dy, dx) for dx, dy in d.tolist()], dtype=np.float64)


__all__ = [
    "ACTIVE",
    "LANDED",
    "LOST",
    "STUCK",
    "DroneParams",
    "initial_headings",
    "integrate",
    "move",
    "new_swarm_state",
    "propulsion_power",
]
