"""Two controllers of your own, as docs/your-controller.md walks through them.

``Pursuit`` is plain Python: one drone at a time. ``CompiledPursuit`` is the same law as a numba
kernel over all drones, which the engine runs inside its compiled step loop. Name either one
wherever swarmnav takes a controller:

    swarmnav run paper --controller examples/my_controllers.py:Pursuit
    swarmnav compare forest --controllers coaware,examples/my_controllers.py:CompiledPursuit --seeds 4
"""

from __future__ import annotations

import math

from numba import njit
from pydantic import Field

from swarmnav import Command, CompiledController, DroneObservation, PerDroneController
from swarmnav.codes import FORMATION, SELF_LEAD  # the mode numbers a kernel writes
from swarmnav.controllers import ControllerParams


class PursuitParams(ControllerParams):
    gain: float = Field(0.5, gt=0, description="speed added per metre short of the spacing, 1/s")


def pursuit(dx: float, dy: float, spacing: float, leader_speed: float, gain: float, max_speed: float):
    """The velocity that closes on a point (dx, dy) away, to ``spacing`` from it."""
    distance = math.sqrt(dx * dx + dy * dy)
    if distance < 1e-9:
        return 0.0, 0.0
    speed = max(0.0, min(max_speed, leader_speed + gain * (distance - spacing)))
    return speed * dx / distance, speed * dy / distance


class Pursuit(PerDroneController):
    """Each follower pursues its leader to the formation spacing; a drone with no leader in sight
    flies at its destination. No obstacle avoidance: a baseline to beat."""

    name = "pursuit"
    Params = PursuitParams

    def act_one(self, o: DroneObservation) -> Command:
        c = o.config
        if o.leader_visible:
            lvx, lvy = o.velocity + o.leader_velocity  # the leader's velocity is heard relative to ours
            leader_speed = math.sqrt(lvx * lvx + lvy * lvy)
            vx, vy = pursuit(*o.leader_position, c.spacing, leader_speed, self.params.gain, c.max_speed)
            return Command((vx, vy), "formation", following=True)
        dx, dy = o.destination - o.position
        vx, vy = pursuit(dx, dy, 0.0, 0.0, self.params.gain, c.cruise_speed)
        return Command((vx, vy), "self_lead")


_pursuit = njit(cache=True)(pursuit)


@njit(cache=True)
def pursuit_kernel(obs, params, memory, out):
    velocity_out, mode_out, following_out = out
    c = obs.config
    for i in range(obs.position.shape[0]):
        if not obs.active[i]:
            continue
        if obs.leader_visible[i]:
            lvx = obs.velocity[i, 0] + obs.leader_velocity[i, 0]
            lvy = obs.velocity[i, 1] + obs.leader_velocity[i, 1]
            vx, vy = _pursuit(obs.leader_position[i, 0], obs.leader_position[i, 1], c.spacing,
                              math.sqrt(lvx * lvx + lvy * lvy), params.gain, c.max_speed)
            mode_out[i], following_out[i] = FORMATION, True
        else:
            vx, vy = _pursuit(obs.destination[i, 0] - obs.position[i, 0], obs.destination[i, 1] - obs.position[i, 1],
                              0.0, 0.0, params.gain, c.cruise_speed)
            mode_out[i], following_out[i] = SELF_LEAD, False
        velocity_out[i, 0], velocity_out[i, 1] = vx, vy


class CompiledPursuit(CompiledController):
    """``Pursuit`` as a numba kernel over every drone."""

    name = "compiled-pursuit"
    Params = PursuitParams
    kernel = pursuit_kernel
