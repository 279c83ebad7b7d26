"""Algorithm 4's choice of course for ``coaware`` (numba, per drone): the scan's returns grouped
into obstacles with their visible edges (line 2), the gap rule between neighbours (lines 4-10),
each obstacle turned into the cone of headings that would pass within ``f_s + d_u/2`` of one of
its returns, and the side to pass the one in the way on (lines 11-16), with our extras for an
obstacle that runs out of the view (``out_of_view_rules``) and for a side kept (``remember_side``).
:mod:`~swarmnav.controllers.coaware.decision` calls :func:`choose_course` from
Algorithms 3 and 4; docs/method.md says what each rule does and why."""

from __future__ import annotations

import math

import numpy as np

from swarmnav.controllers.coaware.records import Course
from swarmnav.controllers.shared.edges import Scan, detect_edges, hit_points, merge_close_obstacles, pass_headings
from swarmnav.core.geometry import norm, wrap_angle
from swarmnav.core.jit import borrowing, borrowing_inline

# at most this many obstacles in a scan (groups of returns, clusters, cones)
MAX_GROUPS = 64
# the sides an obstacle is passed on
LEFT = 1.0
RIGHT = -1.0


# --- small helpers -------------------------------------------------------------------------


@borrowing_inline
def usable_returns(r, valid, limit, out, out_valid):
    """``out`` = the returns that are valid and nearer than ``limit``, inf elsewhere;
    ``out_valid`` marks them."""
    for b in range(r.shape[0]):
        out_valid[b] = valid[b] and r[b] < limit
        out[b] = r[b] if out_valid[b] else np.inf


@borrowing_inline
def first_extreme(values, n, sign):
    """Index of the first largest (``sign`` 1) or smallest (-1) of ``values[:n]``, as
    ``np.argmax``/``np.argmin`` (which are not for functions compiled without reference counting)."""
    best = 0
    for q in range(1, n):
        if sign * values[q] > sign * values[best]:
            best = q
    return best


@borrowing_inline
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


# --- the course ----------------------------------------------------------------------------


@borrowing
def choose_course(s, aim, commit, W, config, params, memory):
    """Algorithm 4's choice of course, relative to the heading, as a
    :class:`~swarmnav.controllers.coaware.records.Course`: where to fly, the distance of the obstacle in the way,
    the side it is passed on (0: nothing is in the way) and whether it shows no visible edge.

    Obstacles (after the gap rule) become cones of headings that would pass within
    ``f_s + d_u/2`` of one of their returns; overlapping cones join, so a gap narrower than a
    drone plus two safe distances closes by itself, and the free headings between cones are the
    gaps one can fly through. The course is ``aim.goal`` when it is free. ``commit`` is set in
    collision avoidance: the side chosen then is kept (with ``remember_side``).
    """
    i = s.i
    m, k = obstacles_in_view(W, config, params)  # lines 2 and 4-10
    q = obstacle_in_the_way(s, aim.goal, m, k, W, params, memory)  # a2 < d_u/2 + f_s
    if q < 0:
        forget_side(s, params, memory)
        return Course(aim.goal, np.inf, 0.0, False)
    memory.last_blocked[i] = s.t
    cones = W.joined
    # the side taken before: the tangent line's (lines 14-16: "the path is followed accordingly")
    # is kept while the obstacle blocks; the others only with remember_side
    side = memory.side[i]
    # lines 5-7: a gap beside it is flown through its middle
    left, right, gap_left, gap_right = passing_headings(q, k, cones, params)
    no_edge = not cones.left_visible[q] and not cones.right_visible[q]
    guessed = False
    if gap_left != gap_right:
        # lines 4-7: more than one obstacle, and the gap beside this one is passable (the gap rule
        # kept them apart): "align the UAV to pass through the obstacles"
        side = LEFT if gap_left else RIGHT
    elif no_edge:
        if side == 0.0:  # lines 14-16
            side = tangent_line_side(aim.toward_destination, left, right, W, config)
            guessed = True
        else:
            guessed = memory.side_guessed[i]
    elif (
        params.out_of_view_rules
        and runs_out_of_view_on_one_side(q, W)
        and (side == 0.0 or s.t - memory.side_time[i] >= params.side_dwell)
    ):
        # how far it reaches there is unknown (its cone ends at the edge of the view, not at the
        # obstacle's), so the drone passes on the other side. Not within side_dwell of the last
        # switch: a drone turning on the spot brings an obstacle into and out of the view's edge
        # at every step, and switched sides at every step with it (a stress world where five
        # drones deadlocked)
        side = RIGHT if cones.last[q] == W.beam_angles.shape[0] - 1 else LEFT
    else:  # lines 11-13
        # the tangent line's side is a guess, made while no edge was in view: every obstacle first
        # sighted at the edge of the range looks so (ring-corridor seed 2: a wall's two returns at
        # 39.7 m, the guess held by side_hysteresis round a 240 m block beside a 25 m corridor)
        taken = side if params.remember_side and not memory.side_guessed[i] else 0.0
        # on the spot the view sweeps round the drone, and a side switched there turns it back
        kept = params.turn_one_way and on_the_spot(s, params)
        side = least_deviation_side(aim.goal, left, right, taken, kept or commit and not (
            cones.left_visible[q] and cones.right_visible[q]), params)  # fmt: skip
    memory.side_guessed[i] = guessed
    if side != memory.side[i]:
        memory.side[i] = side
        memory.side_time[i] = s.t
    heading = left if side == LEFT else right
    # a course past ±180° (turning away from a return closer than the margin) is the same turn
    # the short way round for the dynamics; keep it on the chosen side instead
    heading = min(math.pi - 1e-3, max(-math.pi + 1e-3, heading))
    return Course(heading, cones.near[q], side, no_edge)


@borrowing_inline
def obstacles_in_view(W, config, params):
    """Algorithm 4, line 2 and lines 4-10: the usable returns (``W.returns``) grouped into
    obstacles with their visible edges, neighbours merged by the gap rule, and each cluster's
    cone of headings, overlapping cones joined (into ``W.joined``). Returns (clusters, cones)."""
    nb = W.beam_angles.shape[0]
    beta = W.beam_angles
    gap_needed = 2.0 * config.safe_distance + config.width
    beam_step = (beta[nb - 1] - beta[0]) / (nb - 1) if nb > 1 else 0.0
    rr = W.returns
    hit_points(rr, W.directions, W.points)
    scan = Scan(rr, beta, W.points, W.valid)
    n = detect_edges(scan, config.sensor_range, gap_needed, params.collinear_tolerance, W.groups)
    # merge when D_fs < the threshold: 2 f_s + d_u; or D_fs <= R_c, Algorithm 4 line 6 as written
    threshold = np.nextafter(config.collision_radius, np.inf) if params.paper_gap_rule else gap_needed
    m = merge_close_obstacles(scan, W.groups, n, threshold, params.merge_unseen_gaps, W.clusters)
    cones_of_clusters(m, rr, beam_step, W, config, params)
    return m, join_cones(m, W)


@borrowing_inline
def cones_of_clusters(m, rr, beam_step, W, config, params):
    """``W.cluster_cones``: for each of the ``m`` clusters, the headings that pass it by
    ``f_s + d_u/2`` (``edge_margin_beams`` more past a visible edge) and its nearest return."""
    margin = config.safe_distance + config.width / 2.0
    extra = params.edge_margin_beams * beam_step
    clusters, bounds = W.clusters, W.cluster_cones
    for c in range(m):
        first, last = clusters.first[c], clusters.last[c]
        bounds[0, c], bounds[1, c] = pass_headings(rr, W.beam_angles, first, last, margin,
                                                   extra if clusters.left_visible[c] else 0.0,
                                                   extra if clusters.right_visible[c] else 0.0)  # fmt: skip
        d = np.inf
        for b in range(first, last + 1):
            d = min(d, rr[b])
        bounds[2, c] = d


@borrowing_inline
def join_cones(m, W):
    """``W.joined``: the cones of the ``m`` clusters joined where they overlap (a sweep in order
    of their right bound); returns how many are left."""
    clusters, bounds, joined, order = W.clusters, W.cluster_cones, W.joined, W.order
    right, left, near = bounds[0], bounds[1], bounds[2]
    sort_by(right, m, order)
    k = 0 * m  # 0 * n, not 0: numba would compile the helpers it is passed to once more for a literal
    for q in range(m):
        c = order[q]
        if k > 0 and right[c] <= joined.left[k - 1]:
            if left[c] > joined.left[k - 1]:
                joined.left[k - 1] = left[c]
                joined.left_visible[k - 1] = clusters.left_visible[c]
            if near[c] < joined.near[k - 1]:
                joined.near[k - 1] = near[c]
            joined.first[k - 1] = min(joined.first[k - 1], clusters.first[c])
            joined.last[k - 1] = max(joined.last[k - 1], clusters.last[c])
            continue
        joined.right[k], joined.left[k], joined.near[k] = right[c], left[c], near[c]
        joined.left_visible[k], joined.right_visible[k] = clusters.left_visible[c], clusters.right_visible[c]
        joined.first[k], joined.last[k] = clusters.first[c], clusters.last[c]
        k += 1
    return k


@borrowing_inline
def obstacle_in_the_way(s, goal, m, k, W, params, memory):
    """The joined cone that holds the heading ``goal`` (the paper's ``a2 < d_u/2 + f_s``: flying
    that way would pass too close to one of its returns), or -1. A drone already going round
    something (``remember_side``) needs the goal clear by ``unblock_margin`` before it turns back
    to it, or it chatters on the cone's boundary. With ``out_of_view_rules``, a goal beyond the
    edge of the view, past an obstacle that runs out of view on that side, is taken as blocked
    by it: nothing says the obstacle ends before the goal's bearing."""
    cones, clusters, beta = W.joined, W.clusters, W.beam_angles
    nb = beta.shape[0]
    remembering = params.remember_side and memory.side[s.i] != 0.0
    hold = math.radians(params.unblock_margin) if remembering else 0.0
    blocker = -1
    for q in range(k):
        if cones.right[q] - hold < goal < cones.left[q] + hold:
            blocker = q
    if blocker < 0 and k > 0 and params.out_of_view_rules:
        if goal > beta[nb - 1] and clusters.last[m - 1] == nb - 1 and not clusters.left_visible[m - 1]:
            top = first_extreme(cones.left, k, 1.0)
            if goal > cones.left[top]:
                blocker = top
        elif goal < beta[0] and clusters.first[0] == 0 and not clusters.right_visible[0]:
            bottom = first_extreme(cones.right, k, -1.0)
            if goal < cones.right[bottom]:
                blocker = bottom
    return blocker


@borrowing_inline
def passing_headings(q, k, cones, params):
    """The headings that pass cone ``q`` on its left and on its right, and whether a gap lies on
    either side: where a gap narrower than ``gap_middle_below`` separates it from the next cone,
    the heading goes through the middle of that gap (Algorithm 4, line 7: "align the UAV to pass
    through the obstacles")."""
    left = cones.left[q]
    right = cones.right[q]
    gap_width = math.radians(params.gap_middle_below)
    gap_left = q + 1 < k and cones.right[q + 1] - left < gap_width
    gap_right = q > 0 and right - cones.left[q - 1] < gap_width
    if gap_left:
        left = 0.5 * (left + cones.right[q + 1])
    if gap_right:
        right = 0.5 * (right + cones.left[q - 1])
    return left, right, gap_left, gap_right


@borrowing_inline
def tangent_line_side(toward_destination, left, right, W, config):
    """Algorithm 4, lines 14-16: an obstacle with no visible edge is passed on the side the
    tangent line to the destination points to, seen from its nearest return. (The nearest return
    is looked for within ``f_s + d_u/2`` *radians* of the cone: a wide window, kept as it was.)"""
    margin = config.safe_distance + config.width / 2.0
    rr, beta = W.returns, W.beam_angles
    b_near = W.clusters.first[0]
    best = np.inf
    for b in range(beta.shape[0]):
        if rr[b] < best and right - margin <= beta[b] <= left + margin:
            best = rr[b]
            b_near = b
    return LEFT if wrap_angle(toward_destination - beta[b_near]) >= 0.0 else RIGHT


@borrowing_inline
def runs_out_of_view_on_one_side(q, W):
    """Whether joined cone ``q``'s obstacle reaches the edge of the field of view on one side only."""
    return runs_out_of_view_on(q, LEFT, W) != runs_out_of_view_on(q, RIGHT, W)


@borrowing_inline
def runs_out_of_view_on(q, side, W):
    """Whether joined cone ``q`` reaches the edge of the field of view on ``side`` (LEFT: its last,
    leftmost beam; RIGHT: its first). Passing it on that side turns the drone back past the edge,
    through whatever lies there unseen."""
    return W.joined.last[q] == W.beam_angles.shape[0] - 1 if side == LEFT else W.joined.first[q] == 0


@borrowing_inline
def on_the_spot(s, params):
    """Whether drone ``s.i`` is slower than ``min_speed``: a turn there sweeps its view round it
    without moving it (``turn_one_way``)."""
    return norm(s.vx, s.vy) <= params.min_speed


@borrowing_inline
def least_deviation_side(goal, left, right, side, commit, params):
    """Algorithm 4, lines 11-13: pass on the side whose heading deviates least from ``goal``. A
    side already taken (``side``) is kept unless the other deviates ``side_hysteresis`` less,
    and not switched at all while ``commit`` (close to an obstacle not wholly in view: a drone
    that changes its mind halfway ends up in front of the obstacle's middle)."""
    dev_left = abs(left - goal)
    dev_right = abs(right - goal)
    hysteresis = math.radians(params.side_hysteresis)
    if side == 0.0:
        return LEFT if dev_left <= dev_right else RIGHT
    if not commit:
        if side == LEFT and dev_left > dev_right + hysteresis:
            return RIGHT
        if side == RIGHT and dev_right > dev_left + hysteresis:
            return LEFT
    return side


@borrowing_inline
def forget_side(s, params, memory):
    """The side taken round an obstacle is forgotten ``side_memory`` after the last one blocked."""
    if s.t - memory.last_blocked[s.i] > params.side_memory:
        memory.side[s.i] = 0.0

