"""Small per-drone helpers shared by the built-in controllers (numba, per drone)."""

from __future__ import annotations

import math

from numba import njit

from swarmnav.geometry import borrowing, norm


@njit(cache=True)
def approach_speed(distance, cruise_speed, max_accel, stop_radius):
    """Cruise speed, reduced so the drone can stop at ``distance`` with half its acceleration,
    and zero inside ``stop_radius``."""
    if distance <= stop_radius:
        return 0.0
    return min(cruise_speed, math.sqrt(max_accel * (distance - stop_radius)))


@borrowing
def cap_approach(i, rx, ry, other_vx, other_vy, gap, brake, out_velocity):
    """Cap drone ``i``'s commanded speed of approach to a body at ``(rx, ry)`` (relative) moving
    at ``(other_vx, other_vy)`` so that the drone could brake (at ``brake`` m/s²) to a stop
    ``gap`` from it, measured relative to the body's velocity."""
    if (out_velocity[i, 0] - other_vx) * rx + (out_velocity[i, 1] - other_vy) * ry <= 0.0:
        return  # not closing in (the usual case: spares the square roots)
    d = norm(rx, ry)
    if d < 1e-9 or gap <= 0.0:
        return
    ux = rx / d
    uy = ry / d
    closing = (out_velocity[i, 0] - other_vx) * ux + (out_velocity[i, 1] - other_vy) * uy
    allowed = math.sqrt(2.0 * brake * max(0.0, d - gap))
    if closing > allowed:
        out_velocity[i, 0] -= (closing - allowed) * ux
        out_velocity[i, 1] -= (closing - allowed) * uy


@njit(cache=True)
def unit(x, y):
    """(x, y) scaled to length 1; (0, 0) stays (0, 0)."""
    norm = math.sqrt(x * x + y * y)
    if norm < 1e-12:
        return 0.0, 0.0
    return x / norm, y / norm


@njit(cache=True)
def on_a_heard_drone(i, obs, hx, hy):
    """Whether a return at ``(hx, hy)`` (relative to drone ``i``) lies on the body of a drone it
    hears on the neighbour channel: that drone is an agent to the baselines, not an obstacle."""
    body = obs.config.width / 2.0 + 0.5
    for k in range(obs.neighbour_count[i]):
        dx, dy = hx - obs.neighbour_position[i, k, 0], hy - obs.neighbour_position[i, k, 1]
        if dx * dx + dy * dy <= body * body:
            return True
    return False


@njit(cache=True)
def beam_on_a_heard_drone(i, obs, b):
    """Whether beam ``b`` of drone ``i`` hit the body of a drone it hears (an agent, not a wall)."""
    angle = obs.heading[i] + obs.beam_angles[b]
    return on_a_heard_drone(i, obs, obs.ranges[i, b] * math.cos(angle), obs.ranges[i, b] * math.sin(angle))


@njit(cache=True)
def next_obstacle(i, obs, b, join):
    """The obstacle of drone ``i``'s scan that begins at or after beam ``b``: a run of consecutive
    returns, not on a heard drone, whose ranges jump by no more than ``join`` between neighbours
    (the scan's usual segmentation, as the flocking baselines read obstacles off the beams).
    Returns (its nearest beam, the beam after it); the nearest beam is -1 when none is left."""
    beams = obs.ranges.shape[1]
    while b < beams and (not math.isfinite(obs.ranges[i, b]) or beam_on_a_heard_drone(i, obs, b)):
        b += 1
    if b >= beams:
        return -1, beams
    nearest = b
    b += 1
    while b < beams and math.isfinite(obs.ranges[i, b]) and not beam_on_a_heard_drone(i, obs, b):
        if abs(obs.ranges[i, b] - obs.ranges[i, b - 1]) > join:
            break
        if obs.ranges[i, b] < obs.ranges[i, nearest]:
            nearest = b
        b += 1
    return nearest, b
