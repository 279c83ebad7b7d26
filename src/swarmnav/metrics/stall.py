"""Stalls: the time live drones that had not arrived spent hovering short of their goal.

- ``stalled_time_s``: the drone-seconds such drones flew slower than :data:`STALL_SPEED` (0.5 m/s),
  the time a controller's known failure leaves drones stuck (ORCA's symmetric deadlock, a barrier
  QP with no way out, a flocking local minimum, a drone that stops before a wall).
- ``longest_stall_s``: the longest such stretch of one drone; ``stalled_drones``: how many drones
  had one of at least :data:`STALL_COUNTED` (5 s). Per drone: ``stalled_s`` and ``longest_stall_s``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# a live drone short of its goal slower than this is stalled (m/s); a stall this long counts (s)
STALL_SPEED = 0.5
STALL_COUNTED = 5.0
# columns of the family's per-drone accumulator
STALLED, STALL_RUN, STALL_LONGEST = range(3)
COLUMNS = 3


def new_stall(n: int) -> np.ndarray:
    return np.zeros((n, COLUMNS))


@njit(cache=True, inline="always")
def fold_stall(i, short_of_goal, velocity, stall):
    """Count a step of drone ``i`` when it is ``short_of_goal`` and slower than STALL_SPEED."""
    vx, vy = velocity[i, 0], velocity[i, 1]
    if short_of_goal and vx * vx + vy * vy < STALL_SPEED * STALL_SPEED:
        stall[i, STALLED] += 1.0
        stall[i, STALL_RUN] += 1.0
        stall[i, STALL_LONGEST] = max(stall[i, STALL_LONGEST], stall[i, STALL_RUN])
    else:
        stall[i, STALL_RUN] = 0.0


def drone_stall(stall: np.ndarray, i: int, dt: float) -> dict:
    return {"stalled_s": float(stall[i, STALLED] * dt), "longest_stall_s": float(stall[i, STALL_LONGEST] * dt)}


def finalize_stall(stall: np.ndarray, dt: float) -> dict:
    return {
        "stalled_time_s": float(stall[:, STALLED].sum() * dt),
        "longest_stall_s": float(stall[:, STALL_LONGEST].max() * dt) if stall.shape[0] else 0.0,
        "stalled_drones": int((stall[:, STALL_LONGEST] * dt >= STALL_COUNTED - 1e-9).sum()),
    }
