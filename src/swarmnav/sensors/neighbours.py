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
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.core.geometry import cell_of
from swarmnav.core.jit import borrowing, borrowing_inline, compiled_only, inlined_copy
from swarmnav.core.records import Parallel
from swarmnav.sensors.range import hash_uniform


class NeighbourParams(NamedTuple):
    """The neighbour channel (swarmnav.sensors.neighbours): what each drone hears of the others by radio."""

    range: float  # m: messages come from drones this near (the leader link's range too)
    max_neighbours: int  # K: the nearest this many are kept (0: the channel is off)
    delay: int  # steps: a message tells where its sender was this many steps ago
    loss: float  # probability that a message is lost, drawn per (step, receiver, sender)
    search: float  # m: range plus the farthest a sender flies in delay steps (the grid holds where drones are now)


class NeighbourChannel(NamedTuple):
    """The messages in flight: every drone's state over the last ``delay + 1`` steps."""

    position: np.ndarray  # (D + 1, N, 2) float64, m; row step % (D + 1) is that step's
    velocity: np.ndarray  # (D + 1, N, 2) float64, m/s
    sent: np.ndarray  # (D + 1, N) bool: the drone was present and its link up
    distance: np.ndarray  # (K,) float64, m²: scratch of the nearest-K insertion (the phase allocates nothing)
    # (N, 2) float64, m: the arriving messages' positions in the drone grid's item order, NaN where
    # no message was sent; the search reads a cell's candidates from consecutive memory (orca on
    # RVO2's work, 10,000 drones, one thread: 2.07 to 1.96 µs per drone-step)
    by_cell: np.ndarray


class Hearing(NamedTuple):
    """One step of the neighbour channel, as its search reads it (swarmnav.sensors.neighbours)."""

    step: int  # the step, which keys the message losses
    heard: int  # the row of NeighbourChannel whose messages arrive this step
    seed: int  # the run's seed
    cells: int  # the search's reach in grid cells (range plus the delay's drift)
    present: np.ndarray  # (N,) bool: drones in the world this step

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
                            np.zeros(max(1, params.max_neighbours)), np.zeros((drones, 2)))  # fmt: skip


@borrowing_inline
def nearest_heard(i, dist, hearing, swarm, params, grid, channel, sensed):
    """Drone ``i``'s ``max_neighbours`` nearest heard messages into ``sensed.neighbour_id[i]``
    (ids + 1, nearest first; equal distances: the lower id first) and their squared distances
    into ``dist``; returns how many. The cells are searched ring by ring outward from the
    drone's own, and the search stops at the first ring that lies wholly beyond the k-th nearest
    so far: in a fleet the nearest eight are one or two rings away, where the range of 150 m spans
    four (1,000 drones: the channel's cost fell from 0.55 to 0.22 µs per drone-step, results
    unchanged). Once it has k, a cell whose rectangle lies beyond the k-th nearest is skipped whole
    (:func:`_cell_beyond`): the far corners of the ring round the drone's own cell."""
    k_max = params.max_neighbours
    px, py = swarm.position[i, 0], swarm.position[i, 1]
    # clamped, as bin_points bins: a drone beyond the grid searches from the edge cell that holds
    # the drones beyond the edge with it (rings counted from a cell outside the grid missed them)
    cx, cy = cell_of(px, py, grid)
    limit_sq = params.range * params.range
    ids = sensed.neighbour_id
    count = 0
    slack = params.search - params.range  # how far a delayed message's sender may have flown since
    # a drone outside the grid shares its edge cells with drones binned there from outside, which a
    # cell's rectangle does not bound: only inside it are whole cells skipped
    inside = grid.x0 <= px <= grid.x0 + grid.nx * grid.cell and grid.y0 <= py <= grid.y0 + grid.ny * grid.cell
    for ring in range(hearing.cells + 1):
        nearest_in_ring = (ring - 1) * grid.cell - slack
        if count == k_max and nearest_in_ring > 0.0 and nearest_in_ring * nearest_in_ring > limit_sq:
            break  # every message of this ring is farther than the k-th nearest
        for gy in range(max(0, cy - ring), min(grid.ny, cy + ring + 1)):
            # the ring's first and last rows whole, the rows between only at its two ends
            stride = 1 if gy == cy - ring or gy == cy + ring else 2 * ring
            for gx in range(cx - ring, cx + ring + 1, stride):
                if gx < 0 or gx >= grid.nx:
                    continue
                if count == k_max and inside and _cell_beyond(px, py, gx, gy, grid, slack, limit_sq):
                    continue
                c = gy * grid.nx + gx
                for s in range(grid.start[c], grid.start[c + 1]):
                    dx = channel.by_cell[s, 0] - px
                    dy = channel.by_cell[s, 1] - py
                    d = dx * dx + dy * dy
                    if not d <= limit_sq:  # beyond reach, or no message (NaN)
                        continue
                    j = grid.items[s]
                    if j == i or (d == limit_sq and (count < k_max or j + 1 > ids[i, k_max - 1])):
                        continue
                    if params.loss > 0.0 and hash_uniform(hearing.seed, hearing.step, i, LOSS_STREAM + j) < params.loss:
                        continue
                    # insertion, nearest first (ties: the lower id first, whatever the scan's order)
                    if count < k_max:
                        count += 1
                    m = count - 1
                    while m > 0 and (d < dist[m - 1] or (d == dist[m - 1] and j + 1 < ids[i, m - 1])):
                        dist[m] = dist[m - 1]
                        ids[i, m] = ids[i, m - 1]
                        m -= 1
                    dist[m] = d
                    ids[i, m] = j + 1
                    if count == k_max:
                        limit_sq = dist[k_max - 1]
    return count


@borrowing_inline
def _cell_beyond(px, py, gx, gy, grid, slack, limit_sq):
    """Whether every message from cell (gx, gy) is farther from (px, py) than ``limit_sq`` (a
    squared distance): the cell's rectangle is, by more than ``slack`` and a hair for rounding.
    A fleet's ring of cells round the drone's own holds its 8 nearest, and its far corners no one
    nearer."""
    left = grid.x0 + gx * grid.cell
    bottom = grid.y0 + gy * grid.cell
    ex = max(0.0, left - px, px - (left + grid.cell))
    ey = max(0.0, bottom - py, py - (bottom + grid.cell))
    near = math.sqrt(ex * ex + ey * ey) - slack - 1e-9
    return near > 0.0 and near * near > limit_sq


# Nine parameters: the drone range of a thread and its scratch on top of the search's own.
@compiled_only
def hear_chunk(dist, first, last, hearing, swarm, params, grid, channel, sensed):
    """Fill ``sensed.neighbour_*`` of drones ``first`` .. ``last - 1`` (``dist``: the insertion's
    scratch, one per thread)."""
    heard = hearing.heard
    for i in range(first, last):
        count = 0
        if hearing.present[i] and swarm.link_up[i]:
            count = nearest_heard(i, dist, hearing, swarm, params, grid, channel, sensed)
            px, py = swarm.position[i, 0], swarm.position[i, 1]
            for m in range(count):
                j = sensed.neighbour_id[i, m] - 1
                sensed.neighbour_position[i, m, 0] = channel.position[heard, j, 0] - px
                sensed.neighbour_position[i, m, 1] = channel.position[heard, j, 1] - py
                sensed.neighbour_velocity[i, m, 0] = channel.velocity[heard, j, 0] - swarm.velocity[i, 0]
                sensed.neighbour_velocity[i, m, 1] = channel.velocity[heard, j, 1] - swarm.velocity[i, 1]
        sensed.neighbour_count[i] = count


_hear_chunk = inlined_copy(hear_chunk)


# _nrt=True said outright: each thread makes its own scratch, and callees inherit the caller's
# setting (this one is called from stepping's borrowing phases)
@njit(cache=True, parallel=True, _nrt=True)
def _hear_threads(chunks, hearing, swarm, params, grid, channel, sensed):
    n = swarm.position.shape[0]
    for c in prange(chunks):
        hear_chunk(np.empty(params.max_neighbours), c * n // chunks, (c + 1) * n // chunks, hearing, swarm, params,
                   grid, channel, sensed)  # fmt: skip


# Nine parameters: the split (serial or threads) on top of the eight the channel was fed before.
def sense_neighbours(split, step, swarm, present, params, seed, grid, channel, sensed):
    """Send this step's messages and fill every drone's ``sensed.neighbour_*``.

    Args:
        split: :class:`~swarmnav.core.records.Serial` or :class:`~swarmnav.core.records.Parallel`; the
            results do not depend on it.
        step: the step; ``seed`` the run's seed (both key the losses).
        swarm: the :class:`~swarmnav.core.records.SwarmState`; ``present`` its present mask.
        params: the channel's :class:`~swarmnav.sensors.neighbours.NeighbourParams`.
        grid: the drones' grid, binned this step; ``channel`` the messages in flight.
        sensed: the observations written.
    """
    if params.max_neighbours <= 0:
        return
    hearing = send(step, swarm, present, params, seed, grid, channel)
    if isinstance(split, Parallel):
        _hear_threads(split.chunks, hearing, swarm, params, grid, channel, sensed)
    else:
        _hear_chunk(channel.distance, 0, swarm.position.shape[0], hearing, swarm, params, grid, channel, sensed)


# Nine parameters: sense_neighbours' own, as numba's overload requires
@overload(sense_neighbours, inline="always")
def _sense_neighbours_compiled(split, step, swarm, present, params, seed, grid, channel, sensed):
    parallel = split.instance_class is Parallel

    def impl(split, step, swarm, present, params, seed, grid, channel, sensed):  # nine parameters: the overload's
        if params.max_neighbours <= 0:
            return
        hearing = send(step, swarm, present, params, seed, grid, channel)
        if parallel:
            _hear_threads(split.chunks, hearing, swarm, params, grid, channel, sensed)
        else:
            n = swarm.position.shape[0]
            _hear_chunk(channel.distance, 0 * n, n, hearing, swarm, params, grid, channel, sensed)

    return impl


@borrowing
def send(step, swarm, present, params, seed, grid, channel):
    """Post this step's messages into ``channel`` and return the :class:`~swarmnav.sensors.neighbours.Hearing`
    of the step: which row of messages arrives now."""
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
    for s in range(grid.start[grid.nx * grid.ny]):
        j = grid.items[s]
        sent = channel.sent[heard, j]
        channel.by_cell[s, 0] = channel.position[heard, j, 0] if sent else np.nan
        channel.by_cell[s, 1] = channel.position[heard, j, 1] if sent else np.nan
    cells = int(math.ceil(params.search / grid.cell))
    return Hearing(step, heard, seed, cells, present)
