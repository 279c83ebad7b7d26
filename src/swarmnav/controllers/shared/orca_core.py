"""ORCA's new velocity (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision avoidance",
2011), ported from RVO2's ``src/Agent.cc`` (snape/RVO2; Apache-2.0): the obstacle half-planes,
the agent half-planes and ``linearProgram1``-``3``, every case as there, in float64 where RVO2
computes in float32.

The kernels take the agent's neighbours as given (nearest first, as RVO2's kd-trees hand them
over), so that the same inputs give RVO2's result: ``tests/test_orca.py`` checks this against
RVO2 itself (``pyrvo``) step by step. :func:`nearest_agents` and :func:`nearest_obstacle_edges`
select them as RVO2 does, without its kd-trees.

Kept from RVO2 on purpose: obstacle lines come first and are never relaxed by
``linearProgram3``; an obstacle line uses ``timeHorizonObst`` and no 1/2 (the agent takes all of
the responsibility); two agents already overlapping are cut off at the time step, not tau;
parallel lines are tested with ``RVO_EPSILON = 1e-5``; a division by zero gives inf or nan as in
C++ (numba's ``error_model="numpy"``), not an exception: a command that is not finite then ends
the run with status ``error``, naming the drone and step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


class OrcaAgent(NamedTuple):
    """One agent as ORCA sees itself (RVO2's Agent): its state and what it wants."""

    position: np.ndarray  # (2,) float64, m
    velocity: np.ndarray  # (2,) float64, m/s
    pref_velocity: np.ndarray  # (2,) float64, m/s


class OrcaParams(NamedTuple):
    """RVO2's per-agent parameters (no defaults there; ours in OrcaControllerParams)."""

    time_horizon: float  # s, tau: how far ahead other agents are avoided
    time_horizon_obst: float  # s, tau_obst: how far ahead obstacles are avoided
    radius: float  # m, the agent's own radius
    max_speed: float  # m/s, the circle the new velocity lies in
    time_step: float  # s, the cut-off of agents that already overlap


class ObstacleVertices(NamedTuple):
    """Obstacles as RVO2 keeps them: each vertex starts the edge to ``next`` (polygons
    counter-clockwise; a 2-vertex obstacle is a segment, both ends convex)."""

    point: np.ndarray  # (V, 2) float64, m
    direction: np.ndarray  # (V, 2) float64: the unit vector toward the next vertex
    convex: np.ndarray  # (V,) bool
    next: np.ndarray  # (V,) int64
    previous: np.ndarray  # (V,) int64


class AgentNeighbours(NamedTuple):
    """The other agents an agent takes into account, nearest first."""

    position: np.ndarray  # (K, 2) float64, m
    velocity: np.ndarray  # (K, 2) float64, m/s
    radius: np.ndarray  # (K,) float64, m


class OrcaLines(NamedTuple):
    """The half-planes of one decision and linearProgram3's projected lines, L at most."""

    point: np.ndarray  # (L, 2) float64, m/s
    direction: np.ndarray  # (L, 2) float64, unit
    projected_point: np.ndarray  # (L, 2) float64
    projected_direction: np.ndarray  # (L, 2) float64
    result: np.ndarray  # (2,) float64, m/s: the linear programs' answer

RVO_EPSILON = 1e-5


@njit(cache=True, inline="always", error_model="numpy")
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True, error_model="numpy")
def linear_program1(lines, n, line_no, radius, opt_x, opt_y, direction_opt, result):
    """RVO2's linearProgram1: the best point on line ``line_no`` within the circle and the lines
    before it; writes ``result`` and returns whether there is one."""
    px, py = lines.point[line_no, 0], lines.point[line_no, 1]
    dx, dy = lines.direction[line_no, 0], lines.direction[line_no, 1]
    dot = px * dx + py * dy
    discriminant = dot * dot + radius * radius - (px * px + py * py)
    if discriminant < 0.0:
        return False  # the max speed circle fully invalidates the line
    sqrt_d = math.sqrt(discriminant)
    t_left = -dot - sqrt_d
    t_right = -dot + sqrt_d
    for i in range(line_no):
        qx, qy = lines.point[i, 0], lines.point[i, 1]
        ex, ey = lines.direction[i, 0], lines.direction[i, 1]
        denominator = _det(dx, dy, ex, ey)
        numerator = _det(ex, ey, px - qx, py - qy)
        if abs(denominator) <= RVO_EPSILON:
            if numerator < 0.0:  # (almost) parallel, and line i excludes line_no
                return False
            continue
        t = numerator / denominator
        if denominator >= 0.0:
            t_right = min(t_right, t)  # line i bounds line_no on the right
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False
    if direction_opt:
        t = t_right if opt_x * dx + opt_y * dy > 0.0 else t_left
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    result[0] = px + t * dx
    result[1] = py + t * dy
    return True


@njit(cache=True, error_model="numpy")
def linear_program2(lines, n, radius, opt_x, opt_y, direction_opt, result):
    """RVO2's linearProgram2 over the first ``n`` lines; returns the line it fails on, or ``n``."""
    if direction_opt:
        result[0], result[1] = opt_x * radius, opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        length = math.sqrt(opt_x * opt_x + opt_y * opt_y)
        result[0], result[1] = opt_x / length * radius, opt_y / length * radius
    else:
        result[0], result[1] = opt_x, opt_y
    for i in range(n):
        if _det(lines.direction[i, 0], lines.direction[i, 1], lines.point[i, 0] - result[0],
                lines.point[i, 1] - result[1]) > 0.0:  # fmt: skip
            keep_x, keep_y = result[0], result[1]
            if not linear_program1(lines, n, i, radius, opt_x, opt_y, direction_opt, result):
                result[0], result[1] = keep_x, keep_y
                return i
    return n


@njit(cache=True, error_model="numpy")
def linear_program3(lines, n, n_obstacle_lines, begin_line, radius, result):
    """RVO2's linearProgram3: the velocity that violates the agent lines least, the obstacle lines
    kept hard."""
    projected = OrcaLines(lines.projected_point, lines.projected_direction, lines.projected_point,
                          lines.projected_direction, lines.result)  # fmt: skip
    distance = 0.0
    for i in range(begin_line, n):
        dx, dy = lines.direction[i, 0], lines.direction[i, 1]
        px, py = lines.point[i, 0], lines.point[i, 1]
        if _det(dx, dy, px - result[0], py - result[1]) > distance:
            m = 0
            for j in range(n_obstacle_lines):
                projected.point[m, 0], projected.point[m, 1] = lines.point[j, 0], lines.point[j, 1]
                projected.direction[m, 0], projected.direction[m, 1] = lines.direction[j, 0], lines.direction[j, 1]
                m += 1
            for j in range(n_obstacle_lines, i):
                ex, ey = lines.direction[j, 0], lines.direction[j, 1]
                qx, qy = lines.point[j, 0], lines.point[j, 1]
                determinant = _det(dx, dy, ex, ey)
                if abs(determinant) <= RVO_EPSILON:
                    if dx * ex + dy * ey > 0.0:
                        continue  # parallel, the same way
                    lx, ly = 0.5 * (px + qx), 0.5 * (py + qy)
                else:
                    s = _det(ex, ey, px - qx, py - qy) / determinant
                    lx, ly = px + s * dx, py + s * dy
                ux, uy = ex - dx, ey - dy
                length = math.sqrt(ux * ux + uy * uy)
                projected.point[m, 0], projected.point[m, 1] = lx, ly
                projected.direction[m, 0], projected.direction[m, 1] = ux / length, uy / length
                m += 1
            keep_x, keep_y = result[0], result[1]
            if linear_program2(projected, m, radius, -dy, dx, True, result) < m:
                # in principle impossible (the result is feasible by construction): floating-point
                # error; keep the current result
                result[0], result[1] = keep_x, keep_y
            distance = _det(dx, dy, px - result[0], py - result[1])


@njit(cache=True, error_model="numpy")
def new_lines(capacity):
    """Room for ``capacity`` half-planes (:class:`~swarmnav.controllers.shared.orca_core.OrcaLines`), from Python or a
    kernel."""
    return OrcaLines(np.zeros((capacity, 2)), np.zeros((capacity, 2)), np.zeros((capacity, 2)),
                     np.zeros((capacity, 2)), np.zeros(2))  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _push(lines, n, px, py, dx, dy):
    lines.point[n, 0], lines.point[n, 1] = px, py
    lines.direction[n, 0], lines.direction[n, 1] = dx, dy
    return n + 1


@njit(cache=True, error_model="numpy")
def obstacle_lines(agent, params, vertices, neighbours, n_neighbours, lines):
    """RVO2's obstacle ORCA lines for the obstacle edges ``neighbours[:n_neighbours]`` (vertex
    indices, nearest first); returns how many lines it wrote."""
    inv_tau = 1.0 / params.time_horizon_obst
    radius = params.radius
    radius_sq = radius * radius
    ax, ay = agent.position[0], agent.position[1]
    vx, vy = agent.velocity[0], agent.velocity[1]
    point, direction, convex = vertices.point, vertices.direction, vertices.convex
    n = 0
    for k in range(n_neighbours):
        o1 = neighbours[k]
        o2 = vertices.next[o1]
        r1x, r1y = point[o1, 0] - ax, point[o1, 1] - ay
        r2x, r2y = point[o2, 0] - ax, point[o2, 1] - ay
        # already taken care of by earlier obstacle lines?
        covered = False
        for j in range(n):
            lx, ly = lines.point[j, 0], lines.point[j, 1]
            ldx, ldy = lines.direction[j, 0], lines.direction[j, 1]
            beyond1 = _det(inv_tau * r1x - lx, inv_tau * r1y - ly, ldx, ldy) - inv_tau * radius
            beyond2 = _det(inv_tau * r2x - lx, inv_tau * r2y - ly, ldx, ldy) - inv_tau * radius
            if beyond1 >= -RVO_EPSILON and beyond2 >= -RVO_EPSILON:
                covered = True
                break
        if covered:
            continue
        dist_sq1 = r1x * r1x + r1y * r1y
        dist_sq2 = r2x * r2x + r2y * r2y
        ox, oy = point[o2, 0] - point[o1, 0], point[o2, 1] - point[o1, 1]
        s = (-r1x * ox - r1y * oy) / (ox * ox + oy * oy)
        wx, wy = -r1x - s * ox, -r1y - s * oy
        dist_sq_line = wx * wx + wy * wy
        if s < 0.0 and dist_sq1 <= radius_sq:  # collision with the left vertex
            if convex[o1]:
                length = math.sqrt(dist_sq1)
                n = _push(lines, n, 0.0, 0.0, -r1y / length, r1x / length)
            continue
        if s > 1.0 and dist_sq2 <= radius_sq:  # collision with the right vertex
            if convex[o2] and _det(r2x, r2y, direction[o2, 0], direction[o2, 1]) >= 0.0:
                length = math.sqrt(dist_sq2)
                n = _push(lines, n, 0.0, 0.0, -r2y / length, r2x / length)
            continue
        if 0.0 <= s <= 1.0 and dist_sq_line <= radius_sq:  # collision with the segment
            n = _push(lines, n, 0.0, 0.0, -direction[o1, 0], -direction[o1, 1])
            continue
        # no collision: the legs (both from one vertex when viewed obliquely)
        if s < 0.0 and dist_sq_line <= radius_sq:
            if not convex[o1]:
                continue
            o2 = o1
            leg = math.sqrt(dist_sq1 - radius_sq)
            llx, lly = (r1x * leg - r1y * radius) / dist_sq1, (r1x * radius + r1y * leg) / dist_sq1
            rlx, rly = (r1x * leg + r1y * radius) / dist_sq1, (-r1x * radius + r1y * leg) / dist_sq1
        elif s > 1.0 and dist_sq_line <= radius_sq:
            if not convex[o2]:
                continue
            o1 = o2
            leg = math.sqrt(dist_sq2 - radius_sq)
            llx, lly = (r2x * leg - r2y * radius) / dist_sq2, (r2x * radius + r2y * leg) / dist_sq2
            rlx, rly = (r2x * leg + r2y * radius) / dist_sq2, (-r2x * radius + r2y * leg) / dist_sq2
        else:
            if convex[o1]:
                leg = math.sqrt(dist_sq1 - radius_sq)
                llx, lly = (r1x * leg - r1y * radius) / dist_sq1, (r1x * radius + r1y * leg) / dist_sq1
            else:  # the left leg extends the cut-off line
                llx, lly = -direction[o1, 0], -direction[o1, 1]
            if convex[o2]:
                leg = math.sqrt(dist_sq2 - radius_sq)
                rlx, rly = (r2x * leg + r2y * radius) / dist_sq2, (-r2x * radius + r2y * leg) / dist_sq2
            else:
                rlx, rly = direction[o1, 0], direction[o1, 1]
        # a leg never points into the neighbouring edge at a convex vertex; if the velocity
        # projects on such a "foreign" leg, no line is added
        left_neighbour = vertices.previous[o1]
        left_foreign = False
        right_foreign = False
        if convex[o1] and _det(llx, lly, -direction[left_neighbour, 0], -direction[left_neighbour, 1]) >= 0.0:
            llx, lly = -direction[left_neighbour, 0], -direction[left_neighbour, 1]
            left_foreign = True
        if convex[o2] and _det(rlx, rly, direction[o2, 0], direction[o2, 1]) <= 0.0:
            rlx, rly = direction[o2, 0], direction[o2, 1]
            right_foreign = True
        lcx, lcy = inv_tau * (point[o1, 0] - ax), inv_tau * (point[o1, 1] - ay)  # the cut-off centres
        rcx, rcy = inv_tau * (point[o2, 0] - ax), inv_tau * (point[o2, 1] - ay)
        cx, cy = rcx - lcx, rcy - lcy
        if o1 == o2:
            t = 0.5
        else:
            t = ((vx - lcx) * cx + (vy - lcy) * cy) / (cx * cx + cy * cy)
        t_left = (vx - lcx) * llx + (vy - lcy) * lly
        t_right = (vx - rcx) * rlx + (vy - rcy) * rly
        if (t < 0.0 and t_left < 0.0) or (o1 == o2 and t_left < 0.0 and t_right < 0.0):
            ux, uy = vx - lcx, vy - lcy  # on the left cut-off circle
            length = math.sqrt(ux * ux + uy * uy)
            ux, uy = ux / length, uy / length
            n = _push(lines, n, lcx + radius * inv_tau * ux, lcy + radius * inv_tau * uy, uy, -ux)
            continue
        if t > 1.0 and t_right < 0.0:
            ux, uy = vx - rcx, vy - rcy  # on the right cut-off circle
            length = math.sqrt(ux * ux + uy * uy)
            ux, uy = ux / length, uy / length
            n = _push(lines, n, rcx + radius * inv_tau * ux, rcy + radius * inv_tau * uy, uy, -ux)
            continue
        # the closest of the left leg, the right leg and the cut-off line
        inf = math.inf
        if t < 0.0 or t > 1.0 or o1 == o2:
            dist_cutoff = inf
        else:
            ex, ey = vx - (lcx + t * cx), vy - (lcy + t * cy)
            dist_cutoff = ex * ex + ey * ey
        if t_left < 0.0:
            dist_left = inf
        else:
            ex, ey = vx - (lcx + t_left * llx), vy - (lcy + t_left * lly)
            dist_left = ex * ex + ey * ey
        if t_right < 0.0:
            dist_right = inf
        else:
            ex, ey = vx - (rcx + t_right * rlx), vy - (rcy + t_right * rly)
            dist_right = ex * ex + ey * ey
        if dist_cutoff <= dist_left and dist_cutoff <= dist_right:
            dx, dy = -direction[o1, 0], -direction[o1, 1]
            n = _push(lines, n, lcx + radius * inv_tau * -dy, lcy + radius * inv_tau * dx, dx, dy)
            continue
        if dist_left <= dist_right:
            if left_foreign:
                continue
            n = _push(lines, n, lcx + radius * inv_tau * -lly, lcy + radius * inv_tau * llx, llx, lly)
            continue
        if right_foreign:
            continue
        dx, dy = -rlx, -rly
        n = _push(lines, n, rcx + radius * inv_tau * -dy, rcy + radius * inv_tau * dx, dx, dy)
    return n


@njit(cache=True, inline="always", error_model="numpy")
def _velocity_obstacle_exit(rpx, rpy, rvx, rvy, combined, inv_tau, time_step):
    """The direction of the ORCA line for another disc, and ``u``, the least change of the relative
    velocity ``(rvx, rvy)`` that leaves its velocity obstacle (RVO2's computeNewVelocity)."""
    dist_sq = rpx * rpx + rpy * rpy
    combined_sq = combined * combined
    if dist_sq > combined_sq:  # no collision
        wx, wy = rvx - inv_tau * rpx, rvy - inv_tau * rpy  # from the cut-off centre to the relative velocity
        w_sq = wx * wx + wy * wy
        dot = wx * rpx + wy * rpy
        if dot < 0.0 and dot * dot > combined_sq * w_sq:  # on the cut-off circle
            w_len = math.sqrt(w_sq)
            ux, uy = wx / w_len, wy / w_len
            return uy, -ux, (combined * inv_tau - w_len) * ux, (combined * inv_tau - w_len) * uy
        leg = math.sqrt(dist_sq - combined_sq)  # on the legs
        if _det(rpx, rpy, wx, wy) > 0.0:
            dx, dy = (rpx * leg - rpy * combined) / dist_sq, (rpx * combined + rpy * leg) / dist_sq
        else:
            dx, dy = -(rpx * leg + rpy * combined) / dist_sq, -(-rpx * combined + rpy * leg) / dist_sq
        along = rvx * dx + rvy * dy
        return dx, dy, along * dx - rvx, along * dy - rvy
    # already overlapping: cut off at the time step
    inv_dt = 1.0 / time_step
    wx, wy = rvx - inv_dt * rpx, rvy - inv_dt * rpy
    w_len = math.sqrt(wx * wx + wy * wy)
    ux, uy = wx / w_len, wy / w_len
    return uy, -ux, (combined * inv_dt - w_len) * ux, (combined * inv_dt - w_len) * uy


@njit(cache=True, inline="always", error_model="numpy")
def orca_line(lines, n, rpx, rpy, rvx, rvy, combined, inv_tau, time_step, vx, vy):
    """RVO2's ORCA line for one other agent, written as line ``n``; returns ``n + 1``. ``(rpx, rpy)``
    is the other agent relative to this one, ``(rvx, rvy)`` this one's velocity ``(vx, vy)`` less
    the other's, ``combined`` the sum of their radii (eleven parameters, as RVO2's loop holds them)."""
    dx, dy, u_x, u_y = _velocity_obstacle_exit(rpx, rpy, rvx, rvy, combined, inv_tau, time_step)
    # reciprocal: each agent takes half of the change
    return _push(lines, n, vx + 0.5 * u_x, vy + 0.5 * u_y, dx, dy)


@njit(cache=True, inline="always", error_model="numpy")
def disc_line(lines, n, rpx, rpy, combined, inv_tau_obst, vx, vy):
    """The ORCA line of a still circle (the exact obstacle model's ``discs``), written as line
    ``n``; returns ``n + 1``. ``(rpx, rpy)`` is its centre relative to the agent, ``combined`` its
    radius plus the agent's. RVO2 knows only polygons: as for its obstacle edges, the agent takes
    the whole change, over ``timeHorizonObst``, and one already touching may only move away."""
    dist_sq = rpx * rpx + rpy * rpy
    if dist_sq <= combined * combined:
        length = math.sqrt(dist_sq)
        return _push(lines, n, 0.0, 0.0, -rpy / length, rpx / length)
    dx, dy, u_x, u_y = _velocity_obstacle_exit(rpx, rpy, vx, vy, combined, inv_tau_obst, 1.0)
    return _push(lines, n, vx + u_x, vy + u_y, dx, dy)


@njit(cache=True, error_model="numpy")
def agent_lines(agent, params, neighbours, n_neighbours, lines, first):
    """RVO2's agent ORCA lines (reciprocal: each takes half), written from line ``first`` on;
    returns the number of lines then."""
    inv_tau = 1.0 / params.time_horizon
    n = first
    vx, vy = agent.velocity[0], agent.velocity[1]
    for k in range(n_neighbours):
        rpx = neighbours.position[k, 0] - agent.position[0]
        rpy = neighbours.position[k, 1] - agent.position[1]
        rvx = vx - neighbours.velocity[k, 0]
        rvy = vy - neighbours.velocity[k, 1]
        combined = params.radius + neighbours.radius[k]
        n = orca_line(lines, n, rpx, rpy, rvx, rvy, combined, inv_tau, params.time_step, vx, vy)
    return n


@njit(cache=True, error_model="numpy")
def new_velocity(agent, params, vertices, obstacle_neighbours, n_obstacles, neighbours, n_agents, lines):
    """RVO2's ``computeNewVelocity``: the velocity closest to the preferred one that the
    half-planes allow, within ``max_speed`` (eight parameters, as RVO2's agent holds them)."""
    n_obstacle_lines = obstacle_lines(agent, params, vertices, obstacle_neighbours, n_obstacles, lines)
    n = agent_lines(agent, params, neighbours, n_agents, lines, n_obstacle_lines)
    return solve(lines, n, n_obstacle_lines, params.max_speed, agent.pref_velocity[0], agent.pref_velocity[1])


@njit(cache=True, error_model="numpy")
def solve(lines, n, n_obstacle_lines, max_speed, pvx, pvy):
    """The velocity nearest ``(pvx, pvy)`` within ``max_speed`` that the first ``n`` lines allow
    (linearProgram2), or that violates the agent lines least, the first ``n_obstacle_lines``
    kept hard (linearProgram3), as RVO2's computeNewVelocity ends."""
    result = lines.result
    fail = linear_program2(lines, n, max_speed, pvx, pvy, False, result)
    if fail < n:
        linear_program3(lines, n, n_obstacle_lines, fail, max_speed, result)
    return result[0], result[1]


@njit(cache=True, error_model="numpy")
def nearest_agents(me, positions, present, neighbour_dist, max_neighbours, out):
    """RVO2's agent neighbours of agent ``me``: the ``max_neighbours`` nearest others closer than
    ``neighbour_dist`` (strictly), nearest first (ties: the lower index first); writes their
    indices into ``out`` and returns how many."""
    range_sq = neighbour_dist * neighbour_dist
    dist = np.empty(max(1, max_neighbours))
    count = 0
    if max_neighbours <= 0:
        return 0
    for j in range(positions.shape[0]):
        if j == me or not present[j]:
            continue
        dx, dy = positions[me, 0] - positions[j, 0], positions[me, 1] - positions[j, 1]
        d = dx * dx + dy * dy
        if d < range_sq:
            if count < max_neighbours:
                count += 1
            i = count - 1
            while i != 0 and d < dist[i - 1]:
                dist[i], out[i] = dist[i - 1], out[i - 1]
                i -= 1
            dist[i], out[i] = d, j
            if count == max_neighbours:
                range_sq = dist[count - 1]
    return count


@njit(cache=True, inline="always", error_model="numpy")
def left_of(ax, ay, bx, by, cx, cy):
    """RVO2's leftOf(a, b, c): positive where c lies left of the line from a to b (``addObstacle``
    asks it of a vertex b between a and c: not negative where that corner is convex)."""
    return (ax - cx) * (by - ay) - (ay - cy) * (bx - ax)


@njit(cache=True, error_model="numpy")
def nearest_obstacle_edges(position, vertices, range_sq, out, dist, n_vertices=-1):
    """RVO2's obstacle neighbours: the edges (their first vertex) closer than ``sqrt(range_sq)``
    that the agent sees from their outer (right) side, nearest first (ties: the lower index
    first); writes them into ``out`` and returns how many. Only the first ``n_vertices`` vertices
    start an edge (-1: all); ``dist`` is scratch as long as ``out``."""
    count = 0
    px, py = position[0], position[1]
    for v in range(vertices.point.shape[0] if n_vertices < 0 else n_vertices):
        w = vertices.next[v]
        if w == v:
            continue  # a vertex of its own starts no edge (the exact model's corners, controllers/orca.py)
        ax, ay = vertices.point[v, 0], vertices.point[v, 1]
        bx, by = vertices.point[w, 0], vertices.point[w, 1]
        if left_of(ax, ay, bx, by, px, py) >= 0.0:
            continue
        ex, ey = bx - ax, by - ay
        r = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey)
        if r < 0.0:
            d = (px - ax) ** 2 + (py - ay) ** 2
        elif r > 1.0:
            d = (px - bx) ** 2 + (py - by) ** 2
        else:
            d = (px - ax - r * ex) ** 2 + (py - ay - r * ey) ** 2
        if d < range_sq:
            i = count
            count += 1
            while i != 0 and d < dist[i - 1]:
                dist[i], out[i] = dist[i - 1], out[i - 1]
                i -= 1
            dist[i], out[i] = d, v
    return count


def obstacle_vertices(polygons) -> ObstacleVertices:
    """RVO2's ``addObstacle`` for each polygon (counter-clockwise vertex lists; two vertices make a
    segment)."""
    points, nexts, previous, convex = [], [], [], []
    for polygon in polygons:
        base = len(points)
        k = len(polygon)
        for i, p in enumerate(polygon):
            points.append((float(p[0]), float(p[1])))
            nexts.append(base + (i + 1) % k)
            previous.append(base + (i - 1) % k)
        for i in range(k):
            if k == 2:
                convex.append(True)
            else:
                a, b, c = polygon[(i - 1) % k], polygon[i], polygon[(i + 1) % k]
                convex.append((a[0] - c[0]) * (b[1] - a[1]) - (a[1] - c[1]) * (b[0] - a[0]) >= 0.0)
    return vertices_from(np.array(points, np.float64).reshape(-1, 2), np.array(nexts, np.int64),
                         np.array(previous, np.int64), np.array(convex, np.bool_))  # fmt: skip


def vertices_from(point: np.ndarray, next_: np.ndarray, previous: np.ndarray, convex: np.ndarray) -> ObstacleVertices:
    """The record, with each vertex's direction toward its next."""
    edge = point[next_] - point
    length = np.hypot(edge[:, 0], edge[:, 1])
    direction = edge / np.where(length > 0, length, 1.0)[:, None]
    return ObstacleVertices(point, direction, convex, next_, previous)


def agent_of(position, velocity, pref_velocity) -> OrcaAgent:
    return OrcaAgent(np.asarray(position, np.float64), np.asarray(velocity, np.float64),
                     np.asarray(pref_velocity, np.float64))  # fmt: skip


def neighbours_of(positions, velocities, radii) -> AgentNeighbours:
    position = np.asarray(positions, np.float64).reshape(-1, 2)
    return AgentNeighbours(position, np.asarray(velocities, np.float64).reshape(-1, 2), np.asarray(radii, np.float64))


def params_of(time_horizon, time_horizon_obst, radius, max_speed, time_step) -> OrcaParams:
    return OrcaParams(float(time_horizon), float(time_horizon_obst), float(radius), float(max_speed),
                      float(time_step))  # fmt: skip
