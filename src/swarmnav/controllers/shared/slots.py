"""Following a leader: where a drone's slot in the queue is, and how it heads for it. One slot
tracker for every controller that keeps the formation (coaware's Algorithm 2 steers by its own
law; forcefield and the other baselines fly the preferred velocity of :func:`preferred_velocity`).

- The slot is at the drone's offset in its shape from the leader, in the leader's frame
  (:func:`slot_of`; in a queue ``spacing`` behind along the leader's heading), the heading
  low-pass filtered by the follower (:func:`smoothed_leader_heading`, ``heading_smoothing``)
  so that the slot does not jump when the leader turns.
- The follower heads for where the slot will be ``lead_time`` from now at the leader's velocity,
  or, when the straight way to it passes closer than ``leader_keepout`` to the leader, for a
  waypoint beside the leader (:func:`head_for`).
- Its preferred velocity is ``v_leader + k (target - p)``, saturated (:func:`preferred_velocity`).
- Its own sensor ignores its leader's body, so it approaches the leader no faster than it could
  brake to a stop ``leader_gap`` short of it (:func:`keep_off_leader`).

Every function reads the parameters it needs by name (``lead_time``, ``heading_smoothing``,
``leader_keepout``, ``leader_gap``, ``brake_share``) from the controller's parameter tuple, so a
controller that follows a leader declares them.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from swarmnav.controllers.shared.common import approach_speed, cap_approach, unit
from swarmnav.core.geometry import norm, wrap_angle
from swarmnav.core.jit import borrowing, borrowing_inline


class Slot(NamedTuple):
    """Where a follower's place in the queue is this step, and where it heads for
    (controllers.slots); positions and velocities absolute."""

    leader_x: float  # m, the leader
    leader_y: float  # m
    leader_vx: float  # m/s, the leader's velocity
    leader_vy: float  # m/s
    leader_speed: float  # m/s
    leader_heading: float  # rad, the follower's smoothed estimate of it
    slot_x: float  # m, the slot, spacing behind the leader along that heading
    slot_y: float  # m
    target_x: float  # m, where the follower heads for: the slot lead_time ahead, or a waypoint round the leader
    target_y: float  # m


@njit(cache=True)
def slot_behind(leader_x, leader_y, leader_heading, spacing, shift):
    """The slot ``spacing`` behind the leader along its heading, moved ``shift`` metres to
    the leader's left (negative: right)."""
    c = math.cos(leader_heading)
    s = math.sin(leader_heading)
    return leader_x - spacing * c - shift * s, leader_y - spacing * s + shift * c


@borrowing_inline
def slot_of(leader_x, leader_y, leader_heading, offset):
    """The slot at ``offset`` (forward, left; a queue's is ``(-spacing, 0)``) from the leader,
    in the leader's frame (``Observations.slot_offset``)."""
    return slot_behind(leader_x, leader_y, leader_heading, -offset[0], offset[1])


@borrowing_inline
def smoothed_leader_heading(estimate, i, measured, dt, time_constant):
    """Drone ``i``'s low-pass estimate (``estimate``, (N,), nan: none yet) of its leader's
    heading: first order on the circle, with ``time_constant`` (0: the heading as measured)."""
    if math.isnan(estimate[i]) or time_constant <= 0.0:
        estimate[i] = measured
    else:
        alpha = min(1.0, dt / time_constant)
        estimate[i] = wrap_angle(estimate[i] + alpha * wrap_angle(measured - estimate[i]))
    return estimate[i]


@borrowing
def head_for(position, leader, slot, leader_velocity, params):
    """The point a follower heads for (all pairs (x, y)): where the slot will be ``lead_time``
    from now, or, when the straight way to the slot passes closer than ``leader_keepout`` to the
    leader (a drone joining from ahead or from the side), a waypoint beside the leader."""
    way_x, way_y = around_leader(position, leader, slot, params.leader_keepout)
    if way_x != slot[0] or way_y != slot[1]:
        return way_x, way_y
    return slot[0] + params.lead_time * leader_velocity[0], slot[1] + params.lead_time * leader_velocity[1]


@borrowing
def around_leader(position, leader, goal, keepout):
    """Where to head for ``goal`` without passing closer than ``keepout`` to the leader: the
    goal itself, or a waypoint beside the leader on the drone's side of the straight line."""
    px, py = position
    leader_x, leader_y = leader
    goal_x, goal_y = goal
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
def track_slot(i, obs, estimate, params):
    """Drone ``i``'s :class:`~swarmnav.controllers.shared.slots.Slot` while it sees its leader (``estimate``: the
    drones' smoothed leader headings, (N,))."""
    config = obs.config
    px = obs.position[i, 0]
    py = obs.position[i, 1]
    leader_x = px + obs.leader_position[i, 0]
    leader_y = py + obs.leader_position[i, 1]
    leader_vx = obs.velocity[i, 0] + obs.leader_velocity[i, 0]
    leader_vy = obs.velocity[i, 1] + obs.leader_velocity[i, 1]
    heading = smoothed_leader_heading(estimate, i, obs.leader_heading[i], config.dt, params.heading_smoothing)
    slot_x, slot_y = slot_of(leader_x, leader_y, heading, obs.slot_offset[i])
    target_x, target_y = head_for((px, py), (leader_x, leader_y), (slot_x, slot_y), (leader_vx, leader_vy), params)
    return Slot(leader_x, leader_y, leader_vx, leader_vy, norm(leader_vx, leader_vy), heading, slot_x, slot_y,
                target_x, target_y)  # fmt: skip


@borrowing
def preferred_velocity(px, py, slot, gain, top):
    """The velocity a follower at ``(px, py)`` would fly to hold its ``slot``: the leader's
    velocity plus ``gain`` (1/s) times the way to the slot's target point, saturated at ``top``."""
    vx = slot.leader_vx + gain * (slot.target_x - px)
    vy = slot.leader_vy + gain * (slot.target_y - py)
    speed = norm(vx, vy)
    if speed > top:
        vx *= top / speed
        vy *= top / speed
    return vx, vy


@borrowing
def keep_off_leader(i, rel_x, rel_y, slot, config, params, out_velocity):
    """Cap drone ``i``'s speed of approach to its leader (at ``(rel_x, rel_y)`` from it, moving as
    ``slot`` says) so that it could brake (at ``brake_share`` of ``max_accel``) to a stop
    ``leader_gap`` short of it: the stopping-distance rule for the one drone whose position a
    follower knows (its sensor ignores the leader's body). ``leader_gap`` 0: off."""
    cap_approach(i, rel_x, rel_y, slot.leader_vx, slot.leader_vy, params.leader_gap,
                 params.brake_share * config.max_accel, out_velocity)  # fmt: skip


@njit(cache=True)
def slot_or_destination(i, obs, estimate, params):
    """The baselines' preferred velocity for drone ``i``: following its leader,
    :func:`preferred_velocity` to its slot (``params.slot_gain``, saturated at ``max_speed``);
    leading itself, at its destination at ``cruise_speed``, slowing to stop there. Returns
    ``(vx, vy, following)``."""
    config = obs.config
    px, py = obs.position[i, 0], obs.position[i, 1]
    if obs.leader_visible[i]:
        slot = track_slot(i, obs, estimate, params)
        vx, vy = preferred_velocity(px, py, slot, params.slot_gain, config.max_speed)
        return vx, vy, True
    dx, dy = obs.destination[i, 0] - px, obs.destination[i, 1] - py
    speed = approach_speed(math.sqrt(dx * dx + dy * dy), config.cruise_speed, config.max_accel, 0.5)
    ux, uy = unit(dx, dy)
    return speed * ux, speed * uy, False


def no_leader_heading(n_drones: int) -> np.ndarray:
    """Smoothed leader headings before the first step: none yet (nan)."""
    return np.full(n_drones, np.nan)


class HeardSlotFollower:
    """What the baselines that fly the slot tracker and hear their ``max_neighbours`` nearest
    (orca, cbf, olfati, vasarhelyi) share as controllers: a drone's memory is its smoothed
    estimate of its leader's heading, an ``(N, 1)`` array for :func:`track_slot`, and the channel
    is asked for ``params.max_neighbours``. Mixed in before
    :class:`~swarmnav.controllers.base.CompiledController`."""

    def new_memory(self, n_drones: int) -> np.ndarray:
        return no_leader_heading(n_drones).reshape(n_drones, 1)

    @property
    def wanted_neighbours(self) -> int:
        return int(self.params.max_neighbours)  # type: ignore[attr-defined]
