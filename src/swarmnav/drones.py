"""Drones: the kinematic point mass with heading, and its energy (SPEC §6).

A drone flies along its heading. Each step the heading turns toward the commanded velocity's
direction by at most ``max_turn_rate·dt``; the speed moves toward the commanded speed by at most
``max_accel·dt`` and never exceeds ``max_speed``. Only the part of the command along the new
heading is flown (the commanded speed times the cosine of the heading error still to turn,
floored at zero), so a drone told to reverse stops and turns instead of flying on.

Energy per step is ``P(V)·dt`` with the rotary-wing power model of Zeng, Xu and Zhang (2019),
plus the work of acceleration ``max(0, ½·m·(V₁² − V₀²))`` (braking is not recovered).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.geometry import Parallel, borrowing, wrap_angle
from swarmnav.scenarios.model import DroneSpec

# drone status codes
ACTIVE = 0
LOST = 1
STUCK = 2


class DroneParams(NamedTuple):
    """One drone type's limits and power model, as the kernels take it (SI units, radians)."""

    width: float
    cruise_speed: float
    max_speed: float
    max_accel: float
    max_turn_rate: float
    P0: float
    Pi: float
    U_tip: float
    v0: float
    d0: float
    rho: float
    s: float
    A: float
    mass: float
    hold_when_blind: bool  # DroneSpec.sensor_failsafe == "hold"

    @classmethod
    def from_spec(cls, spec: DroneSpec) -> DroneParams:
        p = spec.power
        return cls(
            spec.width,
            spec.cruise_speed,
            spec.max_speed,
            spec.max_accel,
            math.radians(spec.max_turn_rate),
            p.P0,
            p.Pi,
            p.U_tip,
            p.v0,
            p.d0,
            p.rho,
            p.s,
            p.A,
            p.mass,
            spec.sensor_failsafe == "hold",
        )


@njit(cache=True)
def propulsion_power(v, P0, Pi, U_tip, v0, d0, rho, s, A):
    """P(V) in watts for horizontal speed ``v`` (SPEC §6)."""
    v2 = v * v
    blade = P0 * (1.0 + 3.0 * v2 / (U_tip * U_tip))
    induced = Pi * math.sqrt(math.sqrt(1.0 + v2 * v2 / (4.0 * (v0 * v0) * (v0 * v0))) - v2 / (2.0 * v0 * v0))
    parasite = 0.5 * d0 * rho * s * A * v2 * v
    return blade + induced + parasite


@borrowing
def integrate(dt, command, active, pos, vel, heading, speed, energy, path_length, p):
    """Advance every active drone by one step toward its commanded velocity."""
    for i in range(pos.shape[0]):
        _integrate_one(i, dt, command, active, pos, vel, heading, speed, energy, path_length, p)


# _nrt=True said outright: numba's callees inherit the caller's setting (stepping's phases borrow)
@njit(cache=True, parallel=True, _nrt=True)
def integrate_parallel(dt, command, active, pos, vel, heading, speed, energy, path_length, p):
    """:func:`integrate` on numba's threads: each drone moves on its own, so the result is the same."""
    for i in prange(pos.shape[0]):
        _integrate_one(i, dt, command, active, pos, vel, heading, speed, energy, path_length, p)


def move(split, dt, command, active, pos, vel, heading, speed, energy, path_length, p):
    """:func:`integrate`, or :func:`integrate_parallel` when ``split`` is
    :class:`~swarmnav.geometry.Parallel` (on one thread it held the other one up: a
    10,000-drone fleet runs 3 % faster on both)."""
    if isinstance(split, Parallel):
        integrate_parallel(dt, command, active, pos, vel, heading, speed, energy, path_length, p)
    else:
        integrate(dt, command, active, pos, vel, heading, speed, energy, path_length, p)


@overload(move, inline="always")
def _move_compiled(split, dt, command, active, pos, vel, heading, speed, energy, path_length, p):
    if split.instance_class is Parallel:

        def impl(split, dt, command, active, pos, vel, heading, speed, energy, path_length, p):
            integrate_parallel(dt, command, active, pos, vel, heading, speed, energy, path_length, p)

    else:

        def impl(split, dt, command, active, pos, vel, heading, speed, energy, path_length, p):
            integrate(dt, command, active, pos, vel, heading, speed, energy, path_length, p)

    return impl


@njit(cache=True, inline="always")
def _integrate_one(i, dt, command, active, pos, vel, heading, speed, energy, path_length, p):
    if not active[i]:
        return
    turn_limit = p.max_turn_rate * dt
    accel_limit = p.max_accel * dt
    cx = command[i, 0]
    cy = command[i, 1]
    wanted = min(math.sqrt(cx * cx + cy * cy), p.max_speed)
    error = wrap_angle(math.atan2(cy, cx) - heading[i]) if wanted > 1e-9 else 0.0
    turn = min(turn_limit, max(-turn_limit, error))
    heading[i] = wrap_angle(heading[i] + turn)
    target = wanted * max(0.0, math.cos(error - turn))
    v_old = speed[i]
    v_new = min(p.max_speed, max(0.0, v_old + min(accel_limit, max(-accel_limit, target - v_old))))
    speed[i] = v_new
    vel[i, 0] = v_new * math.cos(heading[i])
    vel[i, 1] = v_new * math.sin(heading[i])
    pos[i, 0] += vel[i, 0] * dt
    pos[i, 1] += vel[i, 1] * dt
    path_length[i] += v_new * dt
    energy[i] += propulsion_power(v_new, p.P0, p.Pi, p.U_tip, p.v0, p.d0, p.rho, p.s, p.A) * dt
    energy[i] += max(0.0, 0.5 * p.mass * (v_new * v_new - v_old * v_old))


def initial_headings(spawn: np.ndarray, destination: np.ndarray) -> np.ndarray:
    """Drones start at rest, facing their destination."""
    d = destination - spawn
    return np.arctan2(d[:, 1], d[:, 0])
