"""Clearance: how near the drones came to the obstacles and to one another, and their contacts.

- ``min_obstacle_clearance_m``: the least distance from a drone's body to an obstacle over the run
  (negative: inside it); ``min_separation_m``: the least distance between two drones' centres.
- ``obstacle_collisions`` and ``drone_collisions``: contacts that began (a contact that lasts
  counts once; :mod:`swarmnav.core.collisions` says when one begins and ends).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# cells of the family's accumulator
MIN_CLEAR, MIN_SEP, OBSTACLE_HITS, DRONE_HITS = range(4)
CELLS = 4


def new_clearance() -> np.ndarray:
    cells = np.zeros(CELLS)
    cells[MIN_CLEAR] = np.inf
    cells[MIN_SEP] = np.inf
    return cells


@njit(cache=True, inline="always")
def fold_clearance(cells, contacts):
    """This step's ``contacts`` (least clearance, least separation, new obstacle and drone contacts)."""
    min_clear, min_sep, new_obstacle_hits, new_drone_hits = contacts
    cells[MIN_CLEAR] = min(cells[MIN_CLEAR], min_clear)
    cells[MIN_SEP] = min(cells[MIN_SEP], min_sep)
    cells[OBSTACLE_HITS] += new_obstacle_hits
    cells[DRONE_HITS] += new_drone_hits


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def finalize_clearance(cells: np.ndarray) -> dict:
    return {
        "obstacle_collisions": int(cells[OBSTACLE_HITS]),
        "drone_collisions": int(cells[DRONE_HITS]),
        "min_obstacle_clearance_m": _finite(cells[MIN_CLEAR]),
        "min_separation_m": _finite(cells[MIN_SEP]),
    }
