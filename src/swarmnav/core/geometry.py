"""Geometry kernels: rays against circles and segments, distances, point in polygon, and the
uniform grids the engine uses for obstacle and neighbour queries.

Everything here is a numba ``njit`` function at module level over plain floats and numpy
arrays (``cache=True``); with ``NUMBA_DISABLE_JIT=1`` the same code runs as Python.

An obstacle is either a circle or a closed polygon (rectangles are polygons). The world keeps,
per obstacle ``k``: ``kind[k]`` (:data:`CIRCLE` or :data:`POLYGON`), ``circle[k] = (cx, cy, r)``
and the range ``seg_start[k]:seg_end[k]`` of its edges in ``segments`` (rows ``x1, y1, x2, y2``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmnav.core.jit import borrowing

CIRCLE = 0
POLYGON = 1
INF = np.inf

@njit(cache=True)
def ray_circle(ox, oy, dx, dy, cx, cy, r):
    """Distance along the unit ray (o, d) to the circle, 0 if o is inside, inf if missed."""
    fx = ox - cx
    fy = oy - cy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    b = fx * dx + fy * dy
    if b >= 0.0:
        return INF
    disc = b * b - c
    if disc < 0.0:
        return INF
    return -b - math.sqrt(disc)


@njit(cache=True)
def ray_segment(ox, oy, dx, dy, x1, y1, x2, y2):
    """Distance along the unit ray (o, d) to the segment, inf if missed."""
    ex = x2 - x1
    ey = y2 - y1
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return INF
    wx = x1 - ox
    wy = y1 - oy
    t = (wx * ey - wy * ex) / denom
    u = (wx * dy - wy * dx) / denom
    if t < 0.0 or u < 0.0 or u > 1.0:
        return INF
    return t


@njit(cache=True)
def point_segment_distance(px, py, x1, y1, x2, y2):
    ex = x2 - x1
    ey = y2 - y1
    length2 = ex * ex + ey * ey
    u = 0.0
    if length2 > 0.0:
        u = ((px - x1) * ex + (py - y1) * ey) / length2
        u = min(1.0, max(0.0, u))
    qx = x1 + u * ex - px
    qy = y1 + u * ey - py
    return math.sqrt(qx * qx + qy * qy)


@borrowing
def inside_polygon(px, py, segments, start, end):
    """Crossing-number test against the closed polygon made of ``segments[start:end]``."""
    inside = False
    for s in range(start, end):
        x1 = segments[s, 0]
        y1 = segments[s, 1]
        x2 = segments[s, 2]
        y2 = segments[s, 3]
        if (y1 > py) != (y2 > py):
            x_cross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < x_cross:
                inside = not inside
    return inside


@borrowing
def signed_distance(px, py, k, obstacles, may_be_inside=True):
    """Distance from the point to obstacle ``k``'s boundary, negative inside it; a caller that
    knows the point to be outside the obstacle (``may_be_inside`` False) saves the polygon test."""
    if obstacles.kind[k] == CIRCLE:
        ddx = px - obstacles.circle[k, 0]
        ddy = py - obstacles.circle[k, 1]
        return math.sqrt(ddx * ddx + ddy * ddy) - obstacles.circle[k, 2]
    segments = obstacles.segments
    best = INF
    for s in range(obstacles.seg_start[k], obstacles.seg_end[k]):
        d = point_segment_distance(px, py, segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3])
        if d < best:
            best = d
    if may_be_inside and inside_polygon(px, py, segments, obstacles.seg_start[k], obstacles.seg_end[k]):
        return -best
    return best


@njit(cache=True)
def beam_directions(beta):
    """cos and sin of every beam angle, (2, beams): computed once, not per drone and step."""
    out = np.empty((2, beta.shape[0]))
    for b in range(beta.shape[0]):
        out[0, b] = math.cos(beta[b])
        out[1, b] = math.sin(beta[b])
    return out


@njit(cache=True, _nrt=False, inline="always")
def norm(x, y):
    """The length of (x, y). Not ``math.hypot``: CPython's and the C library's (which compiled
    code calls) round differently in the last bit, and the pure-Python path
    (``NUMBA_DISABLE_JIT=1``) must give the compiled path's results bit for bit."""
    return math.sqrt(x * x + y * y)


@njit(cache=True)
def wrap_angle(a):
    """The angle in [-pi, pi): ``(a + pi) % (2 pi) - pi``, bit for bit."""
    # The floating-point modulo is a call to fmod and a floor division (3 % of a fleet's run
    # time). Within two turns of the range it is one exact subtraction or the very addition
    # the modulo does (x - y is exact for y <= x <= 2y), so the result is the same.
    x = a + math.pi
    turn = 2.0 * math.pi
    if 0.0 <= x < turn:
        wrapped = x
    elif turn <= x < 2.0 * turn:
        wrapped = x - turn
    elif -turn <= x < 0.0:
        wrapped = x + turn
    else:
        wrapped = x % turn
    return wrapped - math.pi


# --- uniform grids (records.Grid) -------------------------------------------------------------
# Static obstacles are binned once by bounding box (bin_boxes); drones are re-binned every step by
# counting sort (bin_points).


@njit(cache=True)
def cell_of(x, y, grid):
    """Clamped (ix, iy) of the cell of ``grid`` holding (x, y)."""
    ix = int(math.floor((x - grid.x0) / grid.cell))
    iy = int(math.floor((y - grid.y0) / grid.cell))
    ix = min(grid.nx - 1, max(0, ix))
    iy = min(grid.ny - 1, max(0, iy))
    return ix, iy


@njit(cache=True)
def cell_span(x, y, radius, grid):
    """Clamped cell index bounds (ix0, ix1, iy0, iy1), inclusive, of a disc's bounding box."""
    ix0, iy0 = cell_of(x - radius, y - radius, grid)
    ix1, iy1 = cell_of(x + radius, y + radius, grid)
    return ix0, ix1, iy0, iy1


@njit(cache=True)
def bin_points(xy, active, grid, cells, fill):
    """Counting sort of the active points into ``grid``'s cells; fills its ``start`` and ``items``.
    ``cells`` (points) and ``fill`` (cells) are scratch, so that binning every step allocates nothing.

    Points are listed in index order within a cell, which keeps every query deterministic.
    """
    start, items = grid.start, grid.items
    nx = grid.nx
    ncell = nx * grid.ny
    for c in range(ncell + 1):
        start[c] = 0
    n = xy.shape[0]
    for i in range(n):
        if active[i]:
            ix, iy = cell_of(xy[i, 0], xy[i, 1], grid)
            c = iy * nx + ix
            cells[i] = c
            start[c + 1] += 1
        else:
            cells[i] = -1
    for c in range(ncell):
        start[c + 1] += start[c]
    for c in range(ncell):
        fill[c] = start[c]
    for i in range(n):
        c = cells[i]
        if c >= 0:
            items[fill[c]] = i
            fill[c] += 1


def bin_boxes(boxes: np.ndarray, x0: float, y0: float, cell: float, nx: int, ny: int):
    """CSR grid of items by bounding box ``(xmin, ymin, xmax, ymax)``; built once, in numpy."""
    cells_per_item = []
    for k, (bx0, by0, bx1, by1) in enumerate(boxes):
        ix0 = int(np.clip(np.floor((bx0 - x0) / cell), 0, nx - 1))
        ix1 = int(np.clip(np.floor((bx1 - x0) / cell), 0, nx - 1))
        iy0 = int(np.clip(np.floor((by0 - y0) / cell), 0, ny - 1))
        iy1 = int(np.clip(np.floor((by1 - y0) / cell), 0, ny - 1))
        iy, ix = np.mgrid[iy0 : iy1 + 1, ix0 : ix1 + 1]
        cells_per_item.append(((iy * nx + ix).ravel(), np.full(ix.size, k)))
    start = np.zeros(nx * ny + 1, np.int64)
    if not cells_per_item:
        return start, np.zeros(0, np.int64)
    cells = np.concatenate([c for c, _ in cells_per_item])
    ids = np.concatenate([i for _, i in cells_per_item])
    order = np.lexsort((ids, cells))
    counts = np.bincount(cells, minlength=nx * ny)
    start[1:] = np.cumsum(counts)
    return start, ids[order].astype(np.int64)
