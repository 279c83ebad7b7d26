"""Small per-drone helpers shared by the built-in controllers (numba, per drone)."""

from __future__ import annotations

import math

from numba import njit

from swarmnav.controllers.shared.orca_core import linear_program2, linear_program3
from swarmnav.core.drones import turn_and_speed
from swarmnav.core.geometry import norm
from swarmnav.core.jit import borrowing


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


@borrowing
def keep_off_line(lines, n, rx, ry, other_vx, other_vy, gap, brake):
    """Write :func:`cap_approach`'s bound for a body at ``(rx, ry)`` moving at ``(other_vx,
    other_vy)`` into ``lines`` (:class:`~swarmnav.controllers.shared.orca_core.OrcaLines`) as line ``n``: the velocities
    v with ``(v - other) . u <= sqrt(2 brake (d - gap))``, u the unit vector toward the body, as
    RVO2 writes a half-plane (a point on its edge and the edge's direction, the allowed side on
    its left). Returns the number of lines (``n`` when there is no bound: a body at the drone's
    own position, or ``gap`` 0)."""
    d = norm(rx, ry)
    if d < 1e-9 or gap <= 0.0:
        return n
    ux = rx / d
    uy = ry / d
    bound = other_vx * ux + other_vy * uy + math.sqrt(2.0 * brake * max(0.0, d - gap))
    lines.point[n, 0] = bound * ux
    lines.point[n, 1] = bound * uy
    lines.direction[n, 0] = -uy
    lines.direction[n, 1] = ux
    return n + 1


@njit(cache=True)
def obey_together(lines, n, hard, radius, result, i, out_velocity):
    """Drone ``i``'s command replaced by the velocity nearest to it that lies in all of the first
    ``n`` half-planes of ``lines`` and within ``radius`` of zero (RVO2's linearProgram2); where
    no velocity lies in all of them, the one that leaves them least (linearProgram3), the first
    ``hard`` kept as RVO2 keeps its obstacles' and the others soft. ``result`` is (2,) scratch."""
    vx, vy = out_velocity[i, 0], out_velocity[i, 1]
    fail = linear_program2(lines, n, radius, vx, vy, False, result)
    if fail < n:
        linear_program3(lines, n, hard, fail, radius, result)
    out_velocity[i, 0] = result[0]
    out_velocity[i, 1] = result[1]


@borrowing
def heard_clearance(i, obs, turn, command, steps):
    """The least distance (centre to centre, m) from drone ``i`` to any drone it hears over the
    next ``steps`` steps, if it turns by ``turn`` rad toward a command of speed ``command``, flown
    as the simulator flies it (``drones.turn_and_speed``), while each heard drone flies straight
    on at its velocity."""
    config = obs.config
    dt = config.dt
    turn_step = config.max_turn_rate * dt
    accel_step = config.max_accel * dt
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    heading = obs.heading[i]
    speed = norm(vx, vy)
    n = obs.neighbour_count[i]
    x = 0.0
    y = 0.0
    left = turn
    nearest = math.inf
    for step in range(1, steps + 1):
        turned, speed = turn_and_speed(left, command, speed, turn_step, accel_step, config.max_speed)
        heading += turned
        left -= turned
        x += speed * math.cos(heading) * dt
        y += speed * math.sin(heading) * dt
        t = step * dt
        for k in range(n):
            ox = obs.neighbour_position[i, k, 0] + (vx + obs.neighbour_velocity[i, k, 0]) * t - x
            oy = obs.neighbour_position[i, k, 1] + (vy + obs.neighbour_velocity[i, k, 1]) * t - y
            nearest = min(nearest, ox * ox + oy * oy)
    return math.sqrt(nearest)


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
