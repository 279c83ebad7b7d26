"""Contacts and clearances: bodies (discs of diameter ``width``) against obstacles and each other.

A contact is counted once when it begins: each drone remembers up to :data:`SLOTS` obstacles and
drones it currently touches, and a new event is raised only for a pair not touching the step
before. The smallest clearance (body edge to obstacle, body edge to body edge) is tracked every
step with an exact nearest search that widens ring by ring over the uniform grids, up to
:data:`SEARCH_RINGS` obstacle cells (twice the sensor range) away. A drone whose last searched
obstacle clearance, less how far it has moved since, is above ``ContactMemory.exact_below`` keeps
that bound instead: every reader compares a clearance with a threshold below it or with the least
so far (10,000 drones, 1,000 obstacles, ``direct``: 6 % more agent-steps/s). The separation keeps
one the same way, less the longest way any drone has moved since (``note_drift``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.codes import ACTIVE, CRASHED, CRASHED_MODE, EV_CRASH, EV_DRONE_COLLISION, EV_MODE, EV_OBSTACLE_COLLISION
from swarmnav.core.drones import stop_for_good
from swarmnav.core.events import raise_event
from swarmnav.core.geometry import cell_of, norm, signed_distance
from swarmnav.core.jit import borrowing, compiled_only, inlined_copy
from swarmnav.core.records import ContactMemory, Obstacles, Parallel, Scene

SLOTS = 4

# The nearest search widens this many obstacle grid cells (a cell is the sensor range; the drone
# grid's rings that cover as much): larger gaps may go unseen and leave the minimum untouched
# (null if nothing ever came that close).
SEARCH_RINGS = 2


def new_contact_memory(drones: int, obstacles: int) -> ContactMemory:
    """No drone touches anything yet."""
    return ContactMemory(-np.ones((drones, SLOTS), np.int64), -np.ones((drones, SLOTS), np.int64), np.zeros(drones),
                         np.zeros(drones), -np.ones(obstacles, np.int64), -np.ones((drones, 2 * SLOTS), np.int64),
                         np.zeros((drones, 2)), np.full(drones, -np.inf), np.full(1, np.inf),
                         np.zeros((drones, 2)), np.full(drones, -np.inf), np.zeros(drones), np.zeros(1),
                         np.zeros((drones, 2)), np.full(1, np.inf))  # fmt: skip


@borrowing
def _remember(slots, i, other):
    """Whether ``other`` was already among drone ``i``'s contacts; adds it if not."""
    for s in range(SLOTS):
        if slots[i, s] == other:
            return True
    for s in range(SLOTS):
        if slots[i, s] < 0:
            slots[i, s] = other
            return False
    slots[i, SLOTS - 1] = other
    return False


@borrowing
def _forget_absent(slots, i, touching, n_touching):
    for s in range(SLOTS):
        if slots[i, s] < 0:
            continue
        still = False
        for q in range(n_touching):
            if touching[q] == slots[i, s]:
                still = True
        if not still:
            slots[i, s] = -1


@borrowing
def obstacle_rings(grid):
    """How many rings of cells round its own :func:`nearest_obstacle` searches at most."""
    return min(max(grid.nx, grid.ny), SEARCH_RINGS)


@compiled_only
def nearest_obstacle(px, py, obstacles, touch, touching, visited, stamp):
    """Signed distance from the point to the nearest obstacle (inf if there is none), and the
    ids of obstacles closer than ``touch`` written into ``touching``; returns (distance, count).

    An obstacle lies in every cell its bounding box covers: ``visited[k] = stamp`` marks one
    measured already in this search (``stamp`` must differ from every earlier search's)."""
    grid, bound = obstacles.grid, obstacles.bound
    best = np.inf
    count = 0 * touching.shape[0]  # not 0: numba would compile its users once more for a literal
    if obstacles.kind.shape[0] == 0:
        return best, count
    cx, cy = cell_of(px, py, grid)
    ring = 0
    max_ring = obstacle_rings(grid)
    while ring <= max_ring:
        for iy in range(cy - ring, cy + ring + 1):
            if iy < 0 or iy >= grid.ny:
                continue
            for ix in range(cx - ring, cx + ring + 1):
                if ix < 0 or ix >= grid.nx:
                    continue
                if abs(ix - cx) != ring and abs(iy - cy) != ring:
                    continue
                c = iy * grid.nx + ix
                for q in range(grid.start[c], grid.start[c + 1]):
                    k = grid.items[q]
                    if visited[k] == stamp:
                        continue
                    visited[k] = stamp
                    ddx = bound[k, 0] - px
                    ddy = bound[k, 1] - py
                    centre2 = ddx * ddx + ddy * ddy
                    if math.sqrt(centre2) - bound[k, 2] > max(best, touch):
                        continue
                    # outside the enclosing circle, the point is outside the obstacle
                    inside = centre2 <= bound[k, 2] * bound[k, 2]
                    d = signed_distance(px, py, k, obstacles, inside)
                    if d < best:
                        best = d
                    if d < touch:
                        seen = False
                        for t in range(count):
                            if touching[t] == k:
                                seen = True
                        if not seen and count < touching.shape[0]:
                            touching[count] = k
                            count += 1
        # every obstacle not yet visited lies at least ring * cell away
        if best < np.inf and best <= ring * grid.cell:
            break
        ring += 1
    return best, count


@compiled_only
def drone_contacts(i, step, scene, active, body_width, memory, touching, visited):
    """Drone ``i``'s share of :func:`check_contacts`, which touches only its own rows of
    ``memory`` (:class:`~swarmnav.core.records.ContactMemory`): its clearance and separation, its
    contact slots, and in ``new_contacts[i]`` the obstacles (first ``SLOTS``) and drones (last
    ``SLOTS``) it touches since this step (-1: none). ``touching`` (SLOTS) and ``visited``
    (obstacles) are the calling thread's scratch."""
    pos, present, D = scene.position, scene.present, scene.drones
    new_contacts = memory.new_contacts
    n = pos.shape[0]
    memory.clearance[i] = np.inf
    memory.separation[i] = np.inf
    for s in range(2 * SLOTS):
        new_contacts[i, s] = -1
    if not present[i]:
        return
    px = pos[i, 0]
    py = pos[i, 1]
    if active[i]:
        # the distance to a still obstacle changes by no more than the drone moves: far enough from
        # every threshold a reader compares it with (memory.exact_below), its bound will do
        moved = norm(px - memory.searched_at[i, 0], py - memory.searched_at[i, 1])
        if memory.searched[i] - moved > memory.exact_below[0]:
            memory.clearance[i] = memory.searched[i] - moved
            count = 0 * n
        else:
            d, count = nearest_obstacle(px, py, scene.obstacles, body_width / 2.0, touching, visited, step * n + i)
            memory.clearance[i] = d - body_width / 2.0
            # what lies beyond the rings searched is that far at least, whatever was found
            reach = obstacle_rings(scene.obstacles.grid) * scene.obstacles.grid.cell
            memory.searched[i] = min(d, reach) - body_width / 2.0
            memory.searched_at[i, 0], memory.searched_at[i, 1] = px, py
        _forget_absent(memory.obstacle_slots, i, touching, count)
        fresh = 0 * n  # not 0: numba would compile its users once more for a literal
        for q in range(count):
            if not _remember(memory.obstacle_slots, i, touching[q]):
                new_contacts[i, fresh] = touching[q]
                fresh += 1
    # two drones draw no nearer than each moves: far enough from every threshold a reader compares
    # the separation with (memory.apart_below), its bound will do
    lower = memory.apart[i] - norm(px - memory.apart_at[i, 0], py - memory.apart_at[i, 1]) - (
        memory.drift[0] - memory.drift_at[i])  # fmt: skip
    if lower > memory.apart_below[0]:
        memory.separation[i] = lower
        _forget_absent(memory.drone_slots, i, touching, 0 * n)
        return
    # nearest other drone: ring search over the drone grid, whose cell is its own
    # (world.drone_grid), as far as over the obstacles' grid
    cx, cy = cell_of(px, py, D)
    # every drone beyond ring r lies at least r cells and `inner` away: the distance to the nearest
    # side of the drone's own cell (less a hair for rounding; negative, so no help, outside the grid)
    inner = min(px - (D.x0 + cx * D.cell), D.x0 + (cx + 1) * D.cell - px,
                py - (D.y0 + cy * D.cell), D.y0 + (cy + 1) * D.cell - py) - 1e-9  # fmt: skip
    # squared distances, one sqrt at the end: sqrt and the subtraction keep order, so the least gap
    # comes out the same to the last bit, and a pair that touches is nearer than `touch_sq`
    best_sq = np.inf
    touch_sq = body_width * body_width * (1.0 + 1e-6)
    best = np.inf
    n_touch = 0 * n  # not 0: numba would compile its users once more for a literal
    ring = 0
    max_ring = min(max(D.nx, D.ny), int(math.ceil(SEARCH_RINGS * scene.obstacles.grid.cell / D.cell - 1e-9)))
    while ring <= max_ring:
        for iy in range(cy - ring, cy + ring + 1):
            if iy < 0 or iy >= D.ny:
                continue
            for ix in range(cx - ring, cx + ring + 1):
                if ix < 0 or ix >= D.nx:
                    continue
                if abs(ix - cx) != ring and abs(iy - cy) != ring:
                    continue
                c = iy * D.nx + ix
                for q in range(D.start[c], D.start[c + 1]):
                    j = D.items[q]
                    if j == i or not present[j]:
                        continue
                    ddx = pos[j, 0] - px
                    ddy = pos[j, 1] - py
                    d_sq = ddx * ddx + ddy * ddy
                    if d_sq < best_sq:
                        best_sq = d_sq
                    if d_sq < touch_sq and j > i and n_touch < SLOTS and math.sqrt(d_sq) - body_width < 0.0:
                        touching[n_touch] = j
                        n_touch += 1
        best = math.sqrt(best_sq) - body_width
        # stop once nothing unsearched can be nearer, nor touch (a body width away)
        if best < np.inf and max(best, 0.0) + body_width <= ring * D.cell + inner:
            break
        ring += 1
    memory.separation[i] = best
    # every drone not searched is at least the rings' reach away
    memory.apart[i] = min(best, max_ring * D.cell + inner - body_width)
    memory.apart_at[i, 0], memory.apart_at[i, 1] = px, py
    memory.drift_at[i] = memory.drift[0]
    _forget_absent(memory.drone_slots, i, touching, n_touch)
    fresh = SLOTS + 0 * n
    for q in range(n_touch):
        if not _remember(memory.drone_slots, i, touching[q]):
            new_contacts[i, fresh] = touching[q]
            fresh += 1


# the same, inlined into the one-thread check_contacts (as one loop it was 3 % faster on `paper`);
# the threads call it as a function (jit.inlined_copy says why)
_drone_contacts_inline = inlined_copy(drone_contacts)


@borrowing
def note_drift(position, present, memory):
    """Add the longest way a present drone moved since the last check to ``memory.drift``, and keep
    the positions for the next: whatever moved them (a step, or a caller), the bounds hold."""
    longest = 0.0
    for i in range(position.shape[0]):
        if present[i]:
            longest = max(longest, norm(position[i, 0] - memory.last_position[i, 0],
                                        position[i, 1] - memory.last_position[i, 1]))  # fmt: skip
        memory.last_position[i, 0], memory.last_position[i, 1] = position[i, 0], position[i, 1]
    memory.drift[0] += longest


@compiled_only
def count_contacts(step, present, active, memory, events):
    """Events for the new contacts in drone order (obstacles first, then drones, as one drone
    at a time would raise them); returns (min clearance, min separation, new obstacle
    contacts, new drone contacts)."""
    min_clear = np.inf
    min_sep = np.inf
    new_obstacle = 0
    new_drone = 0
    for i in range(present.shape[0]):
        if not present[i]:
            continue
        if active[i]:
            min_clear = min(min_clear, memory.clearance[i])
        min_sep = min(min_sep, memory.separation[i])
        for s in range(2 * SLOTS):
            other = memory.new_contacts[i, s]
            if other < 0:
                continue
            if s < SLOTS:
                raise_event(events, step, EV_OBSTACLE_COLLISION, i, other, memory.clearance[i])
                new_obstacle += 1
            else:
                raise_event(events, step, EV_DRONE_COLLISION, i, other, memory.separation[i])
                new_drone += 1
    return min_clear, min_sep, new_obstacle, new_drone


@borrowing
def crash_on_contact(step, swarm, memory, on_obstacle, on_drone, events):
    """The consequences of this step's new contacts (``memory.new_contacts``): with ``on_obstacle``
    a flying drone that touched an obstacle stops where it hit, with ``on_drone`` both drones of a
    pair that touched do; each has status ``CRASHED`` and an ``EV_CRASH`` event. Returns whether
    any crashed (the queue links then change)."""
    crashed = False
    status = swarm.status
    for i in range(status.shape[0]):
        for s in range(2 * SLOTS):
            other = memory.new_contacts[i, s]
            if other < 0:
                continue
            if s < SLOTS and on_obstacle and status[i] == ACTIVE:
                crash(step, swarm, i, other, memory.clearance[i], events)
                crashed = True
            elif s >= SLOTS and on_drone:
                for a, b in ((i, other), (other, i)):
                    if status[a] == ACTIVE:
                        crash(step, swarm, a, -2 - b, memory.separation[i], events)
                        crashed = True
    return crashed


@borrowing
def crash(step, swarm, i, into, gap, events):
    """Drone ``i`` stops for good where it hit ``into`` (an obstacle's index, or ``-2 -`` a drone's),
    its mode ``crashed`` at once: a run may end on this step, with no drone left flying."""
    stop_for_good(swarm, i, CRASHED)
    raise_event(events, step, EV_CRASH, i, into, gap)
    raise_event(events, step, EV_MODE, i, swarm.mode[i], CRASHED_MODE)
    swarm.mode[i] = CRASHED_MODE


@borrowing
def check_contacts(step, scene, active, body_width, memory, events, touching):
    """Count new contacts as events; return the step's (min obstacle clearance, min separation)
    and the counts of new obstacle and drone collisions (``touching``: scratch of ``SLOTS``;
    ``memory.visited``, kept from step to step, stamps the obstacles searched).

    Steps must be checked in increasing order (``step * n + i`` stamps ``visited``)."""
    note_drift(scene.position, scene.present, memory)
    for i in range(scene.position.shape[0]):
        _drone_contacts_inline(i, step, scene, active, body_width, memory, touching, memory.visited)
    return count_contacts(step, scene.present, active, memory, events)


@njit(cache=True)
def _contact_scratch(obstacles):
    """One thread's ``touching`` and ``visited`` for :func:`drone_contacts`."""
    return np.empty(SLOTS, np.int64), np.full(obstacles, -1, np.int64)


@njit(cache=True, inline="always")
def check_contacts_parallel(chunks, step, scene, active, body_width, memory, events):
    """:func:`check_contacts` with the drones split into ``chunks`` chunks on numba's threads
    (each with its own scratch); the events are raised after, in drone order, so the result
    is the same bit for bit."""
    note_drift(scene.position, scene.present, memory)
    o = scene.obstacles
    _contacts_threads(chunks, step, o.kind, o.circle, o.segments, o.seg_start, o.seg_end, o.bound, o.grid,
                      scene.drones, scene.position, scene.present, active, body_width, memory)  # fmt: skip
    return count_contacts(step, scene.present, active, memory, events)


# Fifteen parameters: numba's parallel loops take arrays, scalars and records of those, but not a
# record that holds a record (the scene's obstacles hold their grid), so the obstacles come in
# field by field and are made into records again inside the loop.
# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is
# called from stepping's borrowing phases, yet makes each thread's scratch
@njit(cache=True, parallel=True, _nrt=True)
def _contacts_threads(chunks, step, kind, circle, segments, seg_start, seg_end, bound, obstacle_grid, drones,
                      position, present, active, body_width, memory):  # fmt: skip
    n = position.shape[0]
    for c in prange(chunks):
        touching, thread_visited = _contact_scratch(kind.shape[0])
        obstacles = Obstacles(kind, circle, segments, seg_start, seg_end, bound, obstacle_grid)
        scene = Scene(obstacles, drones, position, present)
        chunk = (c * n // chunks, (c + 1) * n // chunks)
        contacts_chunk(chunk, step, scene, active, body_width, memory, touching, thread_visited)


@compiled_only
def contacts_chunk(chunk, step, scene, active, body_width, memory, touching, visited):
    """:func:`drone_contacts` for the drones ``chunk[0]`` .. ``chunk[1] - 1``, on one thread."""
    for i in range(chunk[0], chunk[1]):
        _drone_contacts_inline(i, step, scene, active, body_width, memory, touching, visited)


def contacts(split, step, scene, active, body_width, memory, events, touching):
    """:func:`check_contacts`, or :func:`check_contacts_parallel` when ``split`` is
    :class:`~swarmnav.core.records.Parallel` (``touching`` and ``memory.visited`` are then unused)."""
    if isinstance(split, Parallel):
        return check_contacts_parallel(split.chunks, step, scene, active, body_width, memory, events)
    return check_contacts(step, scene, active, body_width, memory, events, touching)


@overload(contacts, inline="always")
def _contacts_compiled(split, step, scene, active, body_width, memory, events, touching):
    if split.instance_class is Parallel:

        def impl(split, step, scene, active, body_width, memory, events, touching):
            return check_contacts_parallel(split.chunks, step, scene, active, body_width, memory, events)

    else:

        def impl(split, step, scene, active, body_width, memory, events, touching):
            return check_contacts(step, scene, active, body_width, memory, events, touching)

    return impl
