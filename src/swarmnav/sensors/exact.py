"""The exact obstacle model (``sensors.obstacle.model: exact``): each drone is told the obstacles
within its range as they are, nearest first, where the range beams (:mod:`.range`) only sample
them. It is the perception RVO2's agents have (the polygon edges within reach, each with its
polygon's neighbouring vertices) and that most ORCA and CBF papers assume.

- ``edges``: every polygon edge whose nearest point lies within ``range`` of the drone's centre,
  with the vertex before it and the one after it, so that a controller knows the corners'
  convexity as RVO2 does (``Sensed.edges`` gives the layout);
- ``discs``: every circle whose rim lies within ``range``, centre and radius.

Coordinates are relative to the drone, as the neighbour channel's are. All around the drone, with no
field of view; no noise or dropout (scenarios/model.py refuses both). A drone whose sensor is down
(a ``sensor_dropout`` fault) is told nothing. When more lie within range than a drone has room for
(``max_edges``, ``max_discs``), the nearest are kept.
"""

from __future__ import annotations

import math

from swarmnav.core.geometry import CIRCLE, cell_span, point_segment_distance
from swarmnav.core.jit import borrowing, borrowing_inline


@borrowing_inline
def _edge_distance(row):
    return point_segment_distance(0.0, 0.0, row[0], row[1], row[2], row[3])


@borrowing_inline
def _disc_distance(row):
    return math.sqrt(row[0] * row[0] + row[1] * row[1]) - row[2]


@borrowing
def sense_exact(i, stamp, scene, sensor_range, seen, sensed):
    """Drone ``i``'s edges and discs within ``sensor_range`` into row ``i`` of ``sensed``.

    ``seen[k] == stamp`` marks an obstacle already visited (one may sit in several cells of the
    grid), as in :func:`~swarmnav.sensors.range.cast_beams`.
    """
    obstacles = scene.obstacles
    px, py = scene.position[i, 0], scene.position[i, 1]
    kind, circle, segments, bound = obstacles.kind, obstacles.circle, obstacles.segments, obstacles.bound
    grid = obstacles.grid
    edges, discs = sensed.edges, sensed.discs
    edge_room, disc_room = edges.shape[1], discs.shape[1]
    n_edges = 0
    n_discs = 0
    ix0, ix1, iy0, iy1 = cell_span(px, py, sensor_range, grid)
    if kind.shape[0] == 0:
        iy1 = iy0 - 1  # no obstacles: the grid only holds drones
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            c = iy * grid.nx + ix
            for q in range(grid.start[c], grid.start[c + 1]):
                k = grid.items[q]
                if seen[k] == stamp:
                    continue
                seen[k] = stamp
                # the enclosing circle wholly beyond the range: nothing of it is
                if math.sqrt((bound[k, 0] - px) ** 2 + (bound[k, 1] - py) ** 2) - bound[k, 2] > sensor_range:
                    continue
                if kind[k] == CIRCLE:
                    d = math.sqrt((circle[k, 0] - px) ** 2 + (circle[k, 1] - py) ** 2) - circle[k, 2]
                    if d > sensor_range:
                        continue
                    slot = _insertion_slot(discs, i, n_discs, d, disc_room, False)
                    if slot < 0:
                        continue
                    discs[i, slot, 0] = circle[k, 0] - px
                    discs[i, slot, 1] = circle[k, 1] - py
                    discs[i, slot, 2] = circle[k, 2]
                    n_discs = min(n_discs + 1, disc_room)
                    continue
                first, last = obstacles.seg_start[k], obstacles.seg_end[k]
                for s in range(first, last):
                    d = point_segment_distance(px, py, segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3])
                    if d > sensor_range:
                        continue
                    slot = _insertion_slot(edges, i, n_edges, d, edge_room, True)
                    if slot < 0:
                        continue
                    before = s - 1 if s > first else last - 1  # a polygon's edges run round it in order
                    after = s + 1 if s + 1 < last else first
                    row = edges[i, slot]
                    row[0], row[1] = segments[s, 0] - px, segments[s, 1] - py
                    row[2], row[3] = segments[s, 2] - px, segments[s, 3] - py
                    row[4], row[5] = segments[before, 0] - px, segments[before, 1] - py
                    row[6], row[7] = segments[after, 2] - px, segments[after, 3] - py
                    n_edges = min(n_edges + 1, edge_room)
    sensed.edge_count[i] = n_edges
    sensed.disc_count[i] = n_discs


@borrowing_inline
def _insertion_slot(rows, i, count, d, room, is_edge):
    """Where a part at distance ``d`` goes among drone ``i``'s ``count`` parts, nearest first
    (ties: the one found first stays first), shifting the farther ones back; -1 when the rows
    are full of nearer ones."""
    slot = count
    while slot > 0:
        previous = _edge_distance(rows[i, slot - 1]) if is_edge else _disc_distance(rows[i, slot - 1])
        if previous <= d:
            break
        slot -= 1
    if slot >= room:
        return -1
    top = min(count, room - 1)  # a full row list drops its farthest
    for j in range(top, slot, -1):
        for f in range(rows.shape[2]):
            rows[i, j, f] = rows[i, j - 1, f]
    return slot
