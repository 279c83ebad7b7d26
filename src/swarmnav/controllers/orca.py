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

import numpy as np
from numba import njit
from pydantic import Field

from swarmnav.controllers.base import AVOIDANCE, FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import on_a_heard_drone
from swarmnav.controllers.shared.orca_core import (
    AgentNeighbours,
    ObstacleVertices,
    OrcaAgent,
    OrcaParams,
    nearest_obstacle_edges,
    new_lines,
    new_velocity,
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


@njit(cache=True, error_model="numpy")
def _beam_obstacles(i, obs, radius, point, next_, previous, convex):
    """Drone ``i``'s beam returns as RVO2 segments (two vertices each, both convex), leaving out
    returns on the body of a drone it hears; returns the vertex count."""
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


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet makes its workspace
@njit(cache=True, _nrt=True, error_model="numpy")
def orca_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its ORCA velocity (see the module's
    docstring), in a workspace of their own."""
    beams = obs.ranges.shape[1]
    capacity = 2 * beams
    point = np.zeros((capacity, 2))
    direction = np.zeros((capacity, 2))
    next_ = np.zeros(capacity, np.int64)
    previous = np.zeros(capacity, np.int64)
    convex = np.zeros(capacity, np.bool_)
    edges = np.zeros(capacity, np.int64)
    k_max = int(params.max_neighbours)
    nb_position = np.zeros((max(1, k_max), 2))
    nb_velocity = np.zeros((max(1, k_max), 2))
    nb_radius = np.zeros(max(1, k_max))
    lines = new_lines(capacity + k_max + 1)
    config = obs.config
    margin = params.radius_margin if params.radius_margin >= 0.0 else config.safe_distance
    radius = config.width / 2.0 + margin
    orca = OrcaParams(params.time_horizon, params.time_horizon_obst, radius, config.max_speed, config.dt)
    estimate = memory[:, 0]
    step = int(round(obs.t / config.dt))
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
            nb_position[m, 0], nb_position[m, 1] = px + rx, py + ry
            nb_velocity[m, 0] = obs.velocity[i, 0] + obs.neighbour_velocity[i, k, 0]
            nb_velocity[m, 1] = obs.velocity[i, 1] + obs.neighbour_velocity[i, k, 1]
            nb_radius[m] = radius
            m += 1
        # the obstacles: the beams' segments, in range as RVO2 takes them
        vertices_used = _beam_obstacles(i, obs, radius, point, next_, previous, convex)
        for v in range(vertices_used):
            ex, ey = point[next_[v], 0] - point[v, 0], point[next_[v], 1] - point[v, 1]
            length = math.sqrt(ex * ex + ey * ey)
            direction[v, 0], direction[v, 1] = ex / length, ey / length
        vertices = ObstacleVertices(point[:vertices_used], direction[:vertices_used], convex[:vertices_used],
                                    next_[:vertices_used], previous[:vertices_used])  # fmt: skip
        reach = params.time_horizon_obst * config.max_speed + radius
        n_edges = nearest_obstacle_edges(obs.position[i], vertices, reach * reach, edges)
        agent = OrcaAgent(obs.position[i], obs.velocity[i], np.array([pvx, pvy]))
        neighbours = AgentNeighbours(nb_position, nb_velocity, nb_radius)
        vx, vy = new_velocity(agent, orca, vertices, edges, n_edges, neighbours, m, lines)
        out.velocity[i, 0] = vx
        out.velocity[i, 1] = vy
        if (vx - pvx) ** 2 + (vy - pvy) ** 2 > params.avoidance_threshold**2:
            mode = AVOIDANCE
        out.mode[i] = mode
        out.following[i] = following


class Orca(HeardSlotFollower, CompiledController):
    """ORCA (RVO2's law) over the neighbour channel and the range sensor, v_pref from the slot."""

    name = "orca"
    Params = OrcaControllerParams
    range_kernel = orca_range
