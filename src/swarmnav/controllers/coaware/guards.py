"""The last rules of ``coaware``'s Algorithm 1 (numba, per drone). Once a course and a speed
are chosen in collision-aware formation or avoidance, the command is turned and slowed so that
the drone, flown as ``drones.py`` flies it (along its heading, turning at most ``max_turn_rate``,
braking at most ``max_accel``), keeps clear: a turn on the spot kept one way
(:func:`turn_one_way`), the turn guards for heard drones and for returns
(:func:`guard_turn_from_heard`, :func:`guard_turn`) and the stopping-distance limit
(:func:`limit_to_stopping_distance`). Each is an extra behind its own parameter
(docs/method.md)."""

from __future__ import annotations

import math

import numpy as np

from swarmnav.controllers.coaware.course import on_the_spot, usable_returns
from swarmnav.controllers.shared.common import heard_clearance
from swarmnav.controllers.shared.edges import free_way, turn_clearance, unmark_near
from swarmnav.core.geometry import norm, wrap_angle
from swarmnav.core.jit import borrowing_inline

# guard_turn's fan of turns: every 15 degrees, to 165 either way
GUARD_STEP = math.radians(15.0)
GUARD_FAN = 11
# guard_turn_from_heard looks at most this far ahead (s), and brakes only if that keeps it this much farther (m)
HEARD_HORIZON = 2.5
HEARD_GAIN = 0.25
# a turn commanded the other way round (turn_one_way): as far as the drone turns that way, just
# short of the half turn, so that drones.py turns it that way
SHORT_OF_HALF_TURN = math.pi - 1e-3


@borrowing_inline
def commanded_turn(s, out_velocity):
    """Drone ``s.i``'s commanded speed and the direction of its command relative to its heading
    (rad, in [-pi, pi)): what the last rules of Algorithm 1 (turn_one_way, guard_turn, the
    stopping limit) read before they change the command."""
    i = s.i
    speed = norm(out_velocity[i, 0], out_velocity[i, 1])
    return speed, wrap_angle(math.atan2(out_velocity[i, 1], out_velocity[i, 0]) - s.heading)


@borrowing_inline
def command_toward(s, speed, turn, out_velocity):
    """Command drone ``s.i`` to fly at ``speed`` along its heading turned by ``turn`` rad."""
    out_velocity[s.i, 0] = speed * math.cos(s.heading + turn)
    out_velocity[s.i, 1] = speed * math.sin(s.heading + turn)


@borrowing_inline
def turn_one_way(s, params, memory, out_velocity):
    """A command more than 90° off the heading makes the drone stop and turn on the spot (a drone
    flies only the part of its command along its heading, drones.py). Such a turn goes on the way
    the last one went: a drone whose course flipped between the two sides of it at every step
    turned back and forth by one step and stood still for 570 s (a stress world). A
    command within 90° of the heading, or a speed above ``min_speed``, ends the turn: two drones
    side by side that each kept to the way they began a turn at 7 m/s turned into each other.
    On by default for stress world 44571: a follower stopped in a pocket between
    two polygons, turning left toward a course back west, chose one round the southern polygon
    once it faced 67-76°, and turning right toward that, chose west again once it faced 22-31°,
    for 550 s. Off without ``turn_one_way``."""
    if not params.turn_one_way:
        return
    i = s.i
    command, turn = commanded_turn(s, out_velocity)
    if command < 1e-12:
        return
    # only on the spot: at speed the heading sweeps an arc, and the turn guard watches that
    if abs(turn) <= 0.5 * math.pi or not on_the_spot(s, params):
        memory.turn_sign[i] = 0.0
        return
    way = 1.0 if turn > 0.0 else -1.0
    if memory.turn_sign[i] == 0.0 or memory.turn_sign[i] == way:
        memory.turn_sign[i] = way
        return
    command_toward(s, command, memory.turn_sign[i] * SHORT_OF_HALF_TURN, out_velocity)


@borrowing_inline
def guard_turn_from_heard(s, obs, W, params, out_velocity):
    """The turn guard for the drones it hears. A drone flies along its heading (drones.py), so a
    turn at speed sweeps its velocity through every bearing between the heading and the command,
    whatever speed is commanded: in the crowds of the 10,000-drone fleet two drones that each
    turned back from the other swept their headings through the other's bearing and met. When
    the commanded turn, flown as drones.py flies it with every heard drone flying straight on
    (``common.heard_clearance``), comes within ``track_keepout`` of one, and braking straight on
    keeps the drone farther from them and clear of every return, it brakes straight on first:
    the slower it flies, the tighter the turn. It runs before :func:`guard_turn`, which counts no
    return on a heard drone. Off without ``heard_turn_guard``."""
    if not params.heard_turn_guard:
        return
    i = s.i
    config = obs.config
    command, turn = commanded_turn(s, out_velocity)
    speed = norm(s.vx, s.vy)
    if command < 1e-12 or abs(turn) <= GUARD_STEP or speed <= params.min_speed or obs.neighbour_count[i] == 0:
        return
    # look as far as the drone takes to stop, and half a second more
    steps = int(min(HEARD_HORIZON, speed / config.max_accel + 0.5) / config.dt) + 1
    turning = heard_clearance(i, obs, turn, command, steps)
    if turning >= params.track_keepout or heard_clearance(i, obs, 0.0, 0.0, steps) <= turning + HEARD_GAIN:
        return
    if clear_of_every_return(s, obs, W, 0.0, speed):
        out_velocity[i, 0] = 0.0
        out_velocity[i, 1] = 0.0


@borrowing_inline
def guard_turn(s, obs, W, params, out_velocity):
    """Turn only along a path that stays f_s + d_u/2 clear of every obstacle. A drone turns at
    ``max_turn_rate`` along an arc of radius speed / turn rate and cannot brake faster than
    ``max_accel``: a course across an obstacle's front chosen 5 m from it at 8 m/s sweeps the
    drone into it, whatever speed is then commanded (issue 19). When the commanded turn's path
    (the arc, then the stopping distance straight on) is not clear, the command takes the
    nearest turn of a fan (every ``GUARD_STEP``) whose path is; if none is, it is left alone.

    Only returns on no drone it hears count (:func:`still_returns`): a drone flying alongside
    moves with the turning one, so its return now is not where the arc meets it, and two drones
    side by side that each refused to turn toward the other flew off the arena together. The
    keep-offs are what keeps drones apart. Off without ``turn_guard``."""
    if not params.turn_guard:
        return
    config = obs.config
    command, turn = commanded_turn(s, out_velocity)
    if command < 1e-12:
        return
    speed = norm(s.vx, s.vy)
    # clear of every usable return is clear of the still ones: the common case, and cheaper
    if clear_of_every_return(s, obs, W, turn, speed):
        return
    stop = speed * speed / (2.0 * config.max_accel)
    margin = config.safe_distance + config.width / 2.0
    rate = config.max_turn_rate
    rr = still_returns(s, obs, params, W)
    own = turn_clearance(rr, W.directions, turn, speed, rate, stop, margin)
    if own >= margin:
        return
    best, best_off = turn, np.inf
    for k in range(-GUARD_FAN, GUARD_FAN + 1):
        candidate = k * GUARD_STEP
        off = abs(wrap_angle(candidate - turn))
        if off >= best_off:
            continue  # a nearer clear turn is taken already
        if turn_clearance(rr, W.directions, candidate, speed, rate, stop, margin) >= margin:
            best, best_off = candidate, off
    command_toward(s, command, best, out_velocity)


@borrowing_inline
def clear_of_every_return(s, obs, W, turn, speed):
    """Whether drone ``s.i``'s path for a turn of ``turn`` rad at ``speed`` (the arc, then its
    stopping distance straight on: ``edges.turn_clearance``) stays ``f_s + d_u/2`` clear of every
    usable return (``W.valid``), which it leaves in ``W.still_returns``."""
    config = obs.config
    margin = config.safe_distance + config.width / 2.0
    stop = speed * speed / (2.0 * config.max_accel)
    usable_returns(obs.ranges[s.i], W.valid, np.inf, W.still_returns, W.still_valid)
    return turn_clearance(W.still_returns, W.directions, turn, speed, config.max_turn_rate, stop, margin) >= margin


@borrowing_inline
def still_returns(s, obs, params, W):
    """The drone's usable returns (``W.valid``: not its leader) less those on the body of any
    drone it hears, in ``W.still_returns``, which it returns."""
    i = s.i
    r = obs.ranges[i]
    for b in range(r.shape[0]):
        W.still_valid[b] = W.valid[b]
    reach = obs.config.width / 2.0 + params.leader_mask
    for k in range(obs.neighbour_count[i]):
        unmark_near(r, W.directions, s.heading, obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1],
                    reach, W.still_valid)  # fmt: skip
    usable_returns(r, W.still_valid, np.inf, W.still_returns, W.still_valid)
    return W.still_returns


@borrowing_inline
def limit_to_stopping_distance(s, W, config, params, out_velocity):
    """Scale the command down so the drone could brake to a stop ``f_s + d_u/2`` short of the
    first return in its way (the paper's "starts to decelerate" as D_obstacle falls). The way
    is a corridor a little wider than the safety margin along the current heading and along
    the commanded direction (the drone sweeps between them while it turns); a command leading
    away from every return is left alone, so a drone that came too close can still leave.
    Off without ``stopping_limit``."""
    if not params.stopping_limit:
        return
    i = s.i
    speed, direction = commanded_turn(s, out_velocity)
    if speed < 1e-12:
        return
    margin = config.safe_distance + config.width / 2.0
    half_width = margin + params.corridor_extra
    rr, directions = W.returns, W.directions
    ahead = min(free_way(rr, directions, 0.0, half_width), free_way(rr, directions, direction, half_width))
    if ahead == np.inf:
        return
    limit = math.sqrt(2.0 * params.brake_share * config.max_accel * max(0.0, ahead - margin))
    limit = max(limit, min(params.min_speed, speed))
    if speed > limit:
        out_velocity[i, 0] *= limit / speed
        out_velocity[i, 1] *= limit / speed
