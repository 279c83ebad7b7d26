"""``coaware``: the paper's formation/collision co-awareness (ISCSIC 2019), Algorithms 1-4, with
our documented extras, each a named helper behind a parameter whose "off" is the paper's rule.

Every drone runs :func:`formation_collision_coawareness` (Algorithm 1) on its own observation:

- line 4, :func:`situation`: ``E_formation``, the distance error ``|d - R_distance| - tolerance``
  or the angular error of the leader's bearing from ``R_angular``, whichever is larger; and the
  slot Algorithm 2 steers to, the drone's place in its shape from its leader (in a queue
  ``spacing`` behind it, along its heading);
- line 5, :func:`obstacle_distance`: ``D_obstacle``, the nearest beam return (ignoring the
  returns that fall on the leader's body: the follower knows where its leader is and must not
  avoid the drone it follows), and ``E_collision = R_c - D_obstacle``;
- lines 6-13: :func:`collision_avoidance` (Algorithm 4) when ``E_collision > 0``, else
  :func:`collision_aware_formation` (Algorithm 3) when an obstacle is sensed, else
  :func:`formation` (Algorithm 2) when ``E_formation > 0``; with ``E_formation <= 0`` the
  algorithm "does not change the formation";
- lines 14-17, the fail-safe: a drone that does not see its leader leads itself to the
  destination (mode ``self_lead``) and follows again the step it sees it.

Algorithm 4's course (:func:`~swarmnav.controllers.coaware.course.choose_course`) reads the scan as
:mod:`~swarmnav.controllers.shared.edges` does: it groups consecutive returns into obstacles and finds
their visible edges (line 2), applies the gap rule between neighbours (lines 4-10: through the
gap, or one obstacle bypassed by its outer edges θ11/θ22), and turns each obstacle into the cone
of headings that would pass within ``f_s + d_u/2`` of one of its returns: the way ahead is
blocked exactly when the heading to the goal lies in a cone, which is the paper's
``a2 < d_u/2 + f_s`` test (exact with ``edge_margin_beams = 0``). One obstacle in the way is
passed on the side deviating least from the goal (lines 11-13); one with no visible edge on the
side of the tangent line to the destination (lines 14-16). The last rules of Algorithm 1 here,
which turn and slow the command once it is chosen, are :mod:`~swarmnav.controllers.coaware.guards`; the
parameters :mod:`~swarmnav.controllers.coaware.params`.

The extras on by default, and the parameter that switches each off (``coaware-literal`` has them
all off; docs/method.md gives each one's measurement and lists the opt-ins, off):

============================= ==================================================================
``reciprocal``                the drones heard are agents: their returns masked, ORCA's half-plane
                              for each in the keep-offs' program, what the drone sees kept
``cruise``                    a follower within tolerance keeps its leader's velocity (mode
                              ``cruise``); off: its own velocity, mode ``formation``
``aware_dwell``               "obstacle probable" holds a while after the last return
``avoid_toward_slot``         collision avoidance steers a follower at the formation's speed
``stopping_limit``            in every avoiding mode the speed lets the drone stop before the first
                              return in its way
``turn_one_way``              a turn on the spot goes on the way it began, its side kept
``turn_guard``                a turn whose arc passes too close to a return gives way to the
                              nearest turn whose arc is clear
``heard_turn_guard``          a turn at speed whose path meets a heard drone waits while the drone
                              brakes straight on
``remember_side``             the side taken round an obstacle is kept (hysteresis, dwell, memory)
``paper_gap_rule``            off (default): go through a gap when ``D_fs >= 2 f_s + d_u``; on:
                              Algorithm 4 line 6 as written, ``D_fs > R_c``
``edge_margin_beams``         a visible edge is cleared by this much more arc
``merge_unseen_gaps``         a gap whose inner edges were not both seen to end is closed
============================= ==================================================================

In a queue a follower pursues its leader (eqs. 1-3, ``slot_steering`` off); a place beside the
leader is steered to as a slot (``controllers.shared.slots``). ``out_of_view_rules`` is on in both
controllers: an obstacle running out of the view is passed on its other side.

Choices the paper leaves open are parameters too (:class:`CoawareParams`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmnav.controllers.base import (
    AVOIDANCE,
    COLLISION_AWARE,
    CRUISE,
    FORMATION,
    SELF_LEAD,
    CompiledController,
)
from swarmnav.controllers.coaware.course import MAX_GROUPS, choose_course, first_extreme, forget_side, usable_returns
from swarmnav.controllers.coaware.guards import (
    guard_turn,
    guard_turn_from_heard,
    limit_to_stopping_distance,
    turn_one_way,
)
from swarmnav.controllers.coaware.params import LITERAL, CoawareLiteralParams, CoawareParams
from swarmnav.controllers.coaware.records import Aim, CoawareMemory, CoawareWorkspace, Situation
from swarmnav.controllers.shared.common import approach_speed, keep_off_line, obey_together, unit
from swarmnav.controllers.shared.edges import (
    Cones,
    Groups,
    free_way,
    mask_leader,
    new_cones,
    new_groups,
    unmark_near,
)
from swarmnav.controllers.shared.orca_core import new_lines, orca_line
from swarmnav.controllers.shared.slots import Slot, head_for, no_leader_heading, track_slot
from swarmnav.core.geometry import beam_directions, norm, wrap_angle
from swarmnav.core.jit import borrowing, borrowing_inline, compiled_only, inlined_copy
from swarmnav.scenarios.model import MAX_NEIGHBOURS

# the keep-offs' half-planes: one for every drone heard (sensors.neighbour)
KEEP_OFF_LINES = MAX_NEIGHBOURS


def workspace(beam_angles: np.ndarray) -> CoawareWorkspace:
    """A :class:`~swarmnav.controllers.coaware.records.CoawareWorkspace` for a sensor with these beam angles, made in
    Python for a run (:func:`new_workspace` makes the same in compiled code, for each thread of
    the parallel kernel; this one spares a compilation)."""
    beams = beam_angles.shape[0]

    def groups():
        return Groups(*(np.empty(MAX_GROUPS, dtype) for dtype in (np.int64, np.int64, np.bool_, np.bool_)))

    def cones():
        dtypes = (np.float64,) * 3 + (np.int64,) * 2 + (np.bool_,) * 2
        return Cones(*(np.empty(MAX_GROUPS, dtype) for dtype in dtypes))

    return CoawareWorkspace(
        beam_angles,
        beam_directions(beam_angles),  # the sensor's own, bit for bit (numpy's cos may round otherwise)
        np.empty(beams, np.bool_),
        np.empty(beams),
        np.empty((2, beams)),
        groups(),
        groups(),
        np.empty((3, MAX_GROUPS)),
        np.empty(MAX_GROUPS, np.int64),
        cones(),
        np.empty(beams),
        np.empty(beams, np.bool_),
        new_lines(KEEP_OFF_LINES + beams),
        np.empty(2),
    )


@njit(cache=True, inline="always")
def new_workspace(beam_angles):
    """A :class:`~swarmnav.controllers.coaware.records.CoawareWorkspace` for a sensor with these beam angles."""
    beams = beam_angles.shape[0]
    return CoawareWorkspace(
        beam_angles,
        beam_directions(beam_angles),
        np.empty(beams, np.bool_),
        np.empty(beams),
        np.empty((2, beams)),
        new_groups(MAX_GROUPS),
        new_groups(MAX_GROUPS),
        np.empty((3, MAX_GROUPS)),
        np.empty(MAX_GROUPS, np.int64),
        new_cones(MAX_GROUPS),
        np.empty(beams),
        np.empty(beams, np.bool_),
        new_lines(KEEP_OFF_LINES + beams),
        np.empty(2),
    )


# --- Algorithm 1 ---------------------------------------------------------------------------


@compiled_only
def formation_collision_coawareness(i, obs, params, memory, W, out):
    """Algorithm 1 for drone ``i``: returns (mode, following) and writes its velocity into
    ``out.velocity``. ``W`` is the calling thread's :class:`~swarmnav.controllers.coaware.records.CoawareWorkspace`."""
    config = obs.config
    # line 4, and the fail-safe of lines 14-17: follow the leader while it is seen
    s = situation(i, obs, params, memory)
    # line 5
    D_obstacle = obstacle_distance(s, obs, params, memory, W)
    E_collision = config.collision_radius - D_obstacle
    # lines 6-13: STATE = (0 < E_formation, obstacle probable, 0 < E_collision)
    if E_collision > 0.0:
        collision_avoidance(s, W, config, params, memory, out.velocity)
        mode = AVOIDANCE
    elif obstacle_probable(D_obstacle, s, params, memory):
        collision_aware_formation(s, W, config, params, memory, out.velocity)
        mode = COLLISION_AWARE
    else:
        forget_side(s, params, memory)
        if s.following:
            mode = keep_formation(s, config, params, out.velocity)
        else:
            lead_to(s, s.slot.target_x, s.slot.target_y, 1.0, 0.0, config, out.velocity)
            mode = SELF_LEAD
    keep_off(s, obs, params, W, out.velocity)
    # last: a keep-off turns the command away from a drone, maybe toward an obstacle (guards.py)
    if mode == AVOIDANCE or mode == COLLISION_AWARE:
        turn_one_way(s, params, memory, out.velocity)
        guard_turn_from_heard(s, obs, W, params, out.velocity)
        guard_turn(s, obs, W, params, out.velocity)
        limit_to_stopping_distance(s, W, config, params, out.velocity)
    return mode, s.following


@borrowing_inline
def obstacle_probable(D_obstacle, s, params, memory):
    """Algorithm 1's "obstacle probable": a return is sensed, or was within ``aware_dwell``
    (:func:`obstacle_distance` notes when)."""
    return D_obstacle < np.inf or s.t - memory.last_sensed[s.i] < params.aware_dwell


@borrowing_inline
def situation(i, obs, params, memory):
    """Algorithm 1, line 4, for drone ``i``: ``E_formation`` and where the drone heads for, as a
    :class:`~swarmnav.controllers.coaware.records.Situation`. Lines 14-17: without its leader in sight, the drone
    leads itself to its destination."""
    config = obs.config
    px = obs.position[i, 0]
    py = obs.position[i, 1]
    h = obs.heading[i]
    following = obs.leader_visible[i]
    lx = obs.leader_position[i, 0]
    ly = obs.leader_position[i, 1]
    dest_x, dest_y = obs.destination[i, 0], obs.destination[i, 1]
    lead_speed = config.cruise_speed
    if following:
        memory.leader_seen[i] = obs.t
        memory.leader_gap[i] = norm(lx, ly)
        slot = track_slot(i, obs, memory.leader_heading, params)
        E_formation, distance_error = calculate_formation_error(lx, ly, slot.leader_heading, obs.slot_offset[i],
                                                                config, params)  # fmt: skip
        # eqs. 1-3 as written, a pursuit of the leader: a place straight behind it, as in the paper's queue
        # (a place beside the leader has no bearing to pursue: it is steered to as a slot)
        pursuit = not params.slot_steering and obs.slot_offset[i, 1] == 0.0 and obs.slot_offset[i, 0] < 0.0
        if pursuit:
            slot = Slot(slot.leader_x, slot.leader_y, slot.leader_vx, slot.leader_vy, slot.leader_speed,
                        slot.leader_heading, slot.slot_x, slot.slot_y, slot.leader_x, slot.leader_y)  # fmt: skip
    else:
        pursuit = False
        memory.leader_heading[i] = np.nan
        slot = Slot(px, py, 0.0, 0.0, 0.0, 0.0, px, py, dest_x, dest_y)  # no leader: the destination
        E_formation, distance_error = 0.0, 0.0
        # a follower (it has a place behind a leader) that fell out of its leader's link range: its
        # squad, ahead, flies at cruise speed, so at cruise speed it would never close the gap. Not
        # one that never saw its leader (spawned ahead of it, it would only run away), nor one whose
        # leader vanished near it (lost or its link down: the queue behind would be strung out)
        has_leader = obs.slot_offset[i, 0] != 0.0 or obs.slot_offset[i, 1] != 0.0
        fell_behind = memory.leader_gap[i] > 0.5 * config.neighbour_range
        if has_leader and fell_behind and obs.t - memory.leader_seen[i] < params.catch_up:
            lead_speed = config.max_speed
    goal = wrap_angle(math.atan2(slot.target_y - py, slot.target_x - px) - h)
    # the tangent-line rule looks at the destination; a follower's destination is its slot, so
    # that it passes a large obstacle on the side its leader took
    toward_destination = goal if following else wrap_angle(math.atan2(dest_y - py, dest_x - px) - h)
    return Situation(i, obs.t, px, py, h, obs.velocity[i, 0], obs.velocity[i, 1], following, lx, ly, distance_error,
                     E_formation, slot, goal, toward_destination, dest_x, dest_y, pursuit, lead_speed)  # fmt: skip


@borrowing_inline
def obstacle_distance(s, obs, params, memory, W):
    """Algorithm 1, line 5: ``D_obstacle``, the nearest of the drone's usable returns (inf: none),
    which it leaves in ``W.returns`` for Algorithms 3 and 4. The leader's body is masked out
    (``leader_mask``), and with ``reciprocal`` the body of every drone heard."""
    config = obs.config
    i = s.i
    r = obs.ranges[i]
    mask_leader(r, W.directions, s.heading, s.following, s.leader_x, s.leader_y,
                config.width / 2.0 + params.leader_mask, W.valid)  # fmt: skip
    if params.reciprocal:
        mask_heard(s, obs, params, W)
    usable_returns(r, W.valid, np.inf, W.returns, W.valid)
    rr = W.returns
    D_obstacle = rr[first_extreme(rr, rr.shape[0], -1.0)]  # rr is inf wherever a return is not valid
    if D_obstacle < np.inf:
        memory.last_sensed[i] = s.t
    return D_obstacle


@borrowing_inline
def mask_heard(s, obs, params, W):
    """Unmark (in ``W.valid``) the returns on the body of every drone ``s.i`` hears: with
    ``reciprocal`` they are avoided as agents, not bent round as obstacles."""
    i = s.i
    reach = obs.config.width / 2.0 + params.leader_mask
    for k in range(obs.neighbour_count[i]):
        unmark_near(obs.ranges[i], W.directions, s.heading, obs.neighbour_position[i, k, 0],
                    obs.neighbour_position[i, k, 1], reach, W.valid)  # fmt: skip


@borrowing_inline
def keep_off(s, obs, params, W, out_velocity):
    """With ``reciprocal``, keep drone ``s.i`` off every drone it hears by ORCA's half-planes
    (``orca_core.orca_line``), in one linear program (``common.obey_together``). A command they
    moved is solved again with :func:`keep_off_returns` first and never relaxed, and one they hold
    below half its speed is asked again turned ``keep_right`` to the right: ORCA's symmetric
    deadlock, 16 drones standing round the centre of ``crossing``, breaks when every drone keeps
    right. A drone nearly still whose every way forward the half-planes close gets the program
    again with the combined radius cut to ``squeeze_keepout``: else it stays there for good."""
    if not params.reciprocal:
        return
    i = s.i
    n = reciprocal_lines(s, obs, params, W, np.inf, 0)
    if n == 0:
        return
    wanted_x, wanted_y = out_velocity[i, 0], out_velocity[i, 1]
    wanted = norm(wanted_x, wanted_y)
    # a command faster than max_speed is the drone's to clip, not the program's
    radius = max(obs.config.max_speed, wanted)
    hard = 0
    obey_together(W.keep_off, n, hard, radius, W.keep_off_result, i, out_velocity)
    if norm(out_velocity[i, 0] - wanted_x, out_velocity[i, 1] - wanted_y) > 1e-9:
        # the drones heard moved the command: again, with what the drone sees kept as well
        out_velocity[i, 0], out_velocity[i, 1] = wanted_x, wanted_y
        hard = keep_off_returns(s, W, obs.config, params.brake_share * obs.config.max_accel, wanted_x, wanted_y,
                                W.keep_off)  # fmt: skip
        n = reciprocal_lines(s, obs, params, W, np.inf, hard)
        obey_together(W.keep_off, n, hard, radius, W.keep_off_result, i, out_velocity)
    if params.keep_right > 0.0 and wanted > params.min_speed:
        got = norm(out_velocity[i, 0], out_velocity[i, 1])
        if got < 0.5 * wanted:
            # held up by the drones it hears: keep right of them, as every drone does
            a = -math.radians(params.keep_right)
            out_velocity[i, 0] = wanted_x * math.cos(a) - wanted_y * math.sin(a)
            out_velocity[i, 1] = wanted_x * math.sin(a) + wanted_y * math.cos(a)
            obey_together(W.keep_off, n, hard, radius, W.keep_off_result, i, out_velocity)
    slow = params.min_speed
    if wanted <= slow or norm(out_velocity[i, 0], out_velocity[i, 1]) >= slow or norm(s.vx, s.vy) >= slow:
        return
    out_velocity[i, 0], out_velocity[i, 1] = wanted_x, wanted_y
    n = reciprocal_lines(s, obs, params, W, params.squeeze_keepout, hard)
    obey_together(W.keep_off, n, hard, radius, W.keep_off_result, i, out_velocity)


@borrowing_inline
def reciprocal_lines(s, obs, params, W, radius_cap, first):
    """ORCA's half-plane for every drone that drone ``s.i`` hears, in ``W.keep_off`` from line
    ``first`` on, the combined radius ``d_u + 2 f_s`` at most ``radius_cap`` m; returns how many
    lines there are then."""
    i = s.i
    config = obs.config
    lines = W.keep_off
    n = first
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    combined = min(config.width + 2.0 * config.safe_distance, radius_cap)
    for k in range(obs.neighbour_count[i]):
        n = orca_line(lines, n, obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1],
                      -obs.neighbour_velocity[i, k, 0], -obs.neighbour_velocity[i, k, 1], combined,
                      1.0 / params.reciprocal_horizon, config.dt, vx, vy)  # fmt: skip
    return n


@borrowing_inline
def keep_off_returns(s, W, config, brake, wanted_x, wanted_y, lines):
    """A keep-off for each of the drone's usable returns (``W.returns``), a still body it could stop
    ``f_s + d_u/2`` short of, or approach as fast as the command ``(wanted_x, wanted_y)`` does if
    that is faster: the drones heard may push the command sideways, never nearer to what the drone
    sees than its own choice. Written from line 0; returns how many."""
    ch, sh = math.cos(s.heading), math.sin(s.heading)
    gap = config.safe_distance + config.width / 2.0
    n = 0
    for b in range(W.returns.shape[0]):
        r = W.returns[b]
        if r < np.inf:
            cx, cy = W.directions[0, b], W.directions[1, b]
            ux, uy = cx * ch - cy * sh, cy * ch + cx * sh
            # the bound is raised to the command's own approach by a body "moving" toward the drone
            extra = max(0.0, wanted_x * ux + wanted_y * uy - math.sqrt(2.0 * brake * max(0.0, r - gap)))
            n = keep_off_line(lines, n, r * ux, r * uy, extra * ux, extra * uy, gap, brake)
    return n


@borrowing_inline
def calculate_formation_error(lx, ly, leader_heading, offset, config, params):
    """E_formation: the distance error to the leader beyond tolerance, or the angular error of
    its bearing beyond its tolerance expressed along the arc at the distance, whichever is larger
    (m). The distance ``R_distance`` and bearing ``R_angular`` are the slot ``offset``'s (forward,
    left) from the leader, in its frame: in a queue ``spacing`` and 0."""
    d = norm(lx, ly)
    want = norm(offset[0], offset[1])
    distance_error = d - want
    bearing = math.atan2(-offset[1], -offset[0])  # the leader seen from the slot, from its heading
    angular_error = abs(wrap_angle(math.atan2(ly, lx) - (leader_heading + bearing))) if d > 1e-9 else 0.0
    E_distance = abs(distance_error) - config.tolerance
    E_angular = want * (angular_error - math.radians(params.angular_tolerance))
    return max(E_distance, E_angular), distance_error


# --- Algorithm 2 ---------------------------------------------------------------------------


@borrowing
def formation(s, target_x, target_y, slot_x, slot_y, config, params):
    """Algorithm 2: accelerate or decelerate from the distance error (eq. 1) and head along
    the bearing to the target (eq. 2, atan2), as the unit vector of eq. 3. The target is the
    leader in a pursuit, else where the slot ``(slot_x, slot_y)`` will be (``head_for``)."""
    speed = s.slot.leader_speed + params.formation_gain * s.distance_error
    # back_off: nearer than the spacing to a leader too slow to open the gap, a pursuer backs away
    speed = min(config.max_speed, max(-config.cruise_speed if params.back_off and s.pursuit else 0.0, speed))
    x = target_x - s.x
    y = target_y - s.y
    angle = math.atan2(y, x)  # eq. 2
    dx, dy = math.cos(angle), math.sin(angle)  # eq. 3
    # do not overshoot: the leader's speed plus a gain on what is left, to the leader in a pursuit;
    # else to the slot along the course, since the point ahead of it is aimed at, not stopped on (a
    # grid follower that came from ahead held lead_time·v_L = 8 m ahead of its slot for good)
    left = norm(x, y) if s.pursuit else (slot_x - s.x) * dx + (slot_y - s.y) * dy
    speed = max(0.0, min(speed, s.slot.leader_speed + params.formation_gain * left))
    return speed * dx, speed * dy


@borrowing_inline
def keep_formation(s, config, params, out_velocity):
    """No obstacle sensed: Algorithm 2 while ``E_formation > 0``; else the formation is not
    changed (with ``cruise``, the leader's velocity and a weak pull to the slot; without, the
    drone's own velocity). Returns the mode."""
    i = s.i
    if s.E_formation > 0.0:
        out_velocity[i, 0], out_velocity[i, 1] = formation(s, s.slot.target_x, s.slot.target_y, s.slot.slot_x,
                                                           s.slot.slot_y, config, params)  # fmt: skip
        return FORMATION
    if not params.cruise:
        out_velocity[i, 0] = s.vx
        out_velocity[i, 1] = s.vy
        return FORMATION
    out_velocity[i, 0] = s.slot.leader_vx + params.cruise_gain * (s.slot.slot_x - s.x)
    out_velocity[i, 1] = s.slot.leader_vy + params.cruise_gain * (s.slot.slot_y - s.y)
    return CRUISE


@borrowing_inline
def lead_to(s, dest_x, dest_y, speed_factor, turn, config, out_velocity):
    """Fly drone ``s.i`` to ``(dest_x, dest_y)`` at its lead speed (scaled), stopping on it, the
    course turned by ``turn`` rad."""
    dist = norm(dest_x - s.x, dest_y - s.y)
    speed = speed_factor * approach_speed(dist, s.lead_speed, config.max_accel, 0.5)
    angle = math.atan2(dest_y - s.y, dest_x - s.x) + turn
    out_velocity[s.i, 0] = speed * math.cos(angle)
    out_velocity[s.i, 1] = speed * math.sin(angle)


# --- Algorithm 3 ---------------------------------------------------------------------------


# Inlined into Algorithm 1 (its only caller): a call here, with the records passed field by field,
# cost coaware 4-7 % of its speed; inlined, the cost is within 2 % and the cold compile no longer.
@borrowing_inline
def collision_aware_formation(s, W, config, params, memory, out_velocity):
    """Algorithm 3: an obstacle is sensed but not critical. If it lies on the way, shift the
    formation toward the side it will be passed on and slow down; the drone's followers follow
    the shifted drone, so the queue bends early. Nothing on the way: the reference formation."""
    aim = Aim(s.goal, s.toward_destination)
    # np.bool_, not a literal: numba would compile choose_course once per literal value
    course = choose_course(s, aim, np.bool_(False), W, config, params, memory)
    if course.side == 0.0:
        shift, factor, weight = 0.0, 1.0, 0.0
    else:
        shift, factor, weight = determine_new_formation(course.distance, course.side, config, params)
    if not s.following:
        lead_to(s, s.slot.target_x, s.slot.target_y, factor, weight * (course.heading - s.goal), config, out_velocity)
        return
    # newTemporaryFormation: the slot moved sideways by `shift`, fed to Formation (line 3)
    leader = (s.x + s.leader_x, s.y + s.leader_y)
    if not s.pursuit:
        # the slot of the shape moved `shift` to the leader's left (slot_behind's sum, term by term)
        h = s.slot.leader_heading
        slot = (s.slot.slot_x - shift * math.sin(h), s.slot.slot_y + shift * math.cos(h))
        target_x, target_y = head_for((s.x, s.y), leader, slot, (s.slot.leader_vx, s.slot.leader_vy), params)
    else:  # the pursuit's bearing turned: the leader moved `shift` to the left of the line to it
        ux, uy = unit(s.leader_x, s.leader_y)
        target_x, target_y = leader[0] - shift * uy, leader[1] + shift * ux
        slot = (target_x, target_y)
    out_velocity[s.i, 0], out_velocity[s.i, 1] = formation(s, target_x, target_y, slot[0], slot[1], config, params)


@borrowing_inline
def determine_new_formation(D_obstacle, side, config, params):
    """Algorithm 3, line 2: the temporary formation is the slot shifted sideways toward the
    side the obstacle will be passed on (away from it), more as it gets closer, and a speed
    factor below one. Returns (shift, speed factor, weight)."""
    span = max(1e-9, config.sensor_range - config.collision_radius)
    weight = min(1.0, max(0.0, (config.sensor_range - D_obstacle) / span))
    return side * params.max_shift * weight, 1.0 - params.aware_slowdown * weight, weight


# --- Algorithm 4 ---------------------------------------------------------------------------


# Inlined into Algorithm 1 (its only caller): a call here, with the records passed field by field,
# cost coaware 4-7 % of its speed; inlined, the cost is within 2 % and the cold compile no longer.
@borrowing_inline
def collision_avoidance(s, W, config, params, memory, out_velocity):
    """Algorithm 4: the obstacle is critically close. Take the course of :func:`choose_course`
    and brake to the free way along it. With ``avoid_toward_slot`` a follower keeps steering to
    its slot at the formation's speed; without, the drone is oblivious of the formation and
    heads for its destination, as the paper has it."""
    toward_slot = s.following and params.avoid_toward_slot
    if toward_slot or not s.following:
        aim = Aim(s.goal, s.toward_destination)
    elif params.avoid_aim_destination:
        to_destination = wrap_angle(math.atan2(s.dest_y - s.y, s.dest_x - s.x) - s.heading)
        aim = Aim(to_destination, to_destination)
    else:  # a follower's destination is its leader: "the followers ... following the leader"
        to_leader = wrap_angle(math.atan2(s.leader_y, s.leader_x) - s.heading)
        aim = Aim(to_leader, to_leader)
    # np.bool_, not a literal: numba would compile choose_course once per literal value
    course = choose_course(s, aim, np.bool_(True), W, config, params, memory).heading
    if toward_slot:
        speed = s.slot.leader_speed + params.formation_gain * s.distance_error
    elif s.following:
        speed = approach_speed(norm(s.dest_x - s.x, s.dest_y - s.y), config.cruise_speed, config.max_accel, 0.5)
    else:
        to_go = norm(s.slot.target_x - s.x, s.slot.target_y - s.y)
        speed = approach_speed(to_go, s.lead_speed, config.max_accel, 0.5)
    speed = min(max(0.0, speed), params.avoid_speed * config.max_speed)
    ahead = free_way(W.returns, W.directions, course, config.width / 2.0 + 0.5 * config.safe_distance)
    margin = config.safe_distance + config.width / 2.0
    brake = params.brake_share * config.max_accel
    speed = min(speed, max(params.min_speed, math.sqrt(2.0 * brake * max(0.0, ahead - margin))))
    out_velocity[s.i, 0] = speed * math.cos(s.heading + course)
    out_velocity[s.i, 1] = speed * math.sin(s.heading + course)


# --- the kernels -----------------------------------------------------------------------------


@njit(cache=True, inline="always")
def coaware_kernel(obs, params, memory, out):
    coaware_kernel_in(new_workspace(obs.beam_angles), obs, params, memory, out)


@borrowing
def coaware_kernel_in(W, obs, params, memory, out):
    """:func:`coaware_kernel` in the :class:`~swarmnav.controllers.coaware.records.CoawareWorkspace` ``W`` (made once
    per run: making its arrays every step cost 5 % of `paper`'s run time). The compiled loop and
    the engine's timing of a decision call this one compiled function."""
    n = obs.position.shape[0]
    # 0 * n: numba would compile _decide_chunk once more for a literal 0
    _decide_chunk(W, 0 * n, n, obs, params, memory, out)


# _nrt=True said outright: the engine's parallel loop calls this one, which makes its chunk's workspace
@njit(cache=True, _nrt=True)
def coaware_range(first, last, obs, params, memory, out):
    """Algorithm 1 for drones ``first`` .. ``last - 1``, in a workspace of their own: the
    controller's ``range_kernel``, which runs it on every core
    (:mod:`swarmnav.controllers.shared.threads`)."""
    decide_chunk(new_workspace(obs.beam_angles), first, last, obs, params, memory, out)


@compiled_only
def decide_chunk(W, first, last, obs, params, memory, out):
    """Algorithm 1 for drones ``first`` .. ``last - 1`` in the workspace ``W`` (one per thread)."""
    for i in range(first, last):
        if not obs.active[i]:
            continue
        mode, following = formation_collision_coawareness(i, obs, params, memory, W, out)
        out.mode[i] = mode
        out.following[i] = following


_decide_chunk = inlined_copy(decide_chunk)


class Coaware(CompiledController):
    """The paper's formation/collision co-awareness, with our documented extras."""

    name = "coaware"
    Params = CoawareParams
    kernel = coaware_kernel
    range_kernel = coaware_range
    new_scratch = workspace
    scratch_kernel = coaware_kernel_in

    @property
    def wanted_neighbours(self) -> int:
        return int(self.params.neighbours) if self.params.reciprocal else 0

    def new_memory(self, n_drones: int) -> CoawareMemory:
        return CoawareMemory(
            side=np.zeros(n_drones),
            side_time=np.zeros(n_drones),
            side_guessed=np.zeros(n_drones, np.bool_),
            last_blocked=np.full(n_drones, -np.inf),
            last_sensed=np.full(n_drones, -np.inf),
            leader_heading=no_leader_heading(n_drones),
            leader_seen=np.full(n_drones, -np.inf),
            leader_gap=np.zeros(n_drones),
            turn_sign=np.zeros(n_drones),
        )


class CoawareLiteral(Coaware):
    """The paper's Algorithms 1-4 as written: coaware with every extra off (the same compiled
    code; only the defaults of its parameters differ, and any can still be set)."""

    name = "coaware-literal"
    Params = CoawareLiteralParams


__all__ = ["LITERAL", "Coaware", "CoawareLiteral", "CoawareLiteralParams", "CoawareParams"]
