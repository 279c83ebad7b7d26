"""Formation shapes: each drone's place in its squad's formation, and whom it follows.

A shape is a list of *places* ``(forward, left)`` in metres, in the frame of the squad's leader
(x along its heading, y to its left), the leader's own place at ``(0, 0)``. Drone ``k`` of a
squad takes place ``k``; the built-in shapes list their places front to back (then nearest the
leader's track first, left before right), so that the drone ahead in the list is ahead in the
shape. A follower keeps the offset ``P_i - P_j`` from the drone ``j`` it follows, in ``j``'s frame:
the ``(l, ψ)`` of l-ψ leader-follower control (Desai, Ostrowski and Kumar), the paper's
``R_formation = (R_distance, R_angular)``.

The topology says who follows whom (:func:`followed_in`):

- ``chain``: each drone the one before it (the queue's rule, and the paper's);
- ``leader``: every follower the squad's leader, so that no error runs down a chain;
- ``tree``: the nearest drone before it in the list, which is ahead of it in the shape.

A queue defaults to ``chain``, a line, a wedge and an echelon to ``tree`` (each drone follows the
next one in on its arm), and the closed shapes to ``leader``, as measured
(:data:`swarmnav.scenarios.model.DEFAULT_TOPOLOGY` says why).

When a shape does not fit an opening, it folds into a *column* (:func:`column_places`): the
same drones in a queue, in the order of the list (core/reshape.py).
"""

from __future__ import annotations

import math

import numpy as np

SHAPES = ("queue", "line", "wedge", "echelon", "diamond", "grid", "ring", "hexagon", "offsets")
TOPOLOGIES = ("chain", "leader", "tree")


def front_to_back(points: np.ndarray, leader: int) -> np.ndarray:
    """``points`` (n, 2) moved so that ``leader``'s is the origin, listed leader first, then front
    to back, nearest the leader's track first, left before right (to 1 mm, so that rounding does
    not reorder a row)."""
    rel = points - points[leader]
    others = [k for k in range(len(rel)) if k != leader]
    others.sort(key=lambda k: (-round(rel[k, 0], 3), round(abs(rel[k, 1]), 3), -round(rel[k, 1], 3)))
    return rel[[leader, *others]]


def _foremost(points: np.ndarray) -> int:
    """The point ahead of every other, the nearest the middle among equals."""
    return min(range(len(points)), key=lambda k: (-round(points[k, 0], 3), round(abs(points[k, 1]), 3)))


def places(shape: str, n: int, spacing: float, *, angle: float | None = None, side: str = "left",
           columns: int | None = None, rows: int | None = None,
           offsets: list | None = None) -> np.ndarray:  # fmt: skip
    """The ``n`` places of ``shape`` (n, 2), the leader's first, with neighbours ``spacing`` apart.

    ``angle`` (degrees): a wedge's full opening (default 90), an echelon's angle from straight
    behind (default 45). ``side``: the echelon's. ``columns``/``rows``: the grid's (default
    columns ``ceil(sqrt n)``). ``offsets``: explicit places, the first the leader's."""
    s = float(spacing)
    if shape == "queue":
        return np.array([[-k * s, 0.0] for k in range(n)])
    if shape == "line":
        return np.array([[0.0, ((k + 1) // 2) * s * (1.0 if k % 2 else -1.0) + 0.0] for k in range(n)])
    if shape == "wedge":
        half = math.radians(90.0 if angle is None else angle) / 2.0
        arm = [(m, sign) for m in range(1, n) for sign in (1, -1)][: n - 1]
        return np.array([[0.0, 0.0]] + [[-m * s * math.cos(half), sign * m * s * math.sin(half)] for m, sign in arm])
    if shape == "echelon":
        a = math.radians(45.0 if angle is None else angle)
        sign = 1 if side == "left" else -1
        return np.array([[-k * s * math.cos(a), sign * k * s * math.sin(a)] for k in range(n)])
    if shape == "diamond":  # a square lattice turned 45°, filled in growing diamonds round the leader
        step = s / math.sqrt(2.0)
        cells = sorted(((a, b) for a in range(n) for b in range(n)), key=lambda ab: (max(ab), sum(ab), ab[1] - ab[0]))
        return np.array([[-(a + b) * step, (a - b) * step] for a, b in cells[:n]])
    if shape == "grid":
        c = columns or (math.ceil(n / rows) if rows else math.ceil(math.sqrt(n)))
        points = np.array([[-(k // c) * s, ((c - 1) / 2 - k % c) * s] for k in range(n)])
        return front_to_back(points, _foremost(points))
    if shape == "ring":
        if n == 1:
            return np.zeros((1, 2))
        radius = s / (2.0 * math.sin(math.pi / n))
        theta = 2.0 * math.pi * np.arange(n) / n
        points = np.stack([radius * np.cos(theta), radius * np.sin(theta)], axis=1)
        return front_to_back(points, 0)
    if shape == "hexagon":  # a hexagonal lattice filled from its centre, one vertex ahead
        lattice = [(a, b) for a in range(-n, n + 1) for b in range(-n, n + 1)]
        xy = np.array([[(a + b / 2.0) * s, b * s * math.sqrt(3.0) / 2.0] for a, b in lattice])
        def outward(k: int) -> tuple[float, float]:
            return round(math.hypot(*xy[k]), 3), round(math.atan2(xy[k, 1], xy[k, 0]) % (2 * math.pi), 6)

        order = sorted(range(len(xy)), key=outward)
        points = xy[order[:n]]
        return front_to_back(points, _foremost(points))
    if shape == "offsets":
        points = np.asarray(offsets, dtype=np.float64)[:n]
        return points - points[0]
    raise ValueError(f"unknown shape {shape!r}")


def followed_in(points: np.ndarray, topology: str) -> np.ndarray:
    """Whom each place follows (its index, -1 for the leader) under ``topology``."""
    n = len(points)
    out = np.full(n, -1, np.int64)
    for k in range(1, n):
        if topology == "chain":
            out[k] = k - 1
        elif topology == "leader":
            out[k] = 0
        elif topology == "tree":  # the nearest place before it in the list
            d = np.hypot(*(points[:k] - points[k]).T)
            out[k] = int(np.argmin(d))
        else:
            raise ValueError(f"unknown topology {topology!r}")
    return out


def nearest_pair(points: np.ndarray) -> float:
    """The distance between the nearest two of ``points`` (inf for fewer than two)."""
    n = len(points)
    if n < 2:
        return math.inf
    gaps = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    return float(np.where(np.eye(n, dtype=bool), np.inf, gaps).min())


def column_places(n: int, spacing: float) -> np.ndarray:
    """A column of ``n`` at ``spacing``: the queue the shape folds into."""
    return places("queue", n, spacing)
