"""Jams: followers that hover with nothing in the way, held up by one another.

- A follower is *jammed* while it is active, has not arrived, flies slower than
  :data:`JAM_SPEED` (0.5 m/s) and no obstacle is within ``R_c`` of its body: nothing the paper's
  rules avoid is near, so what holds it is the swarm itself (drones bunched up at the spawn, each
  in another's way). Drones are not obstacles here; a stuck drone is.
- ``longest_jam_s``: the longest such stretch of one drone over the run; ``jammed_drones``: how
  many followers had one longer than :data:`JAM_COUNTED` (3 s). Per drone: ``longest_jam_s``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

JAM_SPEED = 0.5  # m/s
JAM_COUNTED = 3.0  # s
# columns of the family's per-drone accumulator
JAM_RUN, JAM_LONGEST = range(2)
COLUMNS = 2


def new_jam(n: int) -> np.ndarray:
    return np.zeros((n, COLUMNS))


@njit(cache=True, inline="always")
def fold_jam(i, follower, velocity, clearance, collision_radius, jam):
    """Count a step of drone ``i`` when it is a ``follower`` short of its goal, slower than JAM_SPEED,
    with no obstacle within ``collision_radius`` (its ``clearance`` this step)."""
    vx, vy = velocity[i, 0], velocity[i, 1]
    if follower and vx * vx + vy * vy < JAM_SPEED * JAM_SPEED and clearance[i] > collision_radius:
        jam[i, JAM_RUN] += 1.0
        jam[i, JAM_LONGEST] = max(jam[i, JAM_LONGEST], jam[i, JAM_RUN])
    else:
        jam[i, JAM_RUN] = 0.0


def drone_jam(jam: np.ndarray, i: int, dt: float) -> dict:
    return {"longest_jam_s": float(jam[i, JAM_LONGEST] * dt)}


def finalize_jam(jam: np.ndarray, dt: float) -> dict:
    return {
        "longest_jam_s": float(jam[:, JAM_LONGEST].max() * dt) if jam.shape[0] else 0.0,
        "jammed_drones": int((jam[:, JAM_LONGEST] * dt > JAM_COUNTED + 1e-9).sum()),
    }
