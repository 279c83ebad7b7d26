"""``orca``: optimal reciprocal collision avoidance (van den Berg, Guy, Lin, Manocha 2011) as a
swarm controller, its law RVO2's own (:mod:`swarmnav.controllers.shared.orca_core`, checked against
RVO2 in tests/test_orca.py).

Each drone, from its own observation only:

- **the preferred velocity** comes from the slot tracker every controller shares
  (:mod:`swarmnav.controllers.shared.slots`): a follower's ``v_pref = v_leader + slot_gain · (slot − p)``,
  saturated at ``max_speed``; a drone leading itself flies at its destination at
  ``cruise_speed``, slowing to stop there;
- **the other agents** are the drones it hears on the neighbour channel (``swarmnav.sensors.neighbours``:
  the ``max_neighbours`` nearest within ``neighbour_dist``, nearest first, as RVO2's kd-tree gives
  them), each with our radius;
- **the obstacles** are what its range sensor sees: every two consecutive beam returns closer than
  ``2 · radius`` apart are a segment (a gap the drone cannot fit through is a wall), each a
  2-vertex obstacle as RVO2 keeps segments; returns on a heard drone's body are left out (that
  drone is an agent, avoided reciprocally);
- **the new velocity** is RVO2's ``computeNewVelocity`` over those, and the command.

Parameters, scaled from RVO2's own examples (``examples/Blocks.cc``: radius 2 m, max speed 2 m/s,
``timeHorizon`` = ``timeHorizonObst`` = 5 s, ``neighborDist`` 15 m, ``maxNeighbors`` 10) to our
drones by keeping what they mean in time, not in metres: Blocks' agents look 5 s ahead and hear
neighbours 7.5 s of flight away. Ours look ``time_horizon`` = 5 s ahead of other drones and
``time_horizon_obst`` = 2 s ahead of walls (RVO2's 5 s at our 8 m/s cruise is 40 m, the whole
sensor range: a drone would brake for every wall in view), hear ``neighbour_dist`` = 60 m
(7.5 s at the 8 m/s cruise), ``max_neighbours`` 10. The radius is the body's half width plus the
paper's safe distance f_s (``safety.safe_distance``), so that ORCA keeps f_s as coaware does.

ORCA assumes a drone reaches its new velocity at once; ours accelerate at ``max_accel`` and turn
at ``max_turn_rate``, which is its known failure mode here (RVO2's guarantee does not hold). Its
other known failures, the symmetric deadlock (RVO2's Blocks perturbs ``v_pref`` by at most 1e-4 to
break it; ``symmetry_breaking`` does the same, seeded by the drone and the step) and crowded agents
allowed to overlap by ``linearProgram3``, are kept as they are.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from pydantic import Field

from swarmnav.controllers.base import AVOIDANCE, FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import on_a_heard_drone
from swarmnav.controllers.shared.orca_core import (
    AgentNeighbours,
    ObstacleVertices,
    OrcaAgent,
    OrcaLines,
    OrcaParams,
    agent_lines,
    disc_line,
    left_of,
    nearest_obstacle_edges,
    new_lines,
    obstacle_lines,
    solve,
)
from swarmnav.controllers.shared.slots import HeardSlotFollower, slot_or_destination
from swarmnav.sensors.range import hash_uniform

# the hash stream of the symmetry-breaking perturbation
SYMMETRY_STREAM = 9_000_011


class OrcaControllerParams(ControllerParams):
    """ORCA's parameters (the module's docstring says where each value comes from)."""

    time_horizon: float = Field(5.0, gt=0, description="tau: other drones are avoided this far ahead, s")
    time_horizon_obst: float = Field(2.0, gt=0, description="tau_obst: obstacles are avoided this far ahead, s")
    neighbour_dist: float = Field(60.0, gt=0, description="drones heard farther than this are ignored, m")
    max_neighbours: int = Field(10, ge=0, le=64, description="the nearest this many heard drones are avoided")
    radius_margin: float = Field(
        -1.0, description="the radius beyond the body's half width, m (negative: the scenario's safe_distance)"
    )
    slot_gain: float = Field(0.8, gt=0, description="k of the slot tracker's v_pref = v_leader + k (slot - p), 1/s")
    symmetry_breaking: float = Field(0.05, ge=0, description="random change of v_pref against deadlock, m/s")
    avoidance_threshold: float = Field(
        0.5, ge=0, description="the mode is avoidance when the new velocity differs from v_pref by more, m/s"
    )
    # the slot tracker's extras, off: ORCA gets the plain slot
    lead_time: float = Field(0.0, ge=0, description="the follower heads for where its slot will be after this long, s")
    heading_smoothing: float = Field(0.0, ge=0, description="time constant of the smoothed leader heading, s")
    leader_keepout: float = Field(0.0, ge=0, description="a way to the slot this near the leader goes round it, m")


@njit(cache=True, _nrt=False, no_cfunc_wrapper=True, no_cpython_wrapper=True, error_model="numpy")
def _beam_obstacles(i, obs, radius, vertices):
    """Drone ``i``'s beam returns as RVO2 segments (two vertices each, both convex) from vertex 0
    on, leaving out returns on the body of a drone it hears; returns the vertex count."""
    point, next_, previous, convex = vertices.point, vertices.next, vertices.previous, vertices.convex
    px, py = obs.position[i, 0], obs.position[i, 1]
    heading = obs.heading[i]
    join_sq = (2.0 * radius) ** 2
    beams = obs.ranges.shape[1]
    v = 0
    have_last = False
    lx = ly = 0.0
    for b in range(beams):
        r = obs.ranges[i, b]
        if not math.isfinite(r):
            have_last = False
            continue
        a = heading + obs.beam_angles[b]
        rx, ry = r * math.cos(a), r * math.sin(a)
        if on_a_heard_drone(i, obs, rx, ry):
            have_last = False
            continue
        hx, hy = px + rx, py + ry
        if have_last and 1e-12 < (hx - lx) ** 2 + (hy - ly) ** 2 < join_sq:
            # a segment: vertex v from the earlier return to this one, v + 1 back
            point[v, 0], point[v, 1] = lx, ly
            point[v + 1, 0], point[v + 1, 1] = hx, hy
            next_[v], previous[v] = v + 1, v + 1
            next_[v + 1], previous[v + 1] = v, v
            convex[v] = True
            convex[v + 1] = True
            v += 2
        lx, ly = hx, hy
        have_last = True
    return v


@njit(cache=True, _nrt=False, no_cfunc_wrapper=True, no_cpython_wrapper=True, error_model="numpy")
def _exact_edges(i, obs, vertices, v):
    """Drone ``i``'s exact edges as RVO2 vertices from vertex ``v`` on, three an edge: the vertex
    before, whose direction leads into the edge, and the edge's two ends, each convex or not as
    RVO2's ``addObstacle`` finds it; returns the vertex count. Only an edge's first end starts an
    edge of RVO2's (:func:`nearest_obstacle_edges` takes it so), so two edges sharing a corner
    give the same lines as RVO2's one polygon."""
    point, next_, previous, convex = vertices.point, vertices.next, vertices.previous, vertices.convex
    px, py = obs.position[i, 0], obs.position[i, 1]
    for e in range(obs.edge_count[i]):
        row = obs.edges[i, e]
        before, first, second = v, v + 1, v + 2
        point[before, 0], point[before, 1] = px + row[4], py + row[5]
        point[first, 0], point[first, 1] = px + row[0], py + row[1]
        point[second, 0], point[second, 1] = px + row[2], py + row[3]
        # the first end alone starts an edge here; a vertex that is its own next starts none
        next_[before], next_[first], next_[second] = before, second, second
        previous[before], previous[first], previous[second] = before, before, first
        convex[before] = True
        convex[first] = left_of(row[4], row[5], row[0], row[1], row[2], row[3]) >= 0.0
        convex[second] = left_of(row[0], row[1], row[2], row[3], row[6], row[7]) >= 0.0
        # each vertex's direction is that of the polygon's edge starting at it
        _unit_into(vertices.direction, before, row[0] - row[4], row[1] - row[5])
        _unit_into(vertices.direction, first, row[2] - row[0], row[3] - row[1])
        _unit_into(vertices.direction, second, row[6] - row[2], row[7] - row[3])
        v += 3
    return v


@njit(cache=True, inline="always", error_model="numpy")
def _unit_into(direction, v, x, y):
    length = math.sqrt(x * x + y * y)
    direction[v, 0], direction[v, 1] = x / length, y / length


@njit(cache=True, _nrt=False, no_cfunc_wrapper=True, no_cpython_wrapper=True, error_model="numpy")
def _directions(vertices, count):
    """The beam segments' vertex directions, toward their next, of the first ``count`` vertices."""
    for v in range(count):
        w = vertices.next[v]
        _unit_into(vertices.direction, v, vertices.point[w, 0] - vertices.point[v, 0],
                   vertices.point[w, 1] - vertices.point[v, 1])  # fmt: skip


class OrcaWorkspace(NamedTuple):
    """What one thread's ORCA decisions work in, made once per call of :func:`orca_range`: RVO2's
    obstacle vertices and neighbours, and the agent as :func:`new_velocity` reads it."""

    vertices: ObstacleVertices  # room for a segment per two beams and three vertices per exact edge
    edges: np.ndarray  # (V,) int64: the obstacle neighbours, their first vertex
    edge_dist: np.ndarray  # (V,) float64: their squared distances (scratch)
    neighbours: AgentNeighbours  # room for max_neighbours
    lines: OrcaLines
    agent: OrcaAgent  # its three (2,) arrays written for each drone


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet makes its workspace
@njit(cache=True, _nrt=True, error_model="numpy")
def orca_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its ORCA velocity (see the module's
    docstring), in a workspace of their own."""
    capacity = 2 * obs.ranges.shape[1] + 3 * obs.edges.shape[1]
    k_max = max(1, int(params.max_neighbours))
    vertices = ObstacleVertices(np.zeros((capacity, 2)), np.zeros((capacity, 2)), np.zeros(capacity, np.bool_),
                                np.zeros(capacity, np.int64), np.zeros(capacity, np.int64))  # fmt: skip
    neighbours = AgentNeighbours(np.zeros((k_max, 2)), np.zeros((k_max, 2)), np.zeros(k_max))
    lines = new_lines(capacity + obs.discs.shape[1] + k_max + 1)
    agent = OrcaAgent(np.zeros(2), np.zeros(2), np.zeros(2))
    work = OrcaWorkspace(vertices, np.zeros(capacity, np.int64), np.zeros(capacity), neighbours, lines, agent)
    orca_drones(first, last, obs, params, memory, work, out)


# borrowing, with C's division (inf or nan, as RVO2's): the per-drone loop allocates nothing, so that
# numba counts no references in it (a sixth of the decision's samples when it made its arrays per drone)
@njit(cache=True, _nrt=False, no_cfunc_wrapper=True, no_cpython_wrapper=True, error_model="numpy")
def orca_drones(first, last, obs, params, memory, work, out):
    """:func:`orca_range`'s decisions in the workspace ``work`` (:class:`OrcaWorkspace`)."""
    config = obs.config
    margin = params.radius_margin if params.radius_margin >= 0.0 else config.safe_distance
    radius = config.width / 2.0 + margin
    orca = OrcaParams(params.time_horizon, params.time_horizon_obst, radius, config.max_speed, config.dt)
    estimate = memory[:, 0]
    step = int(round(obs.t / config.dt))
    agent, neighbours, lines = work.agent, work.neighbours, work.lines
    k_max = min(int(params.max_neighbours), neighbours.radius.shape[0])
    reach = params.time_horizon_obst * config.max_speed + radius
    for i in range(first, last):
        if not obs.active[i]:
            continue
        px, py = obs.position[i, 0], obs.position[i, 1]
        pvx, pvy, following = slot_or_destination(i, obs, estimate, params)
        mode = FORMATION if following else SELF_LEAD
        if params.symmetry_breaking > 0.0:
            angle = 2.0 * math.pi * hash_uniform(0, step, i, SYMMETRY_STREAM)
            size = params.symmetry_breaking * hash_uniform(0, step, i, SYMMETRY_STREAM + 1)
            pvx += size * math.cos(angle)
            pvy += size * math.sin(angle)
        # the agents: the heard drones within neighbour_dist, nearest first
        m = 0
        for k in range(min(obs.neighbour_count[i], k_max)):
            rx, ry = obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1]
            if rx * rx + ry * ry >= params.neighbour_dist * params.neighbour_dist:
                break
            neighbours.position[m, 0], neighbours.position[m, 1] = px + rx, py + ry
            neighbours.velocity[m, 0] = obs.velocity[i, 0] + obs.neighbour_velocity[i, k, 0]
            neighbours.velocity[m, 1] = obs.velocity[i, 1] + obs.neighbour_velocity[i, k, 1]
            neighbours.radius[m] = radius
            m += 1
        # the obstacles: the beams' segments and the exact model's edges, in range as RVO2 takes them
        v = _beam_obstacles(i, obs, radius, work.vertices)
        _directions(work.vertices, v)
        v = _exact_edges(i, obs, work.vertices, v)
        n_edges = nearest_obstacle_edges(obs.position[i], work.vertices, reach * reach, work.edges, work.edge_dist, v)
        agent.position[0], agent.position[1] = px, py
        agent.velocity[0], agent.velocity[1] = obs.velocity[i, 0], obs.velocity[i, 1]
        agent.pref_velocity[0], agent.pref_velocity[1] = pvx, pvy
        n_obstacle_lines = obstacle_lines(agent, orca, work.vertices, work.edges, n_edges, lines)
        # the exact model's circles, after the edges and as hard as they are
        vx, vy = agent.velocity[0], agent.velocity[1]
        for c in range(obs.disc_count[i]):
            rx, ry, rim = obs.discs[i, c, 0], obs.discs[i, c, 1], obs.discs[i, c, 2]
            if math.sqrt(rx * rx + ry * ry) - rim < reach:
                n_obstacle_lines = disc_line(lines, n_obstacle_lines, rx, ry, radius + rim,
                                             1.0 / params.time_horizon_obst, vx, vy)  # fmt: skip
        n = agent_lines(agent, orca, neighbours, m, lines, n_obstacle_lines)
        vx, vy = solve(lines, n, n_obstacle_lines, config.max_speed, pvx, pvy)
        out.velocity[i, 0] = vx
        out.velocity[i, 1] = vy
        if (vx - pvx) ** 2 + (vy - pvy) ** 2 > params.avoidance_threshold**2:
            mode = AVOIDANCE
        out.mode[i] = mode
        out.following[i] = following


class Orca(HeardSlotFollower, CompiledController):
    """ORCA (RVO2's law) over the neighbour channel and the range sensor, v_pref from the slot."""

    name = "orca"
    obstacle_models = ("beams", "exact")
    Params = OrcaControllerParams
    range_kernel = orca_range
