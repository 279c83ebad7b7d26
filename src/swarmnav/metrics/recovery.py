"""Recovery: after each fault (of any kind), the time until every follower is back within
``spacing ± tolerance`` of its leader for a second.

- ``formation_recovery_s``: the worst over the run's faults (null without faults, or if the last
  one never recovered); ``formation_recovered``: whether it did (null without faults).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from swarmnav.core.jit import borrowing

# cells of the family's accumulator
LAST_FAULT, RECOVERY_STREAK, WORST_RECOVERY, UNRECOVERED = range(4)
CELLS = 4


def new_recovery() -> np.ndarray:
    cells = np.zeros(CELLS)
    cells[LAST_FAULT] = -1
    cells[RECOVERY_STREAK] = -1
    cells[WORST_RECOVERY] = -1
    return cells


@borrowing
def note_fault(step, cells):
    """A fault began at ``step``: from now on, time how long the formation takes to recover."""
    cells[LAST_FAULT] = step
    cells[RECOVERY_STREAK] = -1
    cells[UNRECOVERED] = 1


@njit(cache=True, inline="always")
def fold_recovery(k, dt, all_in, any_follower, cells):
    """Step ``k``: every follower back within tolerance (``all_in``), held for a second, ends the
    recovery from the last fault."""
    if cells[UNRECOVERED] <= 0:
        return
    if all_in and any_follower:
        if cells[RECOVERY_STREAK] < 0:
            cells[RECOVERY_STREAK] = k
        if (k - cells[RECOVERY_STREAK]) * dt >= 1.0 - 1e-9:
            recovery = (cells[RECOVERY_STREAK] - cells[LAST_FAULT]) * dt
            cells[WORST_RECOVERY] = max(cells[WORST_RECOVERY], recovery)
            cells[UNRECOVERED] = 0
    else:
        cells[RECOVERY_STREAK] = -1


def finalize_recovery(cells: np.ndarray) -> dict:
    return {
        "formation_recovery_s": float(cells[WORST_RECOVERY]) if cells[WORST_RECOVERY] >= 0 else None,
        "formation_recovered": None if cells[LAST_FAULT] < 0 else bool(cells[UNRECOVERED] == 0),
    }
