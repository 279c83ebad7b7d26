"""The neighbour channel: what a drone hears of the others by radio (docs/method.md,
"communication").

Every step each present drone whose link is up sends its position and velocity. A drone whose own
link is up hears the messages of the drones within ``range`` of it, each message lost with
probability ``loss`` (drawn from the run's seed, per step, receiver and sender), and keeps the
``max_neighbours`` nearest, nearest first. With ``delay`` d a message heard at step k was sent at
step k − d (before step d: at step 0), so the position it tells is where its sender was then, and
the nearest are the nearest by those positions. A ``comm_loss`` fault cuts a drone's link both
ways. Positions are given relative to the receiver, velocities relative to its own (as the leader
link gives them).

The channel is off (``max_neighbours`` 0, no cost) unless the scenario or the controller asks for
it: ``sensors.neighbour.max_neighbours``, or, unset, the controller's ``wanted_neighbours``.
"""

from __future__ import annotations

import math

import numpy as np

from swarmnav.geometry import borrowing
from swarmnav.records import NeighbourChannel, NeighbourParams
from swarmnav.sensors import hash_uniform

# the hash stream of message losses, apart from the beams' noise and dropout streams
LOSS_STREAM = 7_000_003


def neighbour_params(scn, wanted: int = 0) -> NeighbourParams:
    """The channel of a scenario's drones; ``wanted``: what the controller asks for when the
    scenario does not say."""
    spec = scn.sensors.neighbour
    k = spec.max_neighbours if spec.max_neighbours is not None else int(wanted)
    search = spec.range + spec.delay * scn.dt * scn.swarm.drone.max_speed
    return NeighbourParams(float(spec.range), int(k), int(spec.delay), float(spec.loss), float(search))


def new_channel(drones: int, params: NeighbourParams) -> NeighbourChannel:
    rows = params.delay + 1 if params.max_neighbours > 0 else 1
    shape = (rows, drones)
    return NeighbourChannel(np.zeros((*shape, 2)), np.zeros((*shape, 2)), np.zeros(shape, np.bool_),
                            np.zeros(max(1, params.max_neighbours)))  # fmt: skip


def new_neighbour_arrays(drones: int, params: NeighbourParams):
    """Sensed's four neighbour arrays, empty."""
    k = params.max_neighbours
    return (np.zeros(drones, np.int64), np.zeros((drones, k), np.int64), np.zeros((drones, k, 2)),
            np.zeros((drones, k, 2)))  # fmt: skip


@borrowing
def sense_neighbours(step, swarm, present, params, seed, grid, channel, sensed):
    """Send this step's messages and fill every drone's ``sensed.neighbour_*`` (eight parameters:
    the step, the swarm, its present mask, the channel's parameters, the run's seed, the drones'
    grid (binned this step), the messages in flight and the output)."""
    k_max = params.max_neighbours
    if k_max <= 0:
        return
    n = swarm.position.shape[0]
    rows = params.delay + 1
    now = step % rows
    for i in range(n):
        channel.position[now, i, 0] = swarm.position[i, 0]
        channel.position[now, i, 1] = swarm.position[i, 1]
        channel.velocity[now, i, 0] = swarm.velocity[i, 0]
        channel.velocity[now, i, 1] = swarm.velocity[i, 1]
        channel.sent[now, i] = present[i] and swarm.link_up[i]
    heard = (step - params.delay) % rows if step >= params.delay else 0
    cells = int(math.ceil(params.search / grid.cell))
    range_sq = params.range * params.range
    dist = channel.distance
    for i in range(n):
        count = 0
        if present[i] and swarm.link_up[i]:
            px, py = swarm.position[i, 0], swarm.position[i, 1]
            cx = int((px - grid.x0) // grid.cell)
            cy = int((py - grid.y0) // grid.cell)
            limit_sq = range_sq
            for gy in range(max(0, cy - cells), min(grid.ny, cy + cells + 1)):
                for gx in range(max(0, cx - cells), min(grid.nx, cx + cells + 1)):
                    c = gy * grid.nx + gx
                    for s in range(grid.start[c], grid.start[c + 1]):
                        j = grid.items[s]
                        if j == i or not channel.sent[heard, j]:
                            continue
                        dx = channel.position[heard, j, 0] - px
                        dy = channel.position[heard, j, 1] - py
                        d = dx * dx + dy * dy
                        if d >= limit_sq:
                            continue
                        if params.loss > 0.0 and hash_uniform(seed, step, i, LOSS_STREAM + j) < params.loss:
                            continue
                        # insertion, nearest first (ties: the lower id first, as the cells are scanned)
                        if count < k_max:
                            count += 1
                        m = count - 1
                        ids = sensed.neighbour_id
                        while m > 0 and (d < dist[m - 1] or (d == dist[m - 1] and j + 1 < ids[i, m - 1])):
                            dist[m] = dist[m - 1]
                            sensed.neighbour_id[i, m] = sensed.neighbour_id[i, m - 1]
                            m -= 1
                        dist[m] = d
                        sensed.neighbour_id[i, m] = j + 1
                        if count == k_max:
                            limit_sq = dist[k_max - 1]
            for m in range(count):
                j = sensed.neighbour_id[i, m] - 1
                sensed.neighbour_position[i, m, 0] = channel.position[heard, j, 0] - px
                sensed.neighbour_position[i, m, 1] = channel.position[heard, j, 1] - py
                sensed.neighbour_velocity[i, m, 0] = channel.velocity[heard, j, 0] - swarm.velocity[i, 0]
                sensed.neighbour_velocity[i, m, 1] = channel.velocity[heard, j, 1] - swarm.velocity[i, 1]
        sensed.neighbour_count[i] = count
