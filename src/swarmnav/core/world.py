"""The world of a run: arena, obstacles as kernel-ready arrays with their grid, the random
obstacle field, spawn positions, destinations and the queue structure of the squads.

Building a world is the only place randomness enters a scenario's geometry; it is drawn from
``numpy.random.default_rng`` streams keyed by the seed, so the same scenario and seed give the
same world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from swarmnav.core.assignment import assign_places
from swarmnav.core.geometry import CIRCLE, POLYGON, bin_boxes, signed_distance
from swarmnav.core.records import Grid, Obstacles
from swarmnav.core.shapes import column_places, followed_in, places
from swarmnav.scenarios.model import Obstacle, Scenario


class WorldError(ValueError):
    """The scenario is valid but its random parts cannot be realised (too crowded)."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


def obstacle_shape(obstacle: Obstacle) -> BaseGeometry:
    """The obstacle as a shapely geometry (circles approximated with 64 sides)."""
    if obstacle.circle is not None:
        return ShapelyPoint(obstacle.circle.center).buffer(obstacle.circle.radius, quad_segs=16)
    if obstacle.rectangle is not None:
        return Polygon(rectangle_corners(obstacle.rectangle.center, obstacle.rectangle.size, obstacle.rectangle.angle))
    return Polygon(obstacle.polygon)


def rectangle_corners(center, size, angle_deg: float) -> list[tuple[float, float]]:
    cx, cy = center
    hw, hh = size[0] / 2.0, size[1] / 2.0
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))]


def build_obstacles(
    circles: list[tuple[float, float, float]],
    polygons: list[list[tuple[float, float]]],
    bounds: tuple[float, float, float, float],
    cell: float,
) -> Obstacles:
    """Pack circles and polygons into an :class:`~swarmnav.core.records.Obstacles` record with its grid
    of cell ``cell`` over ``bounds`` (xmin, ymin, xmax, ymax); obstacle ids follow the caller's
    order of ``circles``, then ``polygons``."""
    m = len(circles) + len(polygons)
    kind = np.empty(m, np.int64)
    circle = np.zeros((m, 3))
    seg_start = np.zeros(m, np.int64)
    seg_end = np.zeros(m, np.int64)
    boxes = np.zeros((m, 4))
    bound = np.zeros((m, 3))
    segs: list[tuple[float, float, float, float]] = []
    for k, (cx, cy, r) in enumerate(circles):
        kind[k] = CIRCLE
        circle[k] = (cx, cy, r)
        boxes[k] = (cx - r, cy - r, cx + r, cy + r)
        bound[k] = (cx, cy, r)
    for j, vertices in enumerate(polygons):
        k = len(circles) + j
        kind[k] = POLYGON
        seg_start[k] = len(segs)
        for a, b in zip(vertices, vertices[1:] + vertices[:1], strict=True):
            segs.append((a[0], a[1], b[0], b[1]))
        seg_end[k] = len(segs)
        xs = [v[0] for v in vertices]
        ys = [v[1] for v in vertices]
        boxes[k] = (min(xs), min(ys), max(xs), max(ys))
        bx, by = (min(xs) + max(xs)) / 2.0, (min(ys) + max(ys)) / 2.0
        bound[k] = (bx, by, max(math.hypot(x - bx, y - by) for x, y in vertices))
    x0, y0, x1, y1 = bounds
    nx = max(1, int(math.ceil((x1 - x0) / cell)))
    ny = max(1, int(math.ceil((y1 - y0) / cell)))
    start, items = bin_boxes(boxes, x0, y0, cell, nx, ny)
    segments = np.array(segs, dtype=np.float64).reshape(-1, 4)
    grid = Grid(float(x0), float(y0), float(cell), nx, ny, start, items)
    return Obstacles(kind, circle, segments, seg_start, seg_end, bound, grid)


# The drones' grid has about this many cells per drone at most (see drone_grid)
DRONE_CELLS_PER_DRONE = 8


def drone_grid(obstacles: Obstacles, drones: int, cells_per_drone: float = DRONE_CELLS_PER_DRONE) -> Grid:
    """The drones' own uniform grid over the obstacle grid's area, which ``bin_points`` refills
    with the drones every step.

    Its cell is the obstacle grid's (the sensor range), doubled until the grid has at most
    ``cells_per_drone`` cells per drone: every search over it is exact whatever the cell, and
    coarser cells spare a small swarm the refilling of hundreds of empty cells every step
    (``paper``'s five drones share 20 cells instead of 300: +8 % steps/s). Finer cells than the
    sensor range did not pay: a 10,000-drone fleet ran as fast with cells of half the range
    (its drones have about 15 others within range; they are binned twice a step either way).

    Args:
        obstacles: the world's obstacles, whose grid's origin, cell and extent are taken.
        drones: how many drones the grid holds.
        cells_per_drone: the most cells per drone.
    """
    grid = obstacles.grid
    width = grid.nx * grid.cell
    height = grid.ny * grid.cell
    most = max(1.0, cells_per_drone * drones)
    cell = grid.cell

    def shape(c: float) -> tuple[int, int]:
        return max(1, int(math.ceil(width / c))), max(1, int(math.ceil(height / c)))

    gx, gy = shape(cell)
    while gx * gy > most and (gx, gy) != (1, 1):
        cell *= 2.0
        gx, gy = shape(cell)
    return Grid(grid.x0, grid.y0, cell, gx, gy, np.zeros(gx * gy + 1, np.int64), np.zeros(max(drones, 1), np.int64))


@dataclass(frozen=True)
class World:
    """Everything static about a run, resolved from a scenario and a seed."""

    width: float
    height: float
    obstacles: Obstacles
    field_circles: list[tuple[float, float, float]]  # the random obstacle_field, for plots
    spawn: np.ndarray  # (N, 2)
    destination: np.ndarray  # (N, 2): each drone's squad destination
    squad: np.ndarray  # (N,) int64
    designated_leader: np.ndarray  # (N,) int64 index of the drone it follows in its squad, -1 for a squad head
    places: np.ndarray  # (N, 2) its place in its squad's shape, (forward, left) from the squad's head, m
    column: np.ndarray  # (N, 2) its place in the column the shape folds into


def grid_bounds(scn: Scenario, margin: float) -> tuple[float, float, float, float]:
    """Bounds of the world grids: the arena plus a margin for drones that stray outside."""
    return (-margin, -margin, scn.arena.width + margin, scn.arena.height + margin)


def build_world(scn: Scenario, seed: int) -> World:
    """Resolve the random parts of ``scn`` (spawn, destinations, obstacle field) for ``seed``.

    Raises:
        WorldError: when a random part cannot be placed (a too crowded spawn or field).
    """
    explicit_circles: list[tuple[float, float, float]] = []
    polygons: list[list[tuple[float, float]]] = []
    for obstacle in scn.obstacles:
        if obstacle.circle is not None:
            explicit_circles.append((*obstacle.circle.center, obstacle.circle.radius))
        elif obstacle.rectangle is not None:
            r = obstacle.rectangle
            polygons.append(rectangle_corners(r.center, r.size, r.angle))
        else:
            polygons.append(_counter_clockwise([tuple(p) for p in obstacle.polygon]))
    cell = max(scn.sensors.obstacle.range, 4.0 * scn.swarm.drone.width)
    bounds = grid_bounds(scn, cell)
    explicit = build_obstacles(explicit_circles, polygons, bounds, cell)

    n = scn.swarm.count
    body_clearance = scn.swarm.drone.width / 2.0 + scn.safety.safe_distance
    if scn.swarm.positions is not None:
        spawn = np.array(scn.swarm.positions, dtype=np.float64)
    else:
        spawn = _draw_spawn(scn, seed, explicit, body_clearance)
        if scn.squad_count > 1:
            # several squads: number the drones along a Hilbert curve so that each squad (a run of
            # consecutive ids) starts together instead of scattered over the whole spawn region.
            # A Z-order curve jumps across the region at its quadrants' seams: on the 10,000-drone
            # fleet (seeds 1-3) 150-155 squads began with a drone beyond the leader link's 150 m
            # of the one it follows, and it never found its squad; along the Hilbert curve 0-1
            spawn = spawn[np.argsort(_hilbert_order(spawn), kind="stable")]

    squad = np.arange(n, dtype=np.int64) // scn.squad_size
    designated, shape_places, column = squad_shapes(scn)
    if scn.destination is not None:
        destination = np.tile(np.array(scn.destination, dtype=np.float64), (n, 1))
    elif scn.destinations.points is not None:
        destination = np.array(scn.destinations.points, dtype=np.float64)[squad]
    else:
        per_squad = _draw_destinations(scn, seed, explicit)
        destination = per_squad[squad]
    if scn.swarm.positions is None and scn.swarm.spawn.assignment == "places":
        spawn = _squads_in_place(spawn, destination, shape_places, designated, scn.squad_size)

    field: list[tuple[float, float, float]] = []
    if scn.obstacle_field is not None and scn.obstacle_field.count > 0:
        field = _draw_field(scn, seed, spawn, np.unique(destination, axis=0), body_clearance)
    if field and scn.obstacle_field.sides is not None:
        sides = scn.obstacle_field.sides
        obstacles = build_obstacles(explicit_circles, polygons + [circumscribed(c, sides) for c in field], bounds, cell)
    elif field:
        obstacles = build_obstacles(explicit_circles + field, polygons, bounds, cell)
    else:
        obstacles = explicit
    return World(scn.arena.width, scn.arena.height, obstacles, field, spawn, destination, squad, designated,
                 shape_places, column)  # fmt: skip


def squad_shapes(scn: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every drone's designated leader (its index, -1 for a squad's head), its place in its
    squad's shape and its place in the column (core/shapes.py); a last squad that is not full
    takes the shape of its own size."""
    f = scn.formation
    n, size = scn.swarm.count, scn.squad_size
    designated = np.full(n, -1, np.int64)
    shape_places = np.zeros((n, 2))
    column = np.zeros((n, 2))
    for first in range(0, n, size):
        m = min(size, n - first)
        p = places(f.shape, m, f.spacing, angle=f.angle, side=f.side, columns=f.columns, rows=f.rows,
                   offsets=f.offsets)  # fmt: skip
        ahead = followed_in(p, f.topology_used)
        designated[first : first + m] = np.where(ahead >= 0, ahead + first, -1)
        shape_places[first : first + m] = p
        column[first : first + m] = column_places(m, f.spacing)
    return designated, shape_places, column


def _squads_in_place(spawn: np.ndarray, destination: np.ndarray, shape_places: np.ndarray,
                     designated: np.ndarray, size: int) -> np.ndarray:  # fmt: skip
    """Each squad's drones reordered to take their shape's places (core/assignment.py), the shape
    facing from the squad's spawn centre towards its destination."""
    out = spawn.copy()
    for first in range(0, len(spawn), size):
        squad = slice(first, min(first + size, len(spawn)))
        heading = destination[first] - spawn[squad].mean(axis=0)
        heading = heading / max(float(np.hypot(*heading)), 1e-9)
        ahead = np.where(designated[squad] >= 0, designated[squad] - first, -1)
        out[squad] = assign_places(spawn[squad], heading, shape_places[squad], ahead)
    return out


def _hilbert_order(points: np.ndarray) -> np.ndarray:
    """Distances of points along a Hilbert curve over their bounding box (16 bits a coordinate):
    consecutive cells of the curve are neighbours, so points near in the order are near in space."""
    low = points.min(axis=0)
    span = np.maximum(points.max(axis=0) - low, 1e-9)
    q = np.minimum(((points - low) / span * 65535).astype(np.int64), 65535)
    x, y = q[:, 0], q[:, 1]
    side = 1 << 16
    d = np.zeros(points.shape[0], np.int64)
    s = side // 2
    while s > 0:
        rx = ((x & s) > 0).astype(np.int64)
        ry = ((y & s) > 0).astype(np.int64)
        d += s * s * ((3 * rx) ^ ry)
        # the quadrant's own curve, rotated (and flipped in the lower right) to run on from the last
        flip = (ry == 0) & (rx == 1)
        x, y = np.where(flip, side - 1 - x, x), np.where(flip, side - 1 - y, y)
        x, y = np.where(ry == 0, y, x), np.where(ry == 0, x, y)
        s //= 2
    return d


def circumscribed(circle: tuple[float, float, float], sides: int) -> list[tuple[float, float]]:
    """The regular polygon of ``sides`` sides around ``circle`` (its edges touch it), counter-clockwise:
    how benchmarks/run.py hands RVO2 a circle."""
    cx, cy, r = circle
    reach = r / math.cos(math.pi / sides)
    return [(cx + reach * math.cos(2.0 * math.pi * k / sides), cy + reach * math.sin(2.0 * math.pi * k / sides))
            for k in range(sides)]  # fmt: skip


def _counter_clockwise(vertices: list[tuple[float, float]]) -> list[tuple[float, float]]:
    return vertices if Polygon(vertices).exterior.is_ccw else vertices[::-1]


def _region_arrays(region) -> tuple[np.ndarray, np.ndarray]:
    (x0, y0), (x1, y1) = region
    return np.array([x0, y0]), np.array([x1, y1])


def _draw_spawn(scn: Scenario, seed: int, explicit: Obstacles, clearance: float) -> np.ndarray:
    low, high = _region_arrays(scn.spawn_region())
    rng = np.random.default_rng([seed, 1])
    n = scn.swarm.count
    tries = max(64, 40 * n)
    candidates = rng.uniform(low, high, size=(tries, 2))
    keep = _far_from_obstacles(candidates, clearance, explicit)
    spawn = _dart_throw(candidates[keep], n, scn.swarm.spawn.min_separation)
    if spawn.shape[0] < n:
        raise WorldError(
            "swarm.spawn",
            f"could place only {spawn.shape[0]} of {n} drones in the region at "
            f"min_separation {scn.swarm.spawn.min_separation:g} clear of obstacles; "
            "enlarge swarm.spawn.region or lower swarm.count",
        )
    return spawn


def _draw_destinations(scn: Scenario, seed: int, explicit: Obstacles) -> np.ndarray:
    low, high = _region_arrays(scn.destination_region())
    rng = np.random.default_rng([seed, 2])
    squads = scn.squad_count
    candidates = rng.uniform(low, high, size=(max(64, 40 * squads), 2))
    keep = _far_from_obstacles(candidates, scn.arrival_radius, explicit)
    # Destinations of different squads are kept apart so that squads do not pile up on one spot.
    spread = min(scn.arrival_radius * 2.0, 4.0 * scn.formation.spacing)
    chosen = _dart_throw(candidates[keep], squads, spread)
    if chosen.shape[0] < squads:
        chosen = _dart_throw(candidates[keep], squads, 0.0)
    if chosen.shape[0] < squads:
        raise WorldError("destinations.region", "no room clear of obstacles for the squads' destinations")
    return chosen


def _draw_field(scn: Scenario, seed: int, spawn: np.ndarray, destinations: np.ndarray, body_clearance: float):
    field = scn.obstacle_field
    assert field is not None
    rng = np.random.default_rng([field.seed if field.seed is not None else seed, 3])
    if field.region is not None:
        low, high = _region_arrays(field.region)
    else:
        low, high = np.array([0.0, 0.0]), np.array([scn.arena.width, scn.arena.height])
    tries = max(256, 30 * field.count)
    radii = rng.uniform(field.radius[0], field.radius[1], size=tries)
    centres = rng.uniform(low + radii[:, None], np.maximum(low + radii[:, None], high - radii[:, None]))
    keep_points = np.concatenate([spawn, destinations])
    ok = _clear_of_points(centres, radii + max(field.clearance, body_clearance), keep_points)
    chosen = np.flatnonzero(ok)[: field.count]
    if chosen.size < field.count:
        raise WorldError(
            "obstacle_field.count",
            f"could place only {chosen.size} of {field.count} circles at clearance "
            f"{field.clearance:g} from the spawns and destinations",
        )
    return [(float(centres[k, 0]), float(centres[k, 1]), float(radii[k])) for k in chosen]


def _far_from_obstacles(points: np.ndarray, clearance: float, obstacles: Obstacles) -> np.ndarray:
    if obstacles.count == 0:
        return np.ones(points.shape[0], dtype=bool)
    return _clear_of_obstacles(points, clearance, obstacles)


@njit(cache=True)
def _clear_of_obstacles(points, clearance, obstacles):
    ok = np.ones(points.shape[0], dtype=np.bool_)
    for i in range(points.shape[0]):
        for k in range(obstacles.kind.shape[0]):
            # np.bool_: the type the engine's contact checks pass (a literal or the default would
            # compile signed_distance once more)
            x, y = points[i, 0], points[i, 1]
            d = signed_distance(x, y, k, obstacles, np.bool_(True))
            if d < clearance:
                ok[i] = False
                break
    return ok


@njit(cache=True)
def _dart_throw(candidates, n, separation):
    """Accept candidates in order while they keep ``separation`` from those accepted, until n.

    A hash grid keeps this linear in the number of candidates."""
    out = np.empty((n, 2))
    if n == 0 or candidates.shape[0] == 0:
        return out[:0]
    cell = max(separation, 1e-9)
    # the bounding box by a loop: numpy's min/max would be compiled as functions of their own
    xmin = xmax = candidates[0, 0]
    ymin = ymax = candidates[0, 1]
    for c in range(1, candidates.shape[0]):
        xmin = min(xmin, candidates[c, 0])
        xmax = max(xmax, candidates[c, 0])
        ymin = min(ymin, candidates[c, 1])
        ymax = max(ymax, candidates[c, 1])
    nx = int((xmax - xmin) / cell) + 1
    ny = int((ymax - ymin) / cell) + 1
    if nx * ny > 4 * candidates.shape[0] + 16:
        # separation tiny compared with the region: fall back to a coarser grid
        cell = max(cell, math.sqrt((xmax - xmin + 1) * (ymax - ymin + 1) / candidates.shape[0]))
        nx = int((xmax - xmin) / cell) + 1
        ny = int((ymax - ymin) / cell) + 1
    head = -np.ones(nx * ny, np.int64)
    nxt = -np.ones(n, np.int64)
    count = 0
    sep2 = separation * separation
    for c in range(candidates.shape[0]):
        x = candidates[c, 0]
        y = candidates[c, 1]
        ix = int((x - xmin) / cell)
        iy = int((y - ymin) / cell)
        ok = True
        for jy in range(max(0, iy - 1), min(ny, iy + 2)):
            for jx in range(max(0, ix - 1), min(nx, ix + 2)):
                j = head[jy * nx + jx]
                while j >= 0:
                    ddx = out[j, 0] - x
                    ddy = out[j, 1] - y
                    if ddx * ddx + ddy * ddy < sep2:
                        ok = False
                    j = nxt[j]
        if ok:
            out[count, 0] = x
            out[count, 1] = y
            nxt[count] = head[iy * nx + ix]
            head[iy * nx + ix] = count
            count += 1
            if count == n:
                break
    return out[:count]


@njit(cache=True)
def _clear_of_points(queries, reach, points):
    """For each query, whether every point lies farther than ``reach[q]`` from it (grid-hashed,
    so linear in queries + points)."""
    nq = queries.shape[0]
    ok = np.ones(nq, dtype=np.bool_)
    if points.shape[0] == 0 or nq == 0:
        return ok
    cell = max(reach.max(), 1e-6)
    xmin = min(points[:, 0].min(), queries[:, 0].min())
    ymin = min(points[:, 1].min(), queries[:, 1].min())
    nx = int((max(points[:, 0].max(), queries[:, 0].max()) - xmin) / cell) + 1
    ny = int((max(points[:, 1].max(), queries[:, 1].max()) - ymin) / cell) + 1
    head = -np.ones(nx * ny, np.int64)
    nxt = -np.ones(points.shape[0], np.int64)
    for j in range(points.shape[0]):
        c = int((points[j, 1] - ymin) / cell) * nx + int((points[j, 0] - xmin) / cell)
        nxt[j] = head[c]
        head[c] = j
    for q in range(nq):
        x = queries[q, 0]
        y = queries[q, 1]
        ix = int((x - xmin) / cell)
        iy = int((y - ymin) / cell)
        r2 = reach[q] * reach[q]
        for jy in range(max(0, iy - 1), min(ny, iy + 2)):
            for jx in range(max(0, ix - 1), min(nx, ix + 2)):
                j = head[jy * nx + jx]
                while j >= 0 and ok[q]:
                    ddx = points[j, 0] - x
                    ddy = points[j, 1] - y
                    if ddx * ddx + ddy * ddy <= r2:
                        ok[q] = False
                    j = nxt[j]
    return ok
