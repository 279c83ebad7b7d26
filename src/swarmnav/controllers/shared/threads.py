"""Any built-in controller's decisions, on one core or on every core. A controller that sets
``range_kernel(first, last, obs, params, memory, out)``, its decisions for drones ``first`` ..
``last - 1``, gets :func:`decide_all` as its ``kernel`` (unless it has its own) and
:func:`decide_parallel` as its ``parallel_kernel``
(:class:`~swarmnav.controllers.base.CompiledController`): the drones split into chunks, one per
thread, bit for bit the serial decisions, since a drone's row depends on its own observation
only."""

from __future__ import annotations

from numba import njit, prange
from numba.extending import overload

from swarmnav.core.records import Observations


def decide_range(first, last, obs, params, memory, out):
    """The ``range_kernel`` of the controller whose parameter tuple ``params`` is."""
    type(params).controller.range_kernel(first, last, obs, params, memory, out)


@overload(decide_range, inline="always")
def _decide_range_compiled(first, last, obs, params, memory, out):
    range_kernel = params.instance_class.controller.range_kernel

    def impl(first, last, obs, params, memory, out):
        range_kernel(first, last, obs, params, memory, out)

    return impl


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet the range kernels make their workspaces
@njit(cache=True, _nrt=True)
def decide_all(obs, params, memory, out):
    """The decisions of every drone, on this thread."""
    n = obs.position.shape[0]
    # 0 * n: numba would compile the range kernel once more for a literal 0
    decide_range(0 * n, n, obs, params, memory, out)


@njit(cache=True)
def decide_parallel(chunks, obs, params, memory, out):
    """The decisions of every drone, ``chunks`` chunks of drones on numba's threads."""
    _decide_threads(chunks, obs.t, obs.position, obs.velocity, obs.heading, obs.destination, obs.leader_visible,
                    obs.leader_position, obs.leader_velocity, obs.leader_heading, obs.ranges, obs.beam_angles,
                    obs.active, obs.config, obs.neighbour_count, obs.neighbour_id, obs.neighbour_position,
                    obs.neighbour_velocity, obs.slot_offset, obs.edge_count, obs.edges, obs.disc_count, obs.discs,
                    params, memory, out)  # fmt: skip


# Twenty-six parameters: numba's parallel loops take arrays, scalars and records of those, but not a
# record that holds a record (the observations hold the drones' config), so the observations come
# in field by field and are made into a record again inside the loop.
# _nrt=True said outright: the range kernels make their workspaces, one per chunk
@njit(cache=True, parallel=True, _nrt=True)
def _decide_threads(chunks, t, position, velocity, heading, destination, leader_visible, leader_position,
                    leader_velocity, leader_heading, ranges, beam_angles, active, config, neighbour_count,
                    neighbour_id, neighbour_position, neighbour_velocity, slot_offset, edge_count, edges, disc_count,
                    discs, params, memory, out):  # fmt: skip
    n = position.shape[0]
    for c in prange(chunks):
        obs = Observations(t, position, velocity, heading, destination, leader_visible, leader_position,
                           leader_velocity, leader_heading, ranges, beam_angles, active, config, neighbour_count,
                           neighbour_id, neighbour_position, neighbour_velocity, slot_offset, edge_count, edges,
                           disc_count, discs)  # fmt: skip
        decide_range(c * n // chunks, (c + 1) * n // chunks, obs, params, memory, out)
