"""Formation: how far each follower keeps from its spacing behind its leader, when the formation
first formed and how much of the run after that it was kept.

- A follower's *leader* here is the nearest active drone ahead of it in its squad's queue (the
  queue closes up over lost or stuck drones). This is structural and does not depend on whom the
  controller believes it follows, so controllers are judged alike.
- ``sigma_before`` (σ1) is the population standard deviation of a follower's distance to that
  leader over every step of the run; ``sigma_after`` (σ2) the same from ``formation_time_s``.
  Runs end when every live drone has arrived, so "to arrival" is "to the end of the run".
- ``formation_time_s``: the start of the first stretch of at least one second in which every
  follower is within ``spacing ± tolerance`` of its leader. Null if never, or if there are no
  followers at all.
- ``formation_kept_fraction``: the share of steps from ``formation_time_s`` to the end in which
  every follower is within ``spacing ± tolerance``.
- ``mean_spacing_error_m`` per drone: mean ``|d − spacing|`` over the run; ``*_after_m`` from
  ``formation_time_s`` on.
- With squads, a drone's measures end at its arrival: a squad that arrived early hovers in
  formation for the rest of the run, which counted as formation kept (the 1,000-drone fleet's mean
  kept fraction over squads fell from 0.42-0.44 to 0.35-0.40 when it no longer did); its
  after-formation columns count from its own squad's formation (:mod:`.squads`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# columns of the per-drone accumulator: the spacing error's sum, sum of squares, count and sum of
# magnitudes over the run (D_) and after forming (A_); A_MARK: which squad streak the A_ hold + 1
D_SUM, D_SQ, D_N, D_ERR, A_SUM, A_SQ, A_N, A_ERR, A_MARK = range(9)
DRONE_COLUMNS = 9
# cells of the whole swarm's window
STREAK_START, FORMATION_STEP, KEPT, WINDOW = range(4)
CELLS = 4


def new_formation(n: int) -> tuple[np.ndarray, np.ndarray]:
    cells = np.zeros(CELLS)
    cells[STREAK_START] = -1
    cells[FORMATION_STEP] = -1
    return np.zeros((n, DRONE_COLUMNS)), cells


@njit(cache=True, inline="always")
def fold_spacing(swarm, active, formation, with_squads, drone, error, metric_offset):
    """Each follower's distance error to its leader this step into ``error`` (nan: not a follower)
    and its run's sums; returns (every follower within tolerance, any follower at all). The
    distance it should keep is its place's from its leader's in the shape, ``metric_offset``
    (N, 2): in a queue ``spacing``."""
    pos, metric_leader, arrived = swarm.position, swarm.metric_leader, swarm.arrived
    tolerance = formation.tolerance
    all_in = True
    any_follower = False
    for i in range(pos.shape[0]):
        error[i] = np.nan
    for i in range(pos.shape[0]):
        j = metric_leader[i]
        # with squads, a drone's measures end at its arrival
        if not active[i] or j < 0 or (with_squads and arrived[i]):
            continue
        any_follower = True
        ddx = pos[j, 0] - pos[i, 0]
        ddy = pos[j, 1] - pos[i, 1]
        e = math.sqrt(ddx * ddx + ddy * ddy) - math.sqrt(metric_offset[i, 0] ** 2 + metric_offset[i, 1] ** 2)
        error[i] = e
        drone[i, D_SUM] += e
        drone[i, D_SQ] += e * e
        drone[i, D_N] += 1.0
        drone[i, D_ERR] += abs(e)
        if abs(e) > tolerance:
            all_in = False
    return all_in, any_follower


@njit(cache=True, inline="always")
def fold_window(k, dt, all_in, with_squads, drone, cells, error):
    """Step ``k`` of the whole swarm's formation window: its first stretch of a second within
    tolerance, the steps kept since, and (without squads) each drone's after-formation sums."""
    n = drone.shape[0]
    formed = cells[FORMATION_STEP] >= 0
    if not formed:
        if not all_in:
            cells[STREAK_START] = -1
            return
        if cells[STREAK_START] < 0:
            cells[STREAK_START] = k
            for i in range(0 if with_squads else n):  # squads: their own (squads.fold_squads)
                for column in range(A_SUM, A_MARK + 1):
                    drone[i, column] = 0.0
            cells[KEPT] = 0
            cells[WINDOW] = 0
        if (k - cells[STREAK_START]) * dt >= 1.0 - 1e-9:
            cells[FORMATION_STEP] = cells[STREAK_START]
    cells[WINDOW] += 1
    if all_in:
        cells[KEPT] += 1
    if with_squads:
        return  # each drone's after-formation columns count from its squad's formation
    for i in range(n):
        e = error[i]
        if math.isnan(e):
            continue
        drone[i, A_SUM] += e
        drone[i, A_SQ] += e * e
        drone[i, A_N] += 1.0
        drone[i, A_ERR] += abs(e)


def _std(total: float, squares: float, count: float) -> float | None:
    if count <= 0:
        return None
    mean = total / count
    return math.sqrt(max(0.0, squares / count - mean * mean))


def drone_formation(drone: np.ndarray, i: int, counted: bool, spacing: float) -> dict:
    """Drone ``i``'s formation measures; ``counted``: its (squad's) formation formed."""
    row = drone[i]
    n_all, n_after = row[D_N], row[A_N] if counted else 0.0
    return {
        "sigma_before": _std(row[D_SUM], row[D_SQ], n_all),
        "sigma_after": _std(row[A_SUM], row[A_SQ], n_after) if counted else None,
        "mean_leader_distance": float(spacing + row[D_SUM] / n_all) if n_all else None,
        "mean_spacing_error_m": float(row[D_ERR] / n_all) if n_all else None,
        "mean_spacing_error_after_m": float(row[A_ERR] / n_after) if n_after else None,
    }


def finalize_formation(cells: np.ndarray, dt: float) -> dict:
    formed = cells[FORMATION_STEP] >= 0
    return {
        "formation_time_s": float(cells[FORMATION_STEP] * dt) if formed else None,
        "formation_kept_fraction": float(cells[KEPT] / cells[WINDOW]) if formed and cells[WINDOW] else None,
    }
