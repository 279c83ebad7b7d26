"""Reading obstacles out of beam returns, for Algorithm 4 (and the force-field baseline):
group returns into obstacles and find their visible edges, merge neighbours whose gap is too
narrow, and turn an obstacle into the cone of headings that would pass too close to it.

All functions work on one drone's returns ``r`` (inf = none) and beam angles ``beta``
(relative to the heading, rightmost first), as numba kernels; the grouping ones on a
:class:`~swarmnav.controllers.shared.edges.Scan` and :class:`~swarmnav.controllers.shared.edges.Groups`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from swarmnav.core.geometry import norm
from swarmnav.core.jit import borrowing, borrowing_inline


class Groups(NamedTuple):
    """Obstacles read out of one scan, each a run of neighbouring beams (G of them at most)."""

    first: np.ndarray  # (G,) int64: its rightmost beam
    last: np.ndarray  # (G,) int64: its leftmost beam (angles grow counter-clockwise)
    left_visible: np.ndarray  # (G,) bool: the sensor saw its left edge end
    right_visible: np.ndarray  # (G,) bool: and its right edge


class Cones(NamedTuple):
    """Obstacles as cones of headings that would pass too close to them (G of them at most)."""

    right: np.ndarray  # (G,) float64, rad: the heading that passes it on its right, relative to the drone's
    left: np.ndarray  # (G,) float64, rad: and on its left
    near: np.ndarray  # (G,) float64, m: its nearest return
    first: np.ndarray  # (G,) int64: its rightmost beam
    last: np.ndarray  # (G,) int64: its leftmost beam
    left_visible: np.ndarray  # (G,) bool
    right_visible: np.ndarray  # (G,) bool


class Scan(NamedTuple):
    """One drone's returns, as the edge kernels read them."""

    r: np.ndarray  # (B,) float64, m: the returns used, inf elsewhere
    beta: np.ndarray  # (B,) float64, rad: the beam angles, relative to the heading
    points: np.ndarray  # (2, B) float64, m: each hit relative to the drone, heading along x
    valid: np.ndarray  # (B,) bool: the returns used


@borrowing
def detect_edges(scan, sensor_range, link, collinear_tolerance, groups):
    """Group consecutive returns into obstacles (Algorithm 4, line 2).

    Beams ``b`` and ``b + 1`` see the same obstacle when both return and their hit points are
    closer than ``link`` (a gap narrower than that cannot be flown through anyway), or the hit
    of ``b + 1`` continues the line through the two hits before it (an oblique wall). An edge
    is *visible* when the sensor saw the surface end: the next beam misses although the
    surface, extended, would have been within range; or the next beam sees something farther
    (this obstacle occludes it). An edge at the end of the field of view, or next to a nearer
    obstacle, is not visible.

    Args:
        scan: the returns to use (:class:`~swarmnav.controllers.shared.edges.Scan`: ``valid`` False for masked ones).
        groups: filled with each group's first and last beam and edge visibility (the left edge
            is the group's last beam, angles growing counter-clockwise).

    Returns:
        The number of groups.
    """
    r, valid = scan.r, scan.valid
    g_start, g_end = groups.first, groups.last
    nb = r.shape[0]
    n = 0 * nb  # 0 * n, not 0: numba would compile the helpers it is passed to once more for a literal
    b = 0 * nb
    while b < nb:
        if not valid[b]:
            b += 1
            continue
        start = b
        while b + 1 < nb and valid[b + 1] and _same_surface(scan, start, b, link, collinear_tolerance):
            b += 1
        if n < g_start.shape[0]:
            g_start[n] = start
            g_end[n] = b
            n += 1
        b += 1
    for g in range(n):
        outward = 1 + 0 * nb  # one specialisation of _edge_visible, not one per literal step
        groups.left_visible[g] = _edge_visible(scan, g_end[g], g_start[g], outward, sensor_range)
        groups.right_visible[g] = _edge_visible(scan, g_start[g], g_end[g], -outward, sensor_range)
    return n


@borrowing
def hit_points(r, directions, out):
    """``out`` (2, beams) = each beam's hit relative to the drone, heading along x (inf or nan
    where nothing is hit: only finite returns are ever read)."""
    for b in range(r.shape[0]):
        out[0, b] = r[b] * directions[0, b]
        out[1, b] = r[b] * directions[1, b]


@borrowing
def _point(P, b):
    return P[0, b], P[1, b]


@borrowing
def _same_surface(scan, start, b, link, collinear_tolerance):
    """Whether the hits of beams b and b + 1 lie on one surface: closer together than
    ``link``, or at a range step below ``2 link`` (nothing seen between them), or in line with
    the two hits before or after them (an oblique wall)."""
    r, P = scan.r, scan.points
    x1, y1 = _point(P, b)
    x2, y2 = _point(P, b + 1)
    if norm(x2 - x1, y2 - y1) < link or abs(r[b + 1] - r[b]) < 2.0 * link:
        return True
    nb = r.shape[0]
    if b - 1 >= start and _in_line(P, b - 1, b, b + 1, collinear_tolerance):
        return True
    if b + 2 < nb and r[b + 2] < np.inf and _in_line(P, b + 2, b + 1, b, collinear_tolerance):
        return True
    return False


@borrowing
def _in_line(P, a, b, c, tolerance):
    """Whether hit c continues the line from hit a through hit b."""
    x0, y0 = _point(P, a)
    x1, y1 = _point(P, b)
    x2, y2 = _point(P, c)
    ex = x1 - x0
    ey = y1 - y0
    length = norm(ex, ey)
    if length < 1e-9:
        return False
    off = abs((x2 - x0) * ey - (y2 - y0) * ex) / length
    ahead = (x2 - x1) * ex + (y2 - y1) * ey > 0.0
    return ahead and off < tolerance + 0.05 * norm(x2 - x1, y2 - y1)


@borrowing
def _edge_visible(scan, edge, inner, step, sensor_range):
    """Whether the group's edge at beam ``edge`` (``inner`` is its other end, ``step`` the
    outward direction) is where the obstacle really ends."""
    r, beta, P, valid = scan
    nxt = edge + step
    if nxt < 0 or nxt >= r.shape[0]:
        return False
    if valid[nxt] and r[nxt] < np.inf:
        return r[nxt] > r[edge]
    if r[nxt] < np.inf:
        return False  # masked return (the leader) next to it: cannot tell
    if edge == inner:
        return True
    xa, ya = _point(P, edge - step)
    xb, yb = _point(P, edge)
    # where would the surface through the last two hits cross the next beam?
    dx = math.cos(beta[nxt])
    dy = math.sin(beta[nxt])
    ex = xb - xa
    ey = yb - ya
    denom = dx * ey - dy * ex
    if abs(denom) < 1e-12:
        return False
    t = (xa * ey - ya * ex) / denom
    return 0.0 < t < sensor_range


@njit(cache=True)
def clearance_angle(distance, margin):
    """Angle that clears a point at ``distance`` by ``margin``; past 90° when closer than
    ``margin``, so that the drone turns away."""
    if distance > margin:
        return math.asin(margin / distance)
    return 0.5 * math.pi * (1.0 + min(1.0, (margin - distance) / margin))


@borrowing
def pass_headings(r, beta, first, last, margin, left_extra, right_extra):
    """Headings (relative to the drone's) that pass the obstacle made of beams first..last on
    its right (ψ_R) and on its left (ψ_L), clearing every return by ``margin``."""
    psi_left = -np.inf
    psi_right = np.inf
    for b in range(first, last + 1):
        if r[b] == np.inf:
            continue
        c = clearance_angle(r[b], margin)
        psi_left = max(psi_left, beta[b] + c)
        psi_right = min(psi_right, beta[b] - c)
    return psi_right - right_extra, psi_left + left_extra


@borrowing
def merge_close_obstacles(scan, groups, n, gap_needed, merge_unseen, clusters):
    """Apply the gap rule to neighbouring obstacles (Algorithm 4, lines 4-10).

    ``D_fs`` is the distance between the inner edges of two neighbouring ``groups``; below
    ``gap_needed`` they become one obstacle, bypassed by its outer edges (θ11, θ22). With
    ``merge_unseen`` a gap whose inner edges were not both seen to end is closed too, unless the
    free beams between them span at least ``gap_needed`` at the obstacles' distance.

    Returns:
        The number of clusters written into ``clusters``.
    """
    r, beta, P = scan.r, scan.beta, scan.points
    c_first, c_last, c_left_visible, c_right_visible = clusters
    m = 0
    for g in range(n):
        if m > 0:
            a = c_last[m - 1]
            b = groups.first[g]
            xa, ya = _point(P, a)
            xb, yb = _point(P, b)
            D_fs = norm(xb - xa, yb - ya)
            # a gap is measured only between edges the sensor saw end; an occluded inner edge
            # hides how wide the gap is, so the two are taken as one obstacle, unless the beams
            # between them, all free to the sensor's range, already leave the gap open where
            # the obstacles are (a hidden surface lies beyond those beams' range)
            seen = c_left_visible[m - 1] and groups.right_visible[g]
            free_arc = (beta[b - 1] - beta[a + 1]) * min(r[a], r[b]) if b - a >= 2 else -np.inf
            if D_fs < gap_needed or (merge_unseen and not seen and free_arc < gap_needed):
                c_last[m - 1] = groups.last[g]
                c_left_visible[m - 1] = groups.left_visible[g]
                continue
        c_first[m] = groups.first[g]
        c_last[m] = groups.last[g]
        c_right_visible[m] = groups.right_visible[g]
        c_left_visible[m] = groups.left_visible[g]
        m += 1
    return m


@borrowing
def a1_a2(r, beta, first, last, course, margin):
    """The paper's a1/a2: the smallest sideways distance of the obstacle's returns from the
    line of flight ``course`` (relative to the heading), on the left (a1) and the right (a2),
    counting only returns ahead; inf when there are none on that side."""
    a1 = np.inf
    a2 = np.inf
    for b in range(first, last + 1):
        if r[b] == np.inf:
            continue
        along = r[b] * math.cos(beta[b] - course)
        side = r[b] * math.sin(beta[b] - course)
        if along < -margin:
            continue
        if side >= 0.0:
            a1 = min(a1, side)
        else:
            a2 = min(a2, -side)
    return a1, a2


@borrowing
def free_way(r, directions, course, half_width):
    """Distance ahead along ``course`` to the first return inside a corridor of
    ``half_width`` (inf if clear); ``directions`` are the beams' (cos, sin), (2, beams)."""
    best = np.inf
    cc = math.cos(course)
    sc = math.sin(course)
    for b in range(r.shape[0]):
        if r[b] == np.inf:
            continue
        # the hit in the frame of the course: the beam's direction turned by -course
        along = r[b] * (directions[0, b] * cc + directions[1, b] * sc)
        side = r[b] * (directions[1, b] * cc - directions[0, b] * sc)
        if along > 0.0 and abs(side) < half_width:
            best = min(best, along)
    return best


@borrowing
def turn_clearance(r, directions, turn, speed, turn_rate, stop, within):
    """The least distance from the returns ``r`` (inf: none) to the path of a drone that turns by
    ``turn`` rad at ``speed`` and ``turn_rate`` (an arc of radius speed / turn_rate, in the frame
    of its heading) and then flies straight on for ``stop`` m; inf if no return lies within
    ``within`` of the path. ``directions`` are the beams' (cos, sin) relative to the heading,
    (2, beams)."""
    sign = 1.0 if turn >= 0.0 else -1.0
    sweep = abs(turn)
    radius = speed / turn_rate
    # every point of the path lies within the arc's length plus the straight stretch of the drone:
    # returns beyond that and `within` are skipped unmeasured (most of a scan, for a short turn)
    reach = radius * sweep + stop + within
    # the arc's centre, and where it ends: the start of the straight stretch
    cy = sign * radius
    ex = radius * math.sin(sweep)
    ey = sign * radius * (1.0 - math.cos(sweep))
    ux = math.cos(turn)
    uy = math.sin(turn)
    best = np.inf
    for b in range(r.shape[0]):
        if r[b] == np.inf or r[b] > reach:
            continue
        px = r[b] * directions[0, b]
        py = r[b] * directions[1, b]
        # the arc: the point's angle about the centre, counted from the drone along the turn
        # (in [-pi/2, 3 pi/2]: no wrapping needed, as a sweep is at most pi)
        around = sign * (math.atan2(py - cy, px) + sign * 0.5 * math.pi)
        if 0.0 <= around <= sweep:
            d = abs(math.hypot(px, py - cy) - radius)
        else:
            d = min(math.hypot(px, py), math.hypot(px - ex, py - ey))
        # the straight stretch after it
        along = min(stop, max(0.0, (px - ex) * ux + (py - ey) * uy))
        d = min(d, math.hypot(px - ex - along * ux, py - ey - along * uy))
        best = min(best, d)
    return best


@borrowing
def mask_leader(r, directions, heading, leader_visible, lx, ly, reach, valid):
    """Mark every return as usable except those within ``reach`` of the tracked leader (at
    ``lx, ly`` relative to the drone): the drone it follows is not an obstacle to avoid.
    ``directions`` are the beams' (cos, sin) relative to the heading, (2, beams)."""
    for b in range(r.shape[0]):
        valid[b] = r[b] < np.inf
    if leader_visible:
        unmark_near(r, directions, heading, lx, ly, reach, valid)


# Inlined: mask_leader runs for every drone every step. As a call, coaware ran at 0.973 (paper)
# and 0.968 (fleet of 1,000) of the code before it; inlined, at 0.986 and 0.993
# (benchmarks/ab.py, 3 alternating rounds)
@borrowing_inline
def unmark_near(r, directions, heading, x, y, reach, valid):
    """Unmark (in ``valid``) every usable return within ``reach`` of ``(x, y)``, relative to the
    drone: the returns on a body the drone knows of (its leader, a formation mate it hears)."""
    ch = math.cos(heading)
    sh = math.sin(heading)
    for b in range(r.shape[0]):
        if valid[b]:
            # the hit in the world frame: the beam's direction turned by the heading
            hx = r[b] * (directions[0, b] * ch - directions[1, b] * sh) - x
            hy = r[b] * (directions[1, b] * ch + directions[0, b] * sh) - y
            if hx * hx + hy * hy < reach * reach:
                valid[b] = False


@njit(cache=True)
def new_groups(size):
    """Room for ``size`` obstacles read out of a scan (:class:`~swarmnav.controllers.shared.edges.Groups`)."""
    return Groups(np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size, np.bool_),
                  np.empty(size, np.bool_))  # fmt: skip


@njit(cache=True)
def new_cones(size):
    """Room for ``size`` cones (:class:`~swarmnav.controllers.shared.edges.Cones`)."""
    return Cones(np.empty(size), np.empty(size), np.empty(size), np.empty(size, np.int64), np.empty(size, np.int64),
                 np.empty(size, np.bool_), np.empty(size, np.bool_))  # fmt: skip
