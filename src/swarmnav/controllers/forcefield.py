"""``forcefield``: the artificial-potential-field baseline standing for the paper's reference [9].

Each drone sums, from its own observation only:

- attraction ``k_a · (goal - p)``: to its slot ``spacing`` behind its leader (plus the leader's
  velocity as feed-forward), or, leading itself, to the destination;
- Khatib repulsion ``k_r (1/ρ - 1/ρ0) / ρ²`` away from every sensed point closer than ``ρ0``
  (ρ is the gap from the body's edge; other drones are sensed points too);
- a vortex field against local minima (De Luca and Oriolo, ICRA 1994): ``k_t`` times the
  repulsion turned 90°, toward the side the goal lay on when the drone met the obstacle, that
  side kept while anything repels (so it slides round instead of stalling, and does not chatter).

It behaves as the paper describes [9]: it reacts to an obstacle only once *both* of that
obstacle's edges are in view (``require_both_edges``; the reaction then lasts while obstacles
are sensed, ``engaged_memory``), and it always treats neighbouring obstacles closer than
``merge_distance`` as one, filling the gap between them with repulsive points even where a drone
could pass. Besides, anything closer than ``always_within`` repels, so that the baseline is not
flown into walls it touches. The command is limited to ``max_speed`` (a drone leading itself to
``cruise_speed``).

A follower places and approaches its slot with the slot tracker coaware uses
(:mod:`swarmnav.controllers.shared.slots`): it approaches its leader no faster than it could stop
``leader_gap`` short of it. coaware's slot prediction (``lead_time``), heading smoothing and way
round the leader (``leader_keepout``) are there too, off by default, because on ``paper`` they
made forcefield worse: with prediction it collided 13 times over seeds 0-9 and never held the
formation; smoothing lowered the formation kept from 0.41 to 0.29; the way round the leader cost
3 collisions.

The defaults are the strongest reading we found on ``paper``, seeds 0-9 (docs/method.md): with
the vortex gain 1, the swarm stalled in front of the narrow pair or in the wall's notch on every
seed; 3 is the gain of {1, 2, 3, 4, 6} that keeps the formation best among those with which every
seed arrives without a collision (with ``leader_gap``; without it, 3 drone collisions).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from pydantic import Field

from swarmnav.controllers.base import AVOIDANCE, FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import approach_speed
from swarmnav.controllers.shared.edges import (
    Scan,
    _point,
    detect_edges,
    hit_points,
    mask_leader,
    merge_close_obstacles,
    new_groups,
)
from swarmnav.controllers.shared.slots import Slot, keep_off_leader, no_leader_heading, preferred_velocity, track_slot
from swarmnav.core.geometry import beam_directions, norm


class ForcefieldMemory(NamedTuple):
    """What a ``forcefield`` drone remembers from step to step."""

    engaged_at: np.ndarray  # (N,) float64, s: when it last saw both edges of an obstacle (-inf: never)
    side: np.ndarray  # (N,) float64: the tangential field's side, +1 or -1, 0 while nothing repels
    leader_heading: np.ndarray  # (N,) float64, rad: its smoothed estimate of its leader's heading (nan: none)

MAX_GROUPS = 64


class ForcefieldParams(ControllerParams):
    """Gains of the force-field baseline."""

    k_attract: float = Field(0.8, gt=0, description="attraction gain toward the slot or destination, 1/s")
    k_repulse: float = Field(150.0, ge=0, description="Khatib repulsion gain k_r, m^3/s")
    influence: float = Field(10.0, gt=0, description="repulsion range ρ0 from the body's edge, m")
    k_tangent: float = Field(
        3.0, ge=0, description="the vortex field: the repulsion turned 90° toward the goal's side, times this"
    )
    require_both_edges: bool = Field(True, description="react to an obstacle only once both its edges are seen")
    merge_distance: float = Field(12.0, ge=0, description="neighbouring obstacles closer than this are one, m")
    fill_spacing: float = Field(1.0, gt=0, description="spacing of the repulsive points filling a merged gap, m")
    leader_mask: float = Field(1.0, ge=0, description="returns within width/2 + this of the leader are the leader, m")
    always_within: float = Field(
        6.0,
        ge=0,
        description="returns closer than this (from the body's edge) repel even before both edges were seen: "
        "no potential-field drone flies into a wall it is touching; 0 is [9] to the letter, m",
    )
    engaged_memory: float = Field(
        2.0, ge=0, description="seconds an obstacle stays engaged once both its edges were seen, s"
    )
    # the slot tracker shared with coaware (controllers.slots)
    lead_time: float = Field(
        0.0, ge=0, description="the follower heads for where its slot will be after this long (0: the slot), s"
    )
    heading_smoothing: float = Field(
        0.0, ge=0, description="time constant of the follower's estimate of its leader's heading (0: as measured), s"
    )
    leader_keepout: float = Field(
        0.0, ge=0, description="a follower whose way to its slot passes this near its leader goes round it (0: off), m"
    )
    leader_gap: float = Field(
        3.0,
        ge=0,
        description="a follower approaches its leader no faster than it could stop this far from it (0: off), m",
    )
    brake_share: float = Field(0.5, gt=0, le=1, description="share of max_accel assumed for braking (leader_gap)")


@njit(cache=True)
def _repulsion(px, py, qx, qy, rho0, k_r, half_width):
    """Khatib's repulsion from point q on the drone at p (relative coordinates: p = 0)."""
    d = norm(qx - px, qy - py)
    rho = max(0.05, d - half_width)
    if rho >= rho0 or d < 1e-9:
        return 0.0, 0.0
    magnitude = k_r * (1.0 / rho - 1.0 / rho0) / (rho * rho)
    return magnitude * (px - qx) / d, magnitude * (py - qy) / d


@njit(cache=True)
def repulsive_field(r, beta, directions, valid, config, params, engaged):
    """Sum of the repulsion from the obstacles the baseline reacts to, in the drone's frame:
    every obstacle while ``engaged`` (both edges of one were seen lately), otherwise only those
    with both edges in view, and any return closer than ``always_within``. Returns the force
    and whether an obstacle with both edges in view was seen."""
    rr = np.where(valid, r, np.inf)
    P = np.empty((2, rr.shape[0]))
    hit_points(rr, directions, P)
    scan = Scan(rr, beta, P, valid)
    gap_link = 2.0 * config.safe_distance + config.width
    groups = new_groups(MAX_GROUPS)
    n = detect_edges(scan, config.sensor_range, gap_link, 0.5, groups)
    # merge neighbours closer than merge_distance, whatever the gap between them
    clusters = new_groups(MAX_GROUPS)
    m = merge_close_obstacles(scan, groups, n, params.merge_distance, False, clusters)
    c_first, c_last, c_lv, c_rv = clusters
    fx = 0.0
    fy = 0.0
    half = config.width / 2.0
    both_seen = False
    for c in range(m):
        both = c_lv[c] and c_rv[c]
        both_seen = both_seen or both
        react = engaged or both or params.require_both_edges < 0.5
        previous = -1
        for b in range(c_first[c], c_last[c] + 1):
            if rr[b] == np.inf:
                continue
            if not react and rr[b] - half >= params.always_within:
                continue
            qx, qy = _point(P, b)
            if previous >= 0 and b > previous + 1:
                # a merged gap: fill it with repulsive points
                ax, ay = _point(P, previous)
                length = norm(qx - ax, qy - ay)
                count = int(length / params.fill_spacing)
                for k in range(1, count):
                    u = k / count
                    ex, ey = _repulsion(
                        0.0, 0.0, ax + u * (qx - ax), ay + u * (qy - ay), params.influence, params.k_repulse, half
                    )
                    fx += ex
                    fy += ey
            ex, ey = _repulsion(0.0, 0.0, qx, qy, params.influence, params.k_repulse, half)
            fx += ex
            fy += ey
            previous = b
    return fx, fy, both_seen


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet makes each drone's scratch
@njit(cache=True, _nrt=True)
def forcefield_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its sum of attraction, repulsion and
    tangential term, saturated."""
    t, position, heading, destination = obs.t, obs.position, obs.heading, obs.destination
    leader_visible, leader_position = obs.leader_visible, obs.leader_position
    ranges, beam_angles, active, config = obs.ranges, obs.beam_angles, obs.active, obs.config
    out_velocity, out_mode, out_following = out
    engaged_at, tangent_side, leader_heading_estimate = memory
    directions = beam_directions(beam_angles)
    for i in range(first, last):
        if not active[i]:
            continue
        px = position[i, 0]
        py = position[i, 1]
        h = heading[i]
        following = leader_visible[i]
        lx = leader_position[i, 0]
        ly = leader_position[i, 1]
        if following:
            # attraction to the slot tracker's target, with the leader's velocity fed forward
            slot = track_slot(i, obs, leader_heading_estimate, params)
            ax, ay = preferred_velocity(px, py, slot, params.k_attract, np.inf)
            top = config.max_speed
        else:
            leader_heading_estimate[i] = np.nan
            slot = Slot(px, py, 0.0, 0.0, 0.0, 0.0, px, py, destination[i, 0], destination[i, 1])
            dx = destination[i, 0] - px
            dy = destination[i, 1] - py
            dist = norm(dx, dy)
            speed = approach_speed(dist, config.cruise_speed, config.max_accel, 0.5)
            ax = speed * dx / dist if dist > 1e-9 else 0.0
            ay = speed * dy / dist if dist > 1e-9 else 0.0
            top = config.cruise_speed
        valid = np.empty(ranges.shape[1], np.bool_)
        mask_leader(ranges[i], directions, h, following, lx, ly, config.width / 2.0 + params.leader_mask, valid)
        engaged = t - engaged_at[i] <= params.engaged_memory
        rx, ry, both_seen = repulsive_field(ranges[i], beam_angles, directions, valid, config, params, engaged)
        if both_seen:
            engaged_at[i] = t
        # into the world frame
        c = math.cos(h)
        s = math.sin(h)
        wx = c * rx - s * ry
        wy = s * rx + c * ry
        if wx != 0.0 or wy != 0.0:
            # tangential term: the repulsion turned 90° toward the side the goal lay on when the
            # drone met the obstacle; the side is kept until it is clear, so it slides round
            if tangent_side[i] == 0.0:
                tangent_side[i] = 1.0 if ax * wy - ay * wx < 0.0 else -1.0
            side = tangent_side[i]
            wx, wy = wx - side * params.k_tangent * wy, wy + side * params.k_tangent * wx
            out_mode[i] = AVOIDANCE
        else:
            tangent_side[i] = 0.0
            out_mode[i] = FORMATION if following else SELF_LEAD
        vx = ax + wx
        vy = ay + wy
        speed = norm(vx, vy)
        if speed > top:
            vx *= top / speed
            vy *= top / speed
        out_velocity[i, 0] = vx
        out_velocity[i, 1] = vy
        if following:
            keep_off_leader(i, lx, ly, slot, config, params, out_velocity)
        out_following[i] = following


class Forcefield(CompiledController):
    """Attraction to the slot, Khatib repulsion from what is sensed, as [9] does."""

    name = "forcefield"
    Params = ForcefieldParams
    range_kernel = forcefield_range

    def new_memory(self, n_drones: int) -> ForcefieldMemory:
        return ForcefieldMemory(
            engaged_at=np.full(n_drones, -np.inf), side=np.zeros(n_drones), leader_heading=no_leader_heading(n_drones)
        )
