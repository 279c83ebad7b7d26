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


@borrowing
def obey_in_turn(lines, n, i, out_velocity):
    """Drone ``i``'s command moved onto each of the first ``n`` half-planes of ``lines`` that it
    leaves, one after another (:func:`cap_approach` for each): a later line can push the command
    back out of an earlier one."""
    for k in range(n):
        dx, dy = lines.direction[k, 0], lines.direction[k, 1]
        # the outward normal is the direction turned right: (dy, -dx)
        excess = (out_velocity[i, 0] - lines.point[k, 0]) * dy - (out_velocity[i, 1] - lines.point[k, 1]) * dx
        if excess > 0.0:
            out_velocity[i, 0] -= excess * dy
            out_velocity[i, 1] += excess * dx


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


# the columns of a heard drone's predicted flight (heard_motion, heard_clearance): its turn rate
# (rad/s) and acceleration (m/s²), then its state as heard_clearance flies it on
RATE, ACCEL, PATH_X, PATH_Y, DIR_X, DIR_Y, PATH_SPEED, ROT_COS, ROT_SIN = range(9)
HEARD_PATH_FIELDS = 9
# slower than this (m/s), a heard drone's velocity tells no heading
HEADING_SPEED = 0.1


@borrowing
def heard_motion(i, obs, heard_id, heard_velocity, heard_time, paths):
    """Each heard drone's turn rate and acceleration into ``paths[k, RATE]`` and ``paths[k,
    ACCEL]``, as its last two messages tell: the messages of drone ``i``'s previous step
    (``heard_id``, ``heard_velocity``: (K,) ids + 1 and (K, 2) absolute velocities, heard at
    ``heard_time``) against this step's. Both 0 (flying straight on) for a drone not heard at the
    previous step, or too slow there or now to show a heading. The rate is at most
    ``max_turn_rate`` and the acceleration at most ``max_accel`` either way: the heard drones fly
    as drone ``i`` does."""
    config = obs.config
    dt = config.dt
    fresh = abs(obs.t - heard_time - dt) < 0.5 * dt
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    for k in range(obs.neighbour_count[i]):
        paths[k, RATE] = 0.0
        paths[k, ACCEL] = 0.0
        if not fresh:
            continue
        for j in range(heard_id.shape[0]):
            if heard_id[j] != obs.neighbour_id[i, k]:
                continue
            nx = vx + obs.neighbour_velocity[i, k, 0]
            ny = vy + obs.neighbour_velocity[i, k, 1]
            px, py = heard_velocity[j, 0], heard_velocity[j, 1]
            before, now = norm(px, py), norm(nx, ny)
            accel = (now - before) / dt
            paths[k, ACCEL] = min(config.max_accel, max(-config.max_accel, accel))
            if before > HEADING_SPEED and now > HEADING_SPEED:
                rate = math.atan2(px * ny - py * nx, px * nx + py * ny) / dt
                paths[k, RATE] = min(config.max_turn_rate, max(-config.max_turn_rate, rate))
            break


@borrowing
def remember_heard(i, obs, heard_id, heard_velocity):
    """Drone ``i``'s messages of this step, for :func:`heard_motion` at the next: the ids + 1 of
    the first K drones it hears into ``heard_id`` (the rest 0) and their absolute velocities into
    ``heard_velocity``."""
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    kept = min(obs.neighbour_count[i], heard_id.shape[0])
    for k in range(kept):
        heard_id[k] = obs.neighbour_id[i, k]
        heard_velocity[k, 0] = vx + obs.neighbour_velocity[i, k, 0]
        heard_velocity[k, 1] = vy + obs.neighbour_velocity[i, k, 1]
    for k in range(kept, heard_id.shape[0]):
        heard_id[k] = 0


@borrowing
def heard_clearance(i, obs, turn, command, steps, paths):
    """The least distance (centre to centre, m) from drone ``i`` to any drone it hears over the
    next ``steps`` steps, if it turns by ``turn`` rad toward a command of speed ``command``, flown
    as the simulator flies it (``drones.turn_and_speed``), while each heard drone ``k`` flies on
    at its velocity, turning at ``paths[k, RATE]`` and accelerating at ``paths[k, ACCEL]`` (both
    0, as :func:`heard_motion` leaves them for a drone it has no two messages of: straight on).
    ``paths`` (at least (neighbours, HEARD_PATH_FIELDS)) is also the flights' scratch."""
    config = obs.config
    dt = config.dt
    turn_step = config.max_turn_rate * dt
    accel_step = config.max_accel * dt
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    heading = obs.heading[i]
    speed = norm(vx, vy)
    n = obs.neighbour_count[i]
    for k in range(n):
        if paths[k, RATE] == 0.0 and paths[k, ACCEL] == 0.0:
            continue  # flown straight on below, from its message: no flight to set up
        paths[k, PATH_X] = obs.neighbour_position[i, k, 0]
        paths[k, PATH_Y] = obs.neighbour_position[i, k, 1]
        nx = vx + obs.neighbour_velocity[i, k, 0]
        ny = vy + obs.neighbour_velocity[i, k, 1]
        paths[k, PATH_SPEED] = norm(nx, ny)
        paths[k, DIR_X] = nx / paths[k, PATH_SPEED] if paths[k, PATH_SPEED] > 0.0 else 0.0
        paths[k, DIR_Y] = ny / paths[k, PATH_SPEED] if paths[k, PATH_SPEED] > 0.0 else 0.0
        paths[k, ROT_COS] = math.cos(paths[k, RATE] * dt)
        paths[k, ROT_SIN] = math.sin(paths[k, RATE] * dt)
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
            if paths[k, RATE] == 0.0 and paths[k, ACCEL] == 0.0:
                # straight on: the plain product, as the golden digests were recorded with (bit for bit)
                ox = obs.neighbour_position[i, k, 0] + (vx + obs.neighbour_velocity[i, k, 0]) * t - x
                oy = obs.neighbour_position[i, k, 1] + (vy + obs.neighbour_velocity[i, k, 1]) * t - y
            else:
                # as drones.py flies: the turn, then the speed, then the move
                dx, dy = paths[k, DIR_X], paths[k, DIR_Y]
                paths[k, DIR_X] = dx * paths[k, ROT_COS] - dy * paths[k, ROT_SIN]
                paths[k, DIR_Y] = dx * paths[k, ROT_SIN] + dy * paths[k, ROT_COS]
                paths[k, PATH_SPEED] = min(config.max_speed, max(0.0, paths[k, PATH_SPEED] + paths[k, ACCEL] * dt))
                paths[k, PATH_X] += paths[k, PATH_SPEED] * paths[k, DIR_X] * dt
                paths[k, PATH_Y] += paths[k, PATH_SPEED] * paths[k, DIR_Y] * dt
                ox = paths[k, PATH_X] - x
                oy = paths[k, PATH_Y] - y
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
