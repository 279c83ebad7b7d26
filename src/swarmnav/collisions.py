"""Contacts and clearances: bodies (discs of diameter ``width``) against obstacles and each other.

A contact is counted once when it begins: each drone remembers up to :data:`SLOTS` obstacles and
drones it currently touches, and a new event is raised only for a pair not touching the step
before. The smallest clearance (body edge to obstacle, body edge to body edge) is tracked every
step with an exact nearest search that widens ring by ring over the uniform grids, up to
:data:`SEARCH_RINGS` obstacle cells (twice the sensor range) away.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.geometry import Parallel, borrowing, cell_of, signed_distance

SLOTS = 4

# The nearest search widens this many obstacle grid cells (a cell is the sensor range; the drone
# grid's rings that cover as much): larger gaps may go unseen and leave the minimum untouched
# (null if nothing ever came that close).
SEARCH_RINGS = 2

# event kinds raised here (the engine owns the full list)
EV_OBSTACLE_COLLISION = 2
EV_DRONE_COLLISION = 3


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
def nearest_obstacle(
    px,
    py,
    O,
    touch,
    touching,
    visited,
    stamp,
):
    """Signed distance from the point to the nearest obstacle (inf if there is none), and the
    ids of obstacles closer than ``touch`` written into ``touching``; returns (distance, count).

    An obstacle lies in every cell its bounding box covers: ``visited[k] = stamp`` marks one
    measured already in this search (``stamp`` must differ from every earlier search's)."""
    kind, circle, segments, seg_start, seg_end, bound, ox0, oy0, ocell, onx, ony, ostart, oitems = O
    best = np.inf
    count = 0 * touching.shape[0]  # not 0: numba would compile its users once more for a literal
    if kind.shape[0] == 0:
        return best, count
    cx, cy = cell_of(px, py, ox0, oy0, ocell, onx, ony)
    ring = 0
    max_ring = min(max(onx, ony), SEARCH_RINGS)
    while ring <= max_ring:
        for iy in range(cy - ring, cy + ring + 1):
            if iy < 0 or iy >= ony:
                continue
            for ix in range(cx - ring, cx + ring + 1):
                if ix < 0 or ix >= onx:
                    continue
                if abs(ix - cx) != ring and abs(iy - cy) != ring:
                    continue
                c = iy * onx + ix
                for q in range(ostart[c], ostart[c + 1]):
                    k = oitems[q]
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
                    d = signed_distance(px, py, k, kind, circle, segments, seg_start, seg_end, inside)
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
        if best < np.inf and best <= ring * ocell:
            break
        ring += 1
    return best, count


@borrowing
def drone_contacts(
    i,
    step,
    pos,
    present,
    active,
    body_width,
    O,
    D,
    obstacle_slots,
    drone_slots,
    clearance_out,
    separation_out,
    touching,
    visited,
    new_contacts,
):
    """Drone ``i``'s share of :func:`check_contacts`, which touches only its own rows: its
    clearance and separation, its contact memory, and in ``new_contacts[i]`` the obstacles
    (first ``SLOTS``) and drones (last ``SLOTS``) it touches since this step (-1: none)."""
    dx0, dy0, dcell, dnx, dny, dstart, ditems = D
    n = pos.shape[0]
    clearance_out[i] = np.inf
    separation_out[i] = np.inf
    for s in range(2 * SLOTS):
        new_contacts[i, s] = -1
    if not present[i]:
        return
    px = pos[i, 0]
    py = pos[i, 1]
    if active[i]:
        d, count = nearest_obstacle(px, py, O, body_width / 2.0, touching, visited, step * n + i)
        clearance_out[i] = d - body_width / 2.0
        _forget_absent(obstacle_slots, i, touching, count)
        fresh = 0 * n  # not 0: numba would compile its users once more for a literal
        for q in range(count):
            if not _remember(obstacle_slots, i, touching[q]):
                new_contacts[i, fresh] = touching[q]
                fresh += 1
    # nearest other drone: ring search over the drone grid, whose cell is its own
    # (world.drone_grid), as far as over the obstacles' grid
    cx, cy = cell_of(px, py, dx0, dy0, dcell, dnx, dny)
    best = np.inf
    n_touch = 0 * n  # not 0: numba would compile its users once more for a literal
    ring = 0
    max_ring = min(max(dnx, dny), int(math.ceil(SEARCH_RINGS * O[8] / dcell - 1e-9)))
    while ring <= max_ring:
        for iy in range(cy - ring, cy + ring + 1):
            if iy < 0 or iy >= dny:
                continue
            for ix in range(cx - ring, cx + ring + 1):
                if ix < 0 or ix >= dnx:
                    continue
                if abs(ix - cx) != ring and abs(iy - cy) != ring:
                    continue
                c = iy * dnx + ix
                for q in range(dstart[c], dstart[c + 1]):
                    j = ditems[q]
                    if j == i or not present[j]:
                        continue
                    ddx = pos[j, 0] - px
                    ddy = pos[j, 1] - py
                    gap = math.sqrt(ddx * ddx + ddy * ddy) - body_width
                    if gap < best:
                        best = gap
                    if gap < 0.0 and j > i and n_touch < SLOTS:
                        touching[n_touch] = j
                        n_touch += 1
        if best < np.inf and best + body_width <= ring * dcell:
            break
        ring += 1
    separation_out[i] = best
    _forget_absent(drone_slots, i, touching, n_touch)
    fresh = SLOTS + 0 * n
    for q in range(n_touch):
        if not _remember(drone_slots, i, touching[q]):
            new_contacts[i, fresh] = touching[q]
            fresh += 1


# the same, inlined into the one-thread check_contacts (as one loop it was 3 % faster on `paper`);
# the threads call it as a function: inlined into a parallel loop it would count references
_drone_contacts_inline = njit(cache=True, _nrt=False, no_cfunc_wrapper=True, inline="always")(
    getattr(drone_contacts, "py_func", drone_contacts)  # a plain function under NUMBA_DISABLE_JIT
)


@borrowing
def count_contacts(step, present, active, clearance_out, separation_out, new_contacts, E):
    """Events for the new contacts in drone order (obstacles first, then drones, as one drone
    at a time would raise them); returns (min clearance, min separation, new obstacle
    contacts, new drone contacts)."""
    ev_step, ev_kind, ev_drone, ev_other, ev_value, ev_count = E
    min_clear = np.inf
    min_sep = np.inf
    new_obstacle = 0
    new_drone = 0
    for i in range(present.shape[0]):
        if not present[i]:
            continue
        if active[i]:
            min_clear = min(min_clear, clearance_out[i])
        min_sep = min(min_sep, separation_out[i])
        for s in range(2 * SLOTS):
            if new_contacts[i, s] < 0:
                continue
            e = ev_count[0]
            if e < ev_step.shape[0]:
                ev_step[e] = step
                ev_kind[e] = EV_OBSTACLE_COLLISION if s < SLOTS else EV_DRONE_COLLISION
                ev_drone[e] = i
                ev_other[e] = new_contacts[i, s]
                ev_value[e] = clearance_out[i] if s < SLOTS else separation_out[i]
            ev_count[0] = e + 1
            if s < SLOTS:
                new_obstacle += 1
            else:
                new_drone += 1
    return min_clear, min_sep, new_obstacle, new_drone


@borrowing
def check_contacts(
    step,
    pos,
    present,
    active,
    body_width,
    O,
    D,
    obstacle_slots,
    drone_slots,
    clearance_out,
    separation_out,
    E,
    touching,
    visited,
    new_contacts,
):
    """Count new contacts as events; return the step's (min obstacle clearance, min separation)
    and the counts of new obstacle and drone collisions (``touching``: scratch of ``SLOTS``;
    ``visited``: one integer per obstacle, -1 in a fresh one, kept from step to step;
    ``new_contacts``: scratch of (drones, 2 SLOTS)).

    Steps must be checked in increasing order (``step * n + i`` stamps ``visited``)."""
    for i in range(pos.shape[0]):
        _drone_contacts_inline(i, step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots,
                               clearance_out, separation_out, touching, visited, new_contacts)  # fmt: skip
    return count_contacts(step, present, active, clearance_out, separation_out, new_contacts, E)


@njit(cache=True)
def _contact_scratch(obstacles):
    """One thread's ``touching`` and ``visited`` for :func:`drone_contacts`."""
    return np.empty(SLOTS, np.int64), np.full(obstacles, -1, np.int64)


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is
# called from stepping's borrowing phases, yet makes each thread's scratch
@njit(cache=True, parallel=True, _nrt=True)
def check_contacts_parallel(
    chunks,
    step,
    pos,
    present,
    active,
    body_width,
    O,
    D,
    obstacle_slots,
    drone_slots,
    clearance_out,
    separation_out,
    E,
    new_contacts,
):
    """:func:`check_contacts` with the drones split into ``chunks`` chunks on numba's threads
    (each with its own scratch); the events are raised after, in drone order, so the result
    is the same bit for bit."""
    n = pos.shape[0]
    # numba's parallel loops cannot take tuples of arrays in: unpacked here, tupled again inside
    kind, circle, segments, seg_start, seg_end, bound, ox0, oy0, ocell, onx, ony, ostart, oitems = O
    dx0, dy0, dcell, dnx, dny, dstart, ditems = D
    for c in prange(chunks):
        touching, visited = _contact_scratch(kind.shape[0])
        for i in range(c * n // chunks, (c + 1) * n // chunks):
            drone_contacts(i, step, pos, present, active, body_width,
                           (kind, circle, segments, seg_start, seg_end, bound, ox0, oy0, ocell, onx, ony, ostart,
                            oitems), (dx0, dy0, dcell, dnx, dny, dstart, ditems), obstacle_slots, drone_slots,
                           clearance_out, separation_out, touching, visited, new_contacts)  # fmt: skip
    return count_contacts(step, present, active, clearance_out, separation_out, new_contacts, E)


def contacts(split, step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots, clearance_out,
             separation_out, E, touching, visited, new_contacts):  # fmt: skip
    """:func:`check_contacts`, or :func:`check_contacts_parallel` when ``split`` is
    :class:`~swarmnav.geometry.Parallel` (``touching`` and ``visited`` are then unused)."""
    if isinstance(split, Parallel):
        return check_contacts_parallel(split.chunks, step, pos, present, active, body_width, O, D, obstacle_slots,
                                       drone_slots, clearance_out, separation_out, E, new_contacts)  # fmt: skip
    return check_contacts(step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots, clearance_out,
                          separation_out, E, touching, visited, new_contacts)  # fmt: skip


@overload(contacts, inline="always")
def _contacts_compiled(split, step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots,
                       clearance_out, separation_out, E, touching, visited, new_contacts):  # fmt: skip
    if split.instance_class is Parallel:

        def impl(split, step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots, clearance_out,
                 separation_out, E, touching, visited, new_contacts):  # fmt: skip
            return check_contacts_parallel(split.chunks, step, pos, present, active, body_width, O, D,
                                           obstacle_slots, drone_slots, clearance_out, separation_out, E,
                                           new_contacts)  # fmt: skip

    else:

        def impl(split, step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots, clearance_out,
                 separation_out, E, touching, visited, new_contacts):  # fmt: skip
            return check_contacts(step, pos, present, active, body_width, O, D, obstacle_slots, drone_slots,
                                  clearance_out, separation_out, E, touching, visited, new_contacts)  # fmt: skip

    return impl
