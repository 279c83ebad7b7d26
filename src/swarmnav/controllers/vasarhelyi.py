"""``vasarhelyi``: optimized flocking (Vásárhelyi, Virágh, Somorjai, Nepusz, Eiben, Vicsek,
"Optimized flocking of autonomous drones in confined environments", Science Robotics 3(20),
2018), as the authors' ``robotsim`` computes it (csviragh/robotsim, MIT: ``src/algo_spp_evol.c``,
``CalculatePreferredVelocity``; ``src/utilities/interactions.c``; ``math_utils.c``), with the
self-propulsion pointed at the formation's slot.

Each drone, from its own observation only, sums four velocities:

- **self-propulsion**: robotsim's SPP term flies at ``V_Flock`` along the drone's own velocity;
  here it is the slot tracker's ``v_pref`` (controllers/shared/slots.py: ``v_leader + slot_gain ·
  (slot − p)``; leading itself, to the destination at ``cruise_speed``), which carries the
  formation's speed;
- **repulsion** (``RepulsionLin``) from every drone it hears closer than ``r0_rep``:
  ``min(V_rep, p_rep · (r0_rep − r))`` away from it;
- **friction** (``FrictionLinSqrt``), alignment with every drone it hears: with ``v_ij = |v_j − v_i|``
  and ``v_max,ij = max(v_frict, D(r_ij − r0_frict, a_frict, p_frict))``, when ``v_ij`` exceeds it,
  ``C_frict · (v_ij − v_max,ij)`` toward ``v_j − v_i``;
- **shill agents** on obstacles (``Shill_Obstacle_LinSqrt``): a virtual agent on the nearest point
  of each obstacle the beams see (a run of consecutive returns without a jump in range of more than
  ``obstacle_join``: robotsim knows its obstacles' polygons, and has one shill agent for each),
  flying away from it at ``V_shill``; returns on the body of a drone it hears are left out (that
  drone is an agent);
  the drone matches its velocity as friction does, with ``(r0_shill, a_shill, p_shill)`` and
  coefficient 1.

``D(r, a, p)`` is robotsim's braking curve ``VelDecayLinSqrt``: 0 for ``r ≤ 0``, ``r·p`` while
``r·p < a/p``, ``√(2ar − a²/p²)`` beyond. The sum is saturated at ``max_speed`` (SwarmLab's choice);
robotsim instead normalizes it to exactly ``V_Flock`` (its ``CutOffMode`` false), which never lets a
drone slow down at a goal or hold a slot, its known failure mode for formation work.

Parameters: every value of robotsim's ``parameters/flockingparams.dat`` (its units: cm, cm/s,
cm/s² there), except two that are the formation's: ``V_Flock`` is the slot tracker's speed (robotsim
4 m/s), and ``r0_rep`` is the formation's ``spacing`` (robotsim's equilibrium distance R_0 =
25.67 m, for its optimized 4 m/s flock; with it the followers of a 12 m queue would be pushed out
of their slots). The friction range ``r0_frict`` is R_0 + 10 m as there, so ``spacing`` + 10 m.
"""

from __future__ import annotations

import math

from numba import njit
from pydantic import Field

from swarmnav.controllers.base import FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import next_obstacle
from swarmnav.controllers.shared.slots import HeardSlotFollower, slot_or_destination


class VasarhelyiParams(ControllerParams):
    """robotsim's flocking parameters (the module's docstring says which are ours)."""

    v_rep: float = Field(6.19664, ge=0, description="V_Rep: the largest repulsion velocity, m/s")
    p_rep: float = Field(0.4, gt=0, description="Slope_Rep: the repulsion's slope, 1/s")
    r0_rep: float = Field(-1.0, description="the repulsion's range, m (negative: the formation's spacing)")
    c_frict: float = Field(0.023802, ge=0, description="C_Frict: the friction coefficient")
    v_frict: float = Field(0.5, ge=0, description="V_Frict: the velocity difference always allowed, m/s")
    p_frict: float = Field(0.4, gt=0, description="Slope_Frict: the friction's braking slope, 1/s")
    a_frict: float = Field(2.5, gt=0, description="Acc_Frict: the friction's braking acceleration, m/s^2")
    r0_frict_offset: float = Field(10.0, description="R_0_Offset_Frict: friction from r0_rep plus this, m")
    v_shill: float = Field(6.52174, ge=0, description="V_Shill: the shill agents' speed, m/s")
    p_shill: float = Field(0.4, gt=0, description="Slope_Shill: the shill's braking slope, 1/s")
    a_shill: float = Field(2.5, gt=0, description="Acc_Shill: the shill's braking acceleration, m/s^2")
    r0_shill: float = Field(0.0, description="R_0_Shill: the shill's distance offset, m")
    obstacle_join: float = Field(
        3.0, gt=0, description="consecutive returns whose ranges differ by less are one obstacle, m"
    )
    max_neighbours: int = Field(10, ge=0, le=64, description="the nearest this many heard drones interact")
    normalize: bool = Field(
        True, description="the sum's speed is the self-propulsion's (robotsim); off: the sum saturated at max_speed"
    )
    slot_gain: float = Field(0.8, gt=0, description="k of the slot tracker's v_pref = v_leader + k (slot - p), 1/s")
    lead_time: float = Field(0.0, ge=0, description="the follower heads for where its slot will be after this long, s")
    heading_smoothing: float = Field(0.0, ge=0, description="time constant of the smoothed leader heading, s")
    leader_keepout: float = Field(0.0, ge=0, description="a way to the slot this near the leader goes round it, m")


@njit(cache=True, error_model="numpy")
def braking_curve(r, a, p, v_max):
    """robotsim's ``VelDecayLinSqrt(r, p, a, v_max, 0)``: the velocity difference allowed at
    distance ``r`` by a linear-then-square-root braking curve, at most ``v_max``."""
    vel = r * p
    if a <= 0.0 or p <= 0.0 or vel <= 0.0:
        return 0.0
    if vel < a / p:
        return min(vel, v_max)
    return min(math.sqrt(2.0 * a * r - a * a / (p * p)), v_max)


@njit(cache=True, error_model="numpy")
def _match(vx, vy, target_x, target_y, distance, curve, slack, coefficient):
    """robotsim's velocity matching (friction and shill): the velocity to add so that the drone's
    velocity ``(vx, vy)`` comes no more than the braking curve ``curve`` = (a, p) allows from
    ``target``."""
    dx, dy = target_x - vx, target_y - vy
    diff = math.sqrt(dx * dx + dy * dy)
    allowed = max(slack, braking_curve(distance, curve[0], curve[1], diff))
    if diff <= allowed or diff <= 0.0:
        return 0.0, 0.0
    scale = coefficient * (diff - allowed) / diff
    return scale * dx, scale * dy


@njit(cache=True, _nrt=True, error_model="numpy")
def vasarhelyi_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its preferred velocity (see the module's
    docstring)."""
    config = obs.config
    estimate = memory[:, 0]
    r0_rep = params.r0_rep if params.r0_rep >= 0.0 else config.spacing
    r0_frict = r0_rep + params.r0_frict_offset
    for i in range(first, last):
        if not obs.active[i]:
            continue
        vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
        sx, sy, following = slot_or_destination(i, obs, estimate, params)
        mode = FORMATION if following else SELF_LEAD
        total_x, total_y = sx, sy
        # repulsion and friction, from the drones heard
        for k in range(min(obs.neighbour_count[i], int(params.max_neighbours))):
            rx, ry = obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1]
            r = math.sqrt(rx * rx + ry * ry)
            if r <= 0.0:
                continue
            if r < r0_rep:
                push = min(params.v_rep, params.p_rep * (r0_rep - r))
                total_x -= push * rx / r
                total_y -= push * ry / r
            # the other's velocity: relative as heard, made absolute
            ox, oy = vx + obs.neighbour_velocity[i, k, 0], vy + obs.neighbour_velocity[i, k, 1]
            fx, fy = _match(vx, vy, ox, oy, r - r0_frict, (params.a_frict, params.p_frict), params.v_frict,
                            params.c_frict)  # fmt: skip
            total_x += fx
            total_y += fy
        # shill agents: one on the nearest return of each run of returns, flying away from it
        nearest, b = next_obstacle(i, obs, 0, params.obstacle_join)
        while nearest >= 0:
            distance = obs.ranges[i, nearest]
            angle = obs.heading[i] + obs.beam_angles[nearest]
            away_x, away_y = -math.cos(angle), -math.sin(angle)
            fx, fy = _match(vx, vy, params.v_shill * away_x, params.v_shill * away_y, distance - params.r0_shill,
                            (params.a_shill, params.p_shill), 0.0, 1.0)  # fmt: skip
            total_x += fx
            total_y += fy
            nearest, b = next_obstacle(i, obs, b, params.obstacle_join)
        # robotsim's normalization (CutOffMode false): the sum gives the direction, the
        # self-propulsion the speed (here the slot tracker's, so that a drone can hold its slot)
        speed = math.sqrt(total_x * total_x + total_y * total_y)
        if params.normalize and speed > 0.0:
            target = min(math.sqrt(sx * sx + sy * sy), config.max_speed)
            total_x *= target / speed
            total_y *= target / speed
        elif speed > config.max_speed:
            total_x *= config.max_speed / speed
            total_y *= config.max_speed / speed
        out.velocity[i, 0] = total_x
        out.velocity[i, 1] = total_y
        out.mode[i] = mode
        out.following[i] = following


class Vasarhelyi(HeardSlotFollower, CompiledController):
    """robotsim's optimized flocking, self-propelled toward the formation's slot."""

    name = "vasarhelyi"
    Params = VasarhelyiParams
    range_kernel = vasarhelyi_range
