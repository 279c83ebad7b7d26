"""``coaware``: the paper's formation/collision co-awareness (ISCSIC 2019), Algorithms 1-4.

Every drone runs :func:`formation_collision_coawareness` (Algorithm 1) on its own observation:

- ``E_formation``: the distance error ``|d - spacing| - tolerance`` and the angular error of the
  leader's bearing from the leader's heading (the drone should sit straight behind it).
- ``D_obstacle``: the nearest beam return, ignoring returns that fall on the tracked leader's
  body (the follower knows where its leader is and must not avoid the drone it follows).
- ``E_collision = R_c - D_obstacle``.
- STATE selects :func:`formation` (Algorithm 2), :func:`collision_aware_formation`
  (Algorithm 3) or :func:`collision_avoidance` (Algorithm 4). A follower within tolerance and
  with nothing sensed keeps its leader's velocity ("the algorithm does not change the
  formation", mode ``cruise``). A drone that does not see its leader leads itself to the
  destination (fail-safe, mode ``self_lead``) and follows again the step it sees it.
- Its sensor ignores the leader's body, so a follower caps its speed of approach to the leader
  (:func:`keep_off_leader`): it could always brake to a stop ``leader_gap`` short of it.
- Other drones move, which one scan does not show: drone-sized returns are tracked from scan
  to scan, and where a moving one will be at the closest approach is added to the scan
  (:func:`~swarmnav.controllers.tracking.track_movers`), so Algorithm 4 goes round that point,
  on the side that widens the miss; and the speed of approach to every tracked drone is capped
  as to the leader (:func:`~swarmnav.controllers.tracking.keep_off_tracks`).

Algorithm 4 works on the beam returns: :func:`detect_edges` groups consecutive returns into
obstacles and decides which of their edges are really visible; :func:`merge_close_obstacles`
applies the gap rule ``D_fs >= 2 f_s + d_u`` (narrower gaps are merged and bypassed by their
outer edges, θ11/θ22 of Fig. 3a); :func:`pass_headings` turns an obstacle into the two
headings that clear it by ``f_s + d_u/2`` on either side, which is exactly the paper's
``a2 < d_u/2 + f_s`` test: the way ahead is blocked when some return lies closer than that to
the line of flight.

Choices the paper leaves open are parameters (:class:`CoawareParams`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from pydantic import Field

from swarmnav.controllers import register
from swarmnav.controllers.base import (
    AVOIDANCE,
    COLLISION_AWARE,
    CRUISE,
    FORMATION,
    SELF_LEAD,
    CompiledController,
    ControllerParams,
)
from swarmnav.controllers.common import approach_speed, cap_approach, slot_behind, unit
from swarmnav.controllers.edges import (
    detect_edges,
    free_way,
    hit_points,
    mask_leader,
    merge_close_obstacles,
    pass_headings,
)
from swarmnav.controllers.tracking import (
    LEFT,
    MAX_BLOBS,
    RIGHT,
    TRACK_FIELDS,
    TRACKS,
    keep_off_tracks,
    reset_tracks,
    track_movers,
)
from swarmnav.geometry import beam_directions, borrowing, norm, wrap_angle


class CoawareParams(ControllerParams):
    """Gains and choices of ``coaware`` that the paper leaves open."""

    formation_gain: float = Field(
        0.8, gt=0, description="eq. 1: speed added per metre of distance error to the leader, 1/s"
    )
    angular_tolerance: float = Field(
        20.0,
        gt=0,
        le=180,
        description="angular part of E_formation: allowed bearing error behind the leader, deg",
    )
    max_shift: float = Field(
        6.0,
        ge=0,
        description="Algorithm 3: largest sideways shift of the slot, m, reached at D_obstacle = R_c",
    )
    aware_slowdown: float = Field(
        0.3,
        ge=0,
        lt=1,
        description="Algorithm 3: share of speed a drone leading itself gives up at "
        "D_obstacle = R_c (followers keep Algorithm 2's speed, so the queue does not stretch)",
    )
    avoid_speed: float = Field(0.6, gt=0, le=1, description="Algorithm 4: top speed as a share of max speed")
    lead_time: float = Field(
        1.0,
        ge=0,
        description="eq. 2: the bearing is taken to where the slot will be after this "
        "long at the leader's velocity, which damps the queue's sideways swing, s",
    )
    heading_smoothing: float = Field(
        0.5,
        ge=0,
        description="time constant of the drone's estimate of its leader's heading, which places the slot, s",
    )
    cruise_gain: float = Field(
        0.3,
        ge=0,
        description="cruise: inside the tolerance the drone keeps its leader's velocity "
        "and drifts back to the slot with this weak gain, 1/s",
    )
    leader_keepout: float = Field(
        6.0,
        ge=0,
        description="Algorithm 2: a follower whose way to the slot passes closer than this "
        "to its leader goes round the leader (its own sensor ignores the leader), m",
    )
    predict_horizon: float = Field(
        2.0,
        ge=0,
        description="a moving return (another drone) that will pass within twice the safety margin sooner "
        "than this is avoided where it will be, not where it is (0: off), s",
    )
    mover_size: float = Field(
        1.5, gt=0, description="only a return no wider than this (m) is tracked as a possible moving drone"
    )
    moving_speed: float = Field(1.0, ge=0, description="a track whose estimated speed is below this stands still, m/s")
    track_gap: float = Field(
        0.15,
        ge=0,
        description="a track not seen for longer than this is dropped; until then it coasts on its velocity "
        "and stays in the scan (a drone can sit between two beams for a few scans), s",
    )
    pass_bias: float = Field(
        0.5,
        ge=0,
        description="a mover is passed on the side that widens the miss, biased this far toward the left "
        "of the relative velocity (the drone's right when they meet), so that two drones meeting head-on "
        "both keep right, m",
    )
    keep_off_tracks: bool = Field(
        True,
        description="a drone caps its speed of approach to every confirmed track as to its leader "
        "(leader_gap, relative to the track's velocity)",
    )
    keep_off_movers_only: bool = Field(
        False,
        description="keep_off_tracks only for tracks moving faster than moving_speed (still ones are left "
        "to the stopping-distance rule)",
    )
    track_confirm: float = Field(3.0, ge=1, description="observations of a track before its velocity is trusted")
    track_memory: float = Field(
        8.0,
        ge=2,
        description="the track filter fits a line over at most this many observations "
        "(more: steadier velocity, slower to follow a turn)",
    )
    leader_gap: float = Field(
        3.0,
        ge=0,
        description="a follower approaches its leader no faster than it could brake to a stop this far "
        "from it (centre to centre; 0 turns the guard off), m",
    )
    brake_share: float = Field(
        0.5,
        gt=0,
        le=1,
        description="share of max_accel assumed for braking: in every mode the speed "
        "is kept low enough to stop before the nearest return in front, v <= sqrt(2 b (D - f_s - d_u/2))",
    )
    corridor_extra: float = Field(
        0.0,
        ge=0,
        description="the way checked for the stopping-distance limit is f_s + d_u/2 plus this on either side, m",
    )
    min_speed: float = Field(0.5, ge=0, description="Algorithm 4: speed never braked below, m/s")
    edge_margin_beams: float = Field(
        1.0,
        ge=0,
        description="extra clearance past a visible edge, in beam spacings (the edge lies "
        "somewhere between the last return and the first miss)",
    )
    gap_edge_uncertainty: float = Field(
        0.5,
        ge=0,
        description="the gap rule measures D_fs less this many beam spacings of arc at each inner edge "
        "(a true edge lies between the last return and the first miss; 0 is the paper's rule as written)",
    )
    collinear_tolerance: float = Field(
        0.5,
        ge=0,
        description="detect_edges: a return this close to the line of the two before it continues the same surface, m",
    )
    leader_mask: float = Field(
        1.0,
        ge=0,
        description="returns within width/2 + this of the tracked leader are the leader, m",
    )
    side_hysteresis: float = Field(
        45.0,
        ge=0,
        description="Algorithm 4: keep the side chosen before unless the other deviates this much less, deg",
    )
    side_memory: float = Field(
        2.0,
        ge=0,
        description="seconds without a blocking obstacle before the chosen side is forgotten",
    )
    side_dwell: float = Field(
        0.5,
        ge=0,
        description="Algorithm 4: a side taken is kept at least this long before an obstacle running out "
        "of the view's edge may switch it, s",
    )
    unblock_margin: float = Field(
        10.0,
        ge=0,
        description="Algorithm 4: while passing an obstacle, the goal counts as clear only this far "
        "outside its cone, deg",
    )
    gap_middle_below: float = Field(
        60.0,
        ge=0,
        description="Algorithm 4: a free gap of headings narrower than this between two "
        "obstacles is flown through its middle, deg",
    )


# per-drone memory
SIDE, SIDE_TIME, LAST_BLOCKED, LEADER_HEADING, MOVER_BEAM, MOVER_SIDE = range(6)
TRACKS_FROM = 6  # the tracks of moving returns follow (controllers.tracking)

MAX_GROUPS = 64


class Workspace(NamedTuple):
    """Scratch arrays for one drone's decision, made once per kernel call and reused for every
    drone (allocating them per drone and step cost more than the decision itself)."""

    scan: np.ndarray  # the drone's returns, with where moving drones will be (track_movers)
    valid: np.ndarray  # returns not masked as the leader
    returns: np.ndarray  # the valid returns, inf elsewhere
    course_returns: np.ndarray  # those nearer than the course horizon
    course_valid: np.ndarray
    points: np.ndarray  # float (2, beams): the hits relative to the drone (edges.hit_points)
    directions: np.ndarray  # float (2, beams): cos and sin of the beam angles
    groups: np.ndarray  # int (2, MAX_GROUPS): first and last beam of each group of returns
    group_edges: np.ndarray  # bool (2, MAX_GROUPS): left and right edge seen
    clusters: np.ndarray  # int (2, MAX_GROUPS): the groups after the gap rule
    cluster_edges: np.ndarray
    cones: np.ndarray  # float (3, MAX_GROUPS): right bound, left bound, nearest return
    order: np.ndarray  # int (MAX_GROUPS): the cones by right bound
    joined: np.ndarray  # float (3, MAX_GROUPS): the joined cones
    joined_beams: np.ndarray  # int (3, MAX_GROUPS): nearest, first and last beam
    joined_edges: np.ndarray  # bool (2, MAX_GROUPS)
    blobs: np.ndarray  # float (2, MAX_BLOBS): drone-sized returns (tracking.find_blobs)
    blob_taken: np.ndarray  # bool (MAX_BLOBS)


@njit(cache=True, inline="always")
def new_workspace(beam_angles):
    """A :class:`Workspace` for a sensor with these beam angles."""
    beams = beam_angles.shape[0]
    return Workspace(
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty(beams),
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty((2, beams)),
        beam_directions(beam_angles),
        np.empty((2, MAX_GROUPS), np.int64),
        np.empty((2, MAX_GROUPS), np.bool_),
        np.empty((2, MAX_GROUPS), np.int64),
        np.empty((2, MAX_GROUPS), np.bool_),
        np.empty((3, MAX_GROUPS)),
        np.empty(MAX_GROUPS, np.int64),
        np.empty((3, MAX_GROUPS)),
        np.empty((3, MAX_GROUPS), np.int64),
        np.empty((2, MAX_GROUPS), np.bool_),
        np.empty((2, MAX_BLOBS)),
        np.empty(MAX_BLOBS, np.bool_),
    )


@borrowing
def usable_returns(r, valid, limit, out, out_valid):
    """``out`` = the returns that are valid and nearer than ``limit``, inf elsewhere;
    ``out_valid`` marks them."""
    for b in range(r.shape[0]):
        out_valid[b] = valid[b] and r[b] < limit
        out[b] = r[b] if out_valid[b] else np.inf


@borrowing
def first_extreme(values, n, sign):
    """Index of the first largest (``sign`` 1) or smallest (-1) of ``values[:n]``, as
    ``np.argmax``/``np.argmin`` (which are not for functions compiled without reference counting)."""
    best = 0
    for q in range(1, n):
        if sign * values[q] > sign * values[best]:
            best = q
    return best


@borrowing
def sort_by(keys, m, order):
    """``order[:m]`` = the indices of ``keys[:m]`` in increasing order (insertion sort: m is a
    handful of cones)."""
    for a in range(m):
        order[a] = a
        b = a
        while b > 0 and keys[order[b - 1]] > keys[a]:
            order[b] = order[b - 1]
            b -= 1
        order[b] = a


@borrowing
def choose_course(r, beta, valid, goal, toward_destination, horizon, commit, config, params, memory, t, W):
    """Algorithm 4's choice of course, relative to the heading.

    Obstacles (after the gap rule) become cones of headings that would pass within
    ``f_s + d_u/2`` of one of their returns; overlapping cones join, so a gap narrower than a
    drone plus two safe distances closes by itself, and the free headings between cones are
    the gaps one can fly through. The course is ``goal`` when it is free. Otherwise the drone
    passes the cone that blocks it on the side deviating least from ``goal`` (kept with
    hysteresis), through the middle of the gap when a gap lies on that side, or, when that
    obstacle shows no edge, on the side of the tangent line to the destination
    (``toward_destination``, relative to the heading), following its boundary.

    ``commit`` is set in collision avoidance: the side chosen then is kept.
    Only returns nearer than ``horizon`` can block: a follower's way leads to its slot, and
    what lies well beyond the slot is its leader's to avoid.

    ``W`` is the drone's scratch :class:`Workspace`.

    Returns:
        (course, distance of the blocking obstacle, side, no visible edge); side is 0 when
        nothing blocks.
    """
    nb = r.shape[0]
    margin = config.safe_distance + config.width / 2.0
    gap_needed = 2.0 * config.safe_distance + config.width
    beam_step = (beta[nb - 1] - beta[0]) / (nb - 1) if nb > 1 else 0.0
    usable_returns(r, valid, horizon, W.course_returns, W.course_valid)
    rr = W.course_returns
    hit_points(rr, W.directions, W.points)
    P = W.points
    g_start, g_end = W.groups[0], W.groups[1]
    g_lv, g_rv = W.group_edges[0], W.group_edges[1]
    n = detect_edges(
        rr,
        beta,
        P,
        W.course_valid,
        config.sensor_range,
        gap_needed,
        params.collinear_tolerance,
        g_start,
        g_end,
        g_lv,
        g_rv,
    )
    c_first, c_last = W.clusters[0], W.clusters[1]
    c_lv, c_rv = W.cluster_edges[0], W.cluster_edges[1]
    m = merge_close_obstacles(
        rr,
        beta,
        P,
        n,
        g_start,
        g_end,
        g_lv,
        g_rv,
        gap_needed,
        params.gap_edge_uncertainty * beam_step,
        True,
        c_first,
        c_last,
        c_lv,
        c_rv,
    )
    # cones of the clusters, joined where they overlap (sweep in order of their right bound)
    lo, hi, near = W.cones[0], W.cones[1], W.cones[2]
    extra = params.edge_margin_beams * beam_step
    for c in range(m):
        lo[c], hi[c] = pass_headings(
            rr,
            beta,
            c_first[c],
            c_last[c],
            margin,
            extra if c_lv[c] else 0.0,
            extra if c_rv[c] else 0.0,
        )
        d = np.inf
        for b in range(c_first[c], c_last[c] + 1):
            d = min(d, rr[b])
        near[c] = d
    sort_by(lo, m, W.order)
    order = W.order
    i_lo, i_hi, i_near = W.joined[0], W.joined[1], W.joined[2]
    i_lv, i_rv = W.joined_edges[0], W.joined_edges[1]
    i_beam, i_first, i_last = W.joined_beams[0], W.joined_beams[1], W.joined_beams[2]
    k = 0 * nb  # 0 * n, not 0: numba would compile the helpers it is passed to once more for a literal
    for q in range(m):
        c = order[q]
        if k > 0 and lo[c] <= i_hi[k - 1]:
            if hi[c] > i_hi[k - 1]:
                i_hi[k - 1] = hi[c]
                i_lv[k - 1] = c_lv[c]
            if near[c] < i_near[k - 1]:
                i_near[k - 1] = near[c]
                i_beam[k - 1] = c_first[c]
            i_first[k - 1] = min(i_first[k - 1], c_first[c])
            i_last[k - 1] = max(i_last[k - 1], c_last[c])
            continue
        i_lo[k], i_hi[k], i_near[k] = lo[c], hi[c], near[c]
        i_lv[k], i_rv[k], i_beam[k] = c_lv[c], c_rv[c], c_first[c]
        i_first[k], i_last[k] = c_first[c], c_last[c]
        k += 1
    blocker = -1
    # a drone already going round something needs the goal clear by a margin before it turns
    # back to it, or it chatters on the cone's boundary
    hold = math.radians(params.unblock_margin) if memory[SIDE] != 0.0 else 0.0
    for q in range(k):
        if i_lo[q] - hold < goal < i_hi[q] + hold:
            blocker = q
    # a goal beyond the edge of the view, past an obstacle that runs out of view on that side,
    # is taken as blocked by it: nothing says the obstacle ends before the goal's bearing
    if blocker < 0 and k > 0:
        top = first_extreme(i_hi, k, 1.0)
        bottom = first_extreme(i_lo, k, -1.0)
        if goal > i_hi[top] and c_last[m - 1] == nb - 1 and not c_lv[m - 1] and goal > beta[nb - 1]:
            blocker = top
        elif goal < i_lo[bottom] and c_first[0] == 0 and not c_rv[0] and goal < beta[0]:
            blocker = bottom
    if blocker < 0:
        if t - memory[LAST_BLOCKED] > params.side_memory:
            memory[SIDE] = 0.0
        return goal, np.inf, 0.0, False
    memory[LAST_BLOCKED] = t
    q = blocker
    if i_lo[q] <= -math.pi and i_hi[q] >= math.pi:
        # surrounded: back away from the nearest return
        b_near = first_extreme(rr, rr.shape[0], -1.0)
        return wrap_angle(beta[b_near] + math.pi), i_near[q], memory[SIDE], True
    left = i_hi[q]
    right = i_lo[q]
    gap_width = math.radians(params.gap_middle_below)
    if q + 1 < k and i_lo[q + 1] - left < gap_width:
        left = 0.5 * (left + i_lo[q + 1])  # a gap on the left: through its middle
    if q > 0 and right - i_hi[q - 1] < gap_width:
        right = 0.5 * (right + i_hi[q - 1])
    no_edge = not i_lv[q] and not i_rv[q]
    side = memory[SIDE]
    mover = int(memory[MOVER_BEAM])
    if i_first[q] <= mover <= i_last[q]:
        side = memory[MOVER_SIDE]  # a moving drone: the side that widens the miss (tracking.py)
    elif no_edge:
        if side == 0.0:
            # the tangent line to the destination: pass on the side it points to, seen from
            # the obstacle's nearest return
            b_near = c_first[0]
            best = np.inf
            for b in range(nb):
                if rr[b] < best and right - margin <= beta[b] <= left + margin:
                    best = rr[b]
                    b_near = b
            side = LEFT if wrap_angle(toward_destination - beta[b_near]) >= 0.0 else RIGHT
    elif (i_last[q] == nb - 1) != (i_first[q] == 0) and (side == 0.0 or t - memory[SIDE_TIME] >= params.side_dwell):
        # the obstacle runs out of the field of view on one side only: how far it reaches there
        # is unknown (its cone ends at the edge of the view, not at the obstacle's), so the
        # drone passes on the other side. Not within side_dwell of the last switch: a drone
        # turning on the spot brings an obstacle into and out of the view's edge at every step,
        # and switched sides at every step with it (a stress world where five drones deadlocked)
        side = RIGHT if i_last[q] == nb - 1 else LEFT
    else:
        dev_left = abs(left - goal)
        dev_right = abs(right - goal)
        hysteresis = math.radians(params.side_hysteresis)
        if side == 0.0:
            side = LEFT if dev_left <= dev_right else RIGHT
        elif not commit or (i_lv[q] and i_rv[q]):
            # close to the obstacle (``commit``) the side taken is kept while it blocks (a drone
            # that changes its mind halfway ends up in front of the obstacle's middle), unless,
            # with the whole obstacle in view, the other side has become much shorter; farther
            # away the choice is revised as more of the obstacle comes into view
            if side == LEFT and dev_left > dev_right + hysteresis:
                side = RIGHT
            elif side == RIGHT and dev_right > dev_left + hysteresis:
                side = LEFT
    if side != memory[SIDE]:
        memory[SIDE] = side
        memory[SIDE_TIME] = t
    course = left if side == LEFT else right
    # a course past ±180° (turning away from a return closer than the margin) is the same turn
    # the short way round for the dynamics; keep it on the chosen side instead
    course = min(math.pi - 1e-3, max(-math.pi + 1e-3, course))
    return course, i_near[q], side, no_edge


# --- the paper's algorithms -----------------------------------------------------------------


@borrowing
def formation(px, py, slot_x, slot_y, leader_speed, distance_error, config, params):
    """Algorithm 2: accelerate or decelerate from the distance error (eq. 1) and head along
    the bearing to the slot (eq. 2, atan2), as the unit vector of eq. 3."""
    speed = leader_speed + params.formation_gain * distance_error
    speed = min(config.max_speed, max(0.0, speed))
    x = slot_x - px
    y = slot_y - py
    angle = math.atan2(y, x)  # eq. 2
    dx, dy = math.cos(angle), math.sin(angle)  # eq. 3
    # do not overshoot a slot that is close: the leader's speed plus a gain on what is left
    speed = min(speed, leader_speed + params.formation_gain * norm(x, y))
    return speed * dx, speed * dy


@borrowing
def determine_new_formation(D_obstacle, side, config, params):
    """Algorithm 3, line 2: the temporary formation is the slot shifted sideways toward the
    side the obstacle will be passed on (away from it), more as it gets closer, and a speed
    factor below one. Returns (shift, speed factor, weight)."""
    span = max(1e-9, config.sensor_range - config.collision_radius)
    weight = min(1.0, max(0.0, (config.sensor_range - D_obstacle) / span))
    return side * params.max_shift * weight, 1.0 - params.aware_slowdown * weight, weight


@borrowing
def calculate_formation_error(lx, ly, leader_heading, config, params):
    """E_formation: distance error beyond tolerance, or the angular error beyond its
    tolerance expressed along the arc at the spacing, whichever is larger (m)."""
    d = norm(lx, ly)
    distance_error = d - config.spacing
    angular_error = abs(wrap_angle(math.atan2(ly, lx) - leader_heading)) if d > 1e-9 else 0.0
    E_distance = abs(distance_error) - config.tolerance
    E_angular = config.spacing * (angular_error - math.radians(params.angular_tolerance))
    return max(E_distance, E_angular), distance_error


@borrowing
def formation_collision_coawareness(
    i,
    t,
    position,
    velocity,
    heading,
    destination,
    leader_visible,
    leader_position,
    leader_velocity,
    leader_heading,
    ranges,
    beam_angles,
    config,
    params,
    memory,
    W,
    out_velocity,
):
    """Algorithm 1 for drone ``i``: returns (mode, following) and writes its velocity."""
    px = position[i, 0]
    py = position[i, 1]
    h = heading[i]
    r = ranges[i]
    beta = beam_angles
    mem = memory[i]
    # Lines 14-17 (fail-safe): lead yourself while the leader is out of sight.
    following = leader_visible[i]
    lx = leader_position[i, 0]
    ly = leader_position[i, 1]
    # Line 4: E_formation, and where the drone is heading for.
    if following:
        psi_leader = smoothed_leader_heading(mem, leader_heading[i], config.dt, params.heading_smoothing)
        E_formation, distance_error = calculate_formation_error(lx, ly, psi_leader, config, params)
        lvx = velocity[i, 0] + leader_velocity[i, 0]
        lvy = velocity[i, 1] + leader_velocity[i, 1]
        leader_speed = norm(lvx, lvy)
        slot_x, slot_y = slot_behind(px + lx, py + ly, psi_leader, config.spacing, 0.0)
        goal_x, goal_y = head_for(px, py, px + lx, py + ly, slot_x, slot_y, lvx, lvy, params)
    else:
        mem[LEADER_HEADING] = np.nan
        psi_leader = 0.0
        slot_x, slot_y = px, py
        E_formation, distance_error = 0.0, 0.0
        lvx = lvy = leader_speed = 0.0
        goal_x, goal_y = destination[i, 0], destination[i, 1]
    # Line 5: D_obstacle and E_collision.
    valid = W.valid
    mask_leader(r, W.directions, h, following, lx, ly, config.width / 2.0 + params.leader_mask, valid)
    own_vx = velocity[i, 0]
    own_vy = velocity[i, 1]
    scan, blobs, taken = W.scan, W.blobs, W.blob_taken
    mem[MOVER_BEAM], mem[MOVER_SIDE] = track_movers(
        px, py, h, own_vx, own_vy, r, beta, W.directions, valid, config, params, mem, TRACKS_FROM, t, scan, blobs, taken
    )
    r = W.scan
    usable_returns(r, valid, np.inf, W.returns, valid)
    rr = W.returns
    D_obstacle = rr[first_extreme(rr, rr.shape[0], -1.0)]  # rr is inf wherever a return is not valid
    obstacle_probable = D_obstacle < np.inf
    E_collision = config.collision_radius - D_obstacle
    goal = wrap_angle(math.atan2(goal_y - py, goal_x - px) - h)
    # the tangent-line rule looks at the destination; a follower's destination is its slot, so
    # that it passes a large obstacle on the side its leader took
    toward_destination = (
        goal if following else wrap_angle(math.atan2(destination[i, 1] - py, destination[i, 0] - px) - h)
    )
    # Lines 6-13: STATE = (0 < E_formation, obstacle probable, 0 < E_collision)
    if E_collision > 0.0:
        collision_avoidance(
            i,
            px,
            py,
            h,
            r,
            beta,
            valid,
            goal,
            toward_destination,
            following,
            leader_speed,
            distance_error,
            goal_x,
            goal_y,
            config,
            params,
            mem,
            t,
            W,
            out_velocity,
        )
        limit_to_stopping_distance(i, h, rr, W.directions, config, params, out_velocity)
        mode = AVOIDANCE
    elif obstacle_probable:
        collision_aware_formation(
            i,
            px,
            py,
            h,
            r,
            beta,
            valid,
            goal,
            toward_destination,
            following,
            leader_speed,
            lvx,
            lvy,
            distance_error,
            lx,
            ly,
            psi_leader,
            D_obstacle,
            goal_x,
            goal_y,
            config,
            params,
            mem,
            t,
            W,
            out_velocity,
        )
        limit_to_stopping_distance(i, h, rr, W.directions, config, params, out_velocity)
        mode = COLLISION_AWARE
    else:
        if t - mem[LAST_BLOCKED] > params.side_memory:
            mem[SIDE] = 0.0
        if not following:
            lead_to_destination(i, px, py, goal_x, goal_y, 1.0, 0.0, config, out_velocity)
            return SELF_LEAD, False
        if E_formation > 0.0:
            vx, vy = formation(px, py, goal_x, goal_y, leader_speed, distance_error, config, params)
            out_velocity[i, 0] = vx
            out_velocity[i, 1] = vy
            mode = FORMATION
        else:
            out_velocity[i, 0] = lvx + params.cruise_gain * (slot_x - px)
            out_velocity[i, 1] = lvy + params.cruise_gain * (slot_y - py)
            mode = CRUISE
    if following:
        keep_off_leader(i, lx, ly, lvx, lvy, config, params, out_velocity)
    keep_off_tracks(i, px, py, mem, TRACKS_FROM, t, config, params, out_velocity)
    return mode, following


@borrowing
def keep_off_leader(i, lx, ly, lvx, lvy, config, params, out_velocity):
    """The follower's sensor ignores its leader's body, so nothing else keeps it off the
    leader: cap the speed of approach to it (relative to the leader's velocity) so that the
    follower could brake to a stop ``leader_gap`` from it, the stopping-distance rule applied to
    the one drone whose position it knows."""
    cap_approach(i, lx, ly, lvx, lvy, params.leader_gap, params.brake_share * config.max_accel, out_velocity)


@borrowing
def head_for(px, py, leader_x, leader_y, slot_x, slot_y, lvx, lvy, params):
    """The point whose bearing Algorithm 2 follows: where the slot will be ``lead_time`` from
    now, or, when the straight way to the slot passes closer than ``leader_keepout`` to the
    leader (a drone joining from ahead or from the side), a waypoint beside the leader."""
    way_x, way_y = around_leader(px, py, leader_x, leader_y, slot_x, slot_y, params.leader_keepout)
    if way_x != slot_x or way_y != slot_y:
        return way_x, way_y
    return slot_x + params.lead_time * lvx, slot_y + params.lead_time * lvy


@borrowing
def around_leader(px, py, leader_x, leader_y, goal_x, goal_y, keepout):
    """Where to head for ``goal`` without passing closer than ``keepout`` to the leader: the
    goal itself, or a waypoint beside the leader on the drone's side of the straight line."""
    ex = goal_x - px
    ey = goal_y - py
    length2 = ex * ex + ey * ey
    if keepout <= 0.0 or length2 < 1e-12:
        return goal_x, goal_y
    u = ((leader_x - px) * ex + (leader_y - py) * ey) / length2
    if u <= 0.0 or u >= 1.0:
        return goal_x, goal_y
    cx = px + u * ex - leader_x
    cy = py + u * ey - leader_y
    if cx * cx + cy * cy >= keepout * keepout:
        return goal_x, goal_y
    # the waypoint: keepout from the leader, perpendicular to the line, on the drone's side
    nx, ny = -ey, ex
    if nx * (px - leader_x) + ny * (py - leader_y) < 0.0:
        nx, ny = -nx, -ny
    nx, ny = unit(nx, ny)
    return leader_x + 1.5 * keepout * nx, leader_y + 1.5 * keepout * ny


@borrowing
def smoothed_leader_heading(mem, measured, dt, time_constant):
    """The drone's low-pass estimate of its leader's heading (first order, on the circle)."""
    if math.isnan(mem[LEADER_HEADING]) or time_constant <= 0.0:
        mem[LEADER_HEADING] = measured
    else:
        alpha = min(1.0, dt / time_constant)
        mem[LEADER_HEADING] = wrap_angle(mem[LEADER_HEADING] + alpha * wrap_angle(measured - mem[LEADER_HEADING]))
    return mem[LEADER_HEADING]


@borrowing
def course_horizon(px, py, goal_x, goal_y, following, config):
    """How far ahead obstacles matter for the course: the whole sensor range for a drone
    leading itself; for a follower, the way to its slot plus the collision radius."""
    if not following:
        return np.inf
    return norm(goal_x - px, goal_y - py) + config.collision_radius


@borrowing
def limit_to_stopping_distance(i, h, rr, directions, config, params, out_velocity):
    """Scale the command down so the drone could brake to a stop ``f_s + d_u/2`` short of the
    first return in its way (the paper's "starts to decelerate" as D_obstacle falls). The way
    is a corridor a little wider than the safety margin along the current heading and along
    the commanded direction (the drone sweeps between them while it turns); a command leading
    away from every return is left alone, so a drone that came too close can still leave."""
    speed = norm(out_velocity[i, 0], out_velocity[i, 1])
    if speed < 1e-12:
        return
    direction = wrap_angle(math.atan2(out_velocity[i, 1], out_velocity[i, 0]) - h)
    margin = config.safe_distance + config.width / 2.0
    half_width = margin + params.corridor_extra
    ahead = min(free_way(rr, directions, 0.0, half_width), free_way(rr, directions, direction, half_width))
    if ahead == np.inf:
        return
    limit = math.sqrt(2.0 * params.brake_share * config.max_accel * max(0.0, ahead - margin))
    limit = max(limit, min(params.min_speed, speed))
    if speed > limit:
        out_velocity[i, 0] *= limit / speed
        out_velocity[i, 1] *= limit / speed


@borrowing
def lead_to_destination(i, px, py, dest_x, dest_y, speed_factor, turn, config, out_velocity):
    """Fly to the destination at cruise speed (scaled), stopping on it, the course turned by
    ``turn`` rad."""
    dist = norm(dest_x - px, dest_y - py)
    speed = speed_factor * approach_speed(dist, config.cruise_speed, config.max_accel, 0.5)
    angle = math.atan2(dest_y - py, dest_x - px) + turn
    out_velocity[i, 0] = speed * math.cos(angle)
    out_velocity[i, 1] = speed * math.sin(angle)


@borrowing
def collision_aware_formation(
    i,
    px,
    py,
    h,
    r,
    beta,
    valid,
    goal,
    toward_destination,
    following,
    leader_speed,
    lvx,
    lvy,
    distance_error,
    lx,
    ly,
    leader_heading,
    D_obstacle,
    goal_x,
    goal_y,
    config,
    params,
    mem,
    t,
    W,
    out_velocity,
):
    """Algorithm 3: an obstacle is sensed but not critical. If it lies on the way, shift the
    formation toward the side it will be passed on and slow down; the drone's followers follow
    the shifted drone, so the queue bends early. Nothing on the way: the reference formation."""
    course, D_block, side, _ = choose_course(
        r,
        beta,
        valid,
        goal,
        toward_destination,
        course_horizon(px, py, goal_x, goal_y, following, config),
        np.bool_(False),  # not a literal: numba would compile choose_course once per literal value
        config,
        params,
        mem,
        t,
        W,
    )
    if side == 0.0:
        shift, factor, weight = 0.0, 1.0, 0.0
    else:
        shift, factor, weight = determine_new_formation(D_block, side, config, params)
    if not following:
        lead_to_destination(i, px, py, goal_x, goal_y, factor, weight * (course - goal), config, out_velocity)
        return
    # newTemporaryFormation: the slot moved sideways by `shift`, fed to Formation (line 3)
    slot_x, slot_y = slot_behind(px + lx, py + ly, leader_heading, config.spacing, shift)
    slot_x, slot_y = head_for(px, py, px + lx, py + ly, slot_x, slot_y, lvx, lvy, params)
    vx, vy = formation(px, py, slot_x, slot_y, leader_speed, distance_error, config, params)
    out_velocity[i, 0] = vx
    out_velocity[i, 1] = vy


@borrowing
def collision_avoidance(
    i,
    px,
    py,
    h,
    r,
    beta,
    valid,
    goal,
    toward_destination,
    following,
    leader_speed,
    distance_error,
    goal_x,
    goal_y,
    config,
    params,
    mem,
    t,
    W,
    out_velocity,
):
    """Algorithm 4: the obstacle is critically close; the formation is ignored. Take the course
    of :func:`choose_course` and brake to the free way along it."""
    course, _, _, _ = choose_course(
        r,
        beta,
        valid,
        goal,
        toward_destination,
        course_horizon(px, py, goal_x, goal_y, following, config),
        np.bool_(True),  # not a literal: numba would compile choose_course once per literal value
        config,
        params,
        mem,
        t,
        W,
    )
    if following:
        speed = leader_speed + params.formation_gain * distance_error
    else:
        dist = norm(goal_x - px, goal_y - py)
        speed = approach_speed(dist, config.cruise_speed, config.max_accel, 0.5)
    speed = min(max(0.0, speed), params.avoid_speed * config.max_speed)
    rr = W.returns
    ahead = free_way(rr, W.directions, course, config.width / 2.0 + 0.5 * config.safe_distance)
    margin = config.safe_distance + config.width / 2.0
    brake = params.brake_share * config.max_accel
    speed = min(speed, max(params.min_speed, math.sqrt(2.0 * brake * max(0.0, ahead - margin))))
    out_velocity[i, 0] = speed * math.cos(h + course)
    out_velocity[i, 1] = speed * math.sin(h + course)


@njit(cache=True, inline="always")
def coaware_kernel(
    t,
    position,
    velocity,
    heading,
    destination,
    leader_visible,
    leader_position,
    leader_velocity,
    leader_heading,
    ranges,
    beam_angles,
    active,
    config,
    params,
    memory,
    out_velocity,
    out_mode,
    out_following,
):
    coaware_kernel_in(new_workspace(beam_angles), t, position, velocity, heading, destination, leader_visible,
                      leader_position, leader_velocity, leader_heading, ranges, beam_angles, active, config, params,
                      memory, out_velocity, out_mode, out_following)  # fmt: skip


@njit(cache=True, inline="always")
def coaware_kernel_in(
    W,
    t,
    position,
    velocity,
    heading,
    destination,
    leader_visible,
    leader_position,
    leader_velocity,
    leader_heading,
    ranges,
    beam_angles,
    active,
    config,
    params,
    memory,
    out_velocity,
    out_mode,
    out_following,
):
    """:func:`coaware_kernel` in the :class:`Workspace` ``W`` (made once per advance() call:
    making its arrays every step cost 5 % of `paper`'s run time)."""
    n = position.shape[0]
    # 0 * n: numba would compile _decide_chunk once more for a literal 0
    _decide_chunk(W, 0 * n, n, t, position, velocity, heading, destination, leader_visible, leader_position,
                  leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory, out_velocity,
                  out_mode, out_following)  # fmt: skip


@njit(cache=True, parallel=True)
def coaware_kernel_parallel(
    chunks,
    t,
    position,
    velocity,
    heading,
    destination,
    leader_visible,
    leader_position,
    leader_velocity,
    leader_heading,
    ranges,
    beam_angles,
    active,
    config,
    params,
    memory,
    out_velocity,
    out_mode,
    out_following,
):
    """:func:`coaware_kernel` with the drones split into ``chunks`` chunks, one per thread."""
    n = position.shape[0]
    for c in prange(chunks):
        _decide_chunk(new_workspace(beam_angles), c * n // chunks, (c + 1) * n // chunks, t, position, velocity,
                      heading, destination, leader_visible, leader_position, leader_velocity, leader_heading, ranges,
                      beam_angles, active, config, params, memory, out_velocity, out_mode, out_following)  # fmt: skip


@njit(cache=True, inline="always")
def _decide_chunk(W, first, last, t, position, velocity, heading, destination, leader_visible, leader_position,
                  leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory, out_velocity,
                  out_mode, out_following):  # fmt: skip
    """Algorithm 1 for drones ``first`` .. ``last - 1`` in the :class:`Workspace` ``W`` (one per thread)."""
    for i in range(first, last):
        if not active[i]:
            continue
        mode, following = formation_collision_coawareness(
            i,
            t,
            position,
            velocity,
            heading,
            destination,
            leader_visible,
            leader_position,
            leader_velocity,
            leader_heading,
            ranges,
            beam_angles,
            config,
            params,
            memory,
            W,
            out_velocity,
        )
        out_mode[i] = mode
        out_following[i] = following


@register
class Coaware(CompiledController):
    """The paper's formation/collision co-awareness."""

    name = "coaware"
    Params = CoawareParams
    kernel = coaware_kernel
    parallel_kernel = coaware_kernel_parallel
    new_scratch = new_workspace
    scratch_kernel = coaware_kernel_in
    memory_width = TRACKS_FROM + TRACKS * TRACK_FIELDS

    def reset(self, n_drones, config) -> None:
        super().reset(n_drones, config)
        self.memory[:, LAST_BLOCKED] = -np.inf
        self.memory[:, LEADER_HEADING] = np.nan
        reset_tracks(self.memory, TRACKS_FROM)


__all__ = ["Coaware", "CoawareParams", "unit"]
