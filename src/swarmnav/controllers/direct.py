"""``direct``: the reference controller without any avoidance.

The head of a queue (or a drone whose leader is out of sight) flies straight at its
destination and stops there; a follower steers at its slot in the shape (in a queue ``spacing``
behind its leader) at the leader's speed plus ``gain`` times the distance error. For tests and benchmarks.
"""

from __future__ import annotations

import math

from numba import njit
from pydantic import Field

from swarmnav.controllers.base import FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import approach_speed, unit
from swarmnav.controllers.shared.slots import slot_of
from swarmnav.core.geometry import norm


class DirectParams(ControllerParams):
    gain: float = Field(0.8, gt=0, description="speed added per metre of distance error, 1/s")


@njit(cache=True)
def direct_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1`` straight at its slot, or at its destination
    when it leads itself."""
    position, velocity, destination, active, config = (
        obs.position,
        obs.velocity,
        obs.destination,
        obs.active,
        obs.config,
    )
    leader_visible, leader_position, leader_velocity = obs.leader_visible, obs.leader_position, obs.leader_velocity
    leader_heading = obs.leader_heading
    out_velocity, out_mode, out_following = out
    for i in range(first, last):
        if not active[i]:
            continue
        if leader_visible[i]:
            lx = position[i, 0] + leader_position[i, 0]
            ly = position[i, 1] + leader_position[i, 1]
            offset = obs.slot_offset[i]
            sx, sy = slot_of(lx, ly, leader_heading[i], offset)
            dx = sx - position[i, 0]
            dy = sy - position[i, 1]
            lvx = velocity[i, 0] + leader_velocity[i, 0]
            lvy = velocity[i, 1] + leader_velocity[i, 1]
            error = norm(leader_position[i, 0], leader_position[i, 1]) - norm(offset[0], offset[1])
            speed = max(0.0, min(config.max_speed, math.sqrt(lvx * lvx + lvy * lvy) + params.gain * error))
            speed = min(speed, params.gain * math.sqrt(dx * dx + dy * dy) + math.sqrt(lvx * lvx + lvy * lvy))
            ux, uy = unit(dx, dy)
            out_velocity[i, 0] = speed * ux
            out_velocity[i, 1] = speed * uy
            out_mode[i] = FORMATION
            out_following[i] = True
        else:
            dx = destination[i, 0] - position[i, 0]
            dy = destination[i, 1] - position[i, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            speed = approach_speed(dist, config.cruise_speed, config.max_accel, 0.5)
            ux, uy = unit(dx, dy)
            out_velocity[i, 0] = speed * ux
            out_velocity[i, 1] = speed * uy
            out_mode[i] = SELF_LEAD
            out_following[i] = False


class Direct(CompiledController):
    """Straight to the destination or the slot; no obstacle avoidance."""

    name = "direct"
    obstacle_models = ("beams", "exact")  # it reads neither
    Params = DirectParams
    range_kernel = direct_range
