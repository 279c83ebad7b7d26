"""Metrics of a run (docs/outputs.md), accumulated online every step so that they are exact whatever
the recording interval, then finalised into the ``metrics.json`` mapping.

Definitions (where the definition leaves room, the choice is written here):

- A follower's *leader* for the metrics is the nearest active drone ahead of it in its
  squad's queue (the queue closes up over lost or stuck drones). This is structural and does
  not depend on whom the controller believes it follows, so controllers are judged alike.
- ``sigma_before`` (σ1) is the population standard deviation of a follower's distance to that
  leader over every step of the run; ``sigma_after`` (σ2) the same from ``formation_time_s``.
  Runs end when every live drone has arrived, so "to arrival" is "to the end of the run".
- ``formation_time_s``: the start of the first stretch of at least one second in which every
  follower is within ``spacing ± tolerance`` of its leader. Null if never, or if there are no
  followers at all.
- ``formation_kept_fraction``: the share of steps from ``formation_time_s`` to the end in which
  every follower is within ``spacing ± tolerance``.
- ``formation_recovery_s``: after each fault (of any kind), the time until every follower is
  back within tolerance for a second; the worst over the run's faults (null without faults or
  if the last one never recovered: ``formation_recovered`` is then false).
- ``mean_spacing_error_m`` per drone: mean ``|d − spacing|`` over the run; ``*_after_m`` from
  ``formation_time_s`` on.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmnav.geometry import borrowing
from swarmnav.records import Accumulators

# columns of the per-drone accumulator
D_SUM, D_SQ, D_N, D_ERR, A_SUM, A_SQ, A_N, A_ERR = range(8)
PER_DRONE_COLUMNS = 8
# cells of the scalar accumulator
(STREAK_START, FORMATION_STEP, KEPT, WINDOW, MIN_CLEAR, MIN_SEP, OBSTACLE_HITS, DRONE_HITS, LAST_FAULT,
 RECOVERY_STREAK, WORST_RECOVERY, UNRECOVERED) = range(12)  # fmt: skip
SCALARS = 12


def new_accumulators(n: int) -> Accumulators:
    """Accumulators for ``n`` drones before the first step."""
    per_drone = np.zeros((n, PER_DRONE_COLUMNS))
    scalars = np.zeros(SCALARS)
    scalars[STREAK_START] = -1
    scalars[FORMATION_STEP] = -1
    scalars[MIN_CLEAR] = np.inf
    scalars[MIN_SEP] = np.inf
    scalars[LAST_FAULT] = -1
    scalars[RECOVERY_STREAK] = -1
    scalars[WORST_RECOVERY] = -1
    return Accumulators(per_drone, scalars)


@borrowing
def note_fault(step, scalars):
    """A fault began at ``step``: from now on, time how long the formation takes to recover."""
    scalars[LAST_FAULT] = step
    scalars[RECOVERY_STREAK] = -1
    scalars[UNRECOVERED] = 1


@njit(cache=True, inline="always")
def accumulate(k, dt, swarm, active, formation, acc, contacts, error):
    """Fold the state after step ``k`` (time ``k·dt``) of ``swarm`` into the accumulators ``acc``,
    with the formation's ``spacing`` and ``tolerance`` and the step's ``contacts`` (min clearance,
    min separation, new obstacle and new drone contacts); ``error`` (drones) is scratch for each
    follower's distance error this step."""
    pos, metric_leader = swarm.position, swarm.metric_leader
    spacing, tolerance = formation.spacing, formation.tolerance
    per_drone, scalars = acc
    min_clear, min_sep, new_obstacle_hits, new_drone_hits = contacts
    n = pos.shape[0]
    scalars[MIN_CLEAR] = min(scalars[MIN_CLEAR], min_clear)
    scalars[MIN_SEP] = min(scalars[MIN_SEP], min_sep)
    scalars[OBSTACLE_HITS] += new_obstacle_hits
    scalars[DRONE_HITS] += new_drone_hits
    all_in = True
    any_follower = False
    for i in range(n):
        error[i] = np.nan
    for i in range(n):
        j = metric_leader[i]
        if not active[i] or j < 0:
            continue
        any_follower = True
        ddx = pos[j, 0] - pos[i, 0]
        ddy = pos[j, 1] - pos[i, 1]
        e = math.sqrt(ddx * ddx + ddy * ddy) - spacing
        error[i] = e
        per_drone[i, D_SUM] += e
        per_drone[i, D_SQ] += e * e
        per_drone[i, D_N] += 1.0
        per_drone[i, D_ERR] += abs(e)
        if abs(e) > tolerance:
            all_in = False
    if scalars[UNRECOVERED] > 0:
        # recovery: every follower back within tolerance, held for a second
        if all_in and any_follower:
            if scalars[RECOVERY_STREAK] < 0:
                scalars[RECOVERY_STREAK] = k
            if (k - scalars[RECOVERY_STREAK]) * dt >= 1.0 - 1e-9:
                recovery = (scalars[RECOVERY_STREAK] - scalars[LAST_FAULT]) * dt
                scalars[WORST_RECOVERY] = max(scalars[WORST_RECOVERY], recovery)
                scalars[UNRECOVERED] = 0
        else:
            scalars[RECOVERY_STREAK] = -1
    if not any_follower:
        return
    formed = scalars[FORMATION_STEP] >= 0
    if not formed:
        if not all_in:
            scalars[STREAK_START] = -1
            return
        if scalars[STREAK_START] < 0:
            scalars[STREAK_START] = k
            for i in range(n):
                for column in range(A_SUM, per_drone.shape[1]):
                    per_drone[i, column] = 0.0
            scalars[KEPT] = 0
            scalars[WINDOW] = 0
        if (k - scalars[STREAK_START]) * dt >= 1.0 - 1e-9:
            scalars[FORMATION_STEP] = scalars[STREAK_START]
    scalars[WINDOW] += 1
    if all_in:
        scalars[KEPT] += 1
    for i in range(n):
        e = error[i]
        if math.isnan(e):
            continue
        per_drone[i, A_SUM] += e
        per_drone[i, A_SQ] += e * e
        per_drone[i, A_N] += 1.0
        per_drone[i, A_ERR] += abs(e)


def _std(total: float, squares: float, count: float) -> float | None:
    if count <= 0:
        return None
    mean = total / count
    return math.sqrt(max(0.0, squares / count - mean * mean))


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def finalize(
    per_drone: np.ndarray,
    scalars: np.ndarray,
    dt: float,
    spacing: float,
    path_length: np.ndarray,
    energy: np.ndarray,
) -> dict:
    """The formation, clearance and per-drone part of ``metrics.json``."""
    formed = scalars[FORMATION_STEP] >= 0
    drones = {}
    for i in range(per_drone.shape[0]):
        row = per_drone[i]
        n_all, n_after = row[D_N], row[A_N] if formed else 0.0
        drones[str(i + 1)] = {
            "sigma_before": _std(row[D_SUM], row[D_SQ], n_all),
            "sigma_after": _std(row[A_SUM], row[A_SQ], n_after) if formed else None,
            "mean_leader_distance": float(spacing + row[D_SUM] / n_all) if n_all else None,
            "mean_spacing_error_m": float(row[D_ERR] / n_all) if n_all else None,
            "mean_spacing_error_after_m": float(row[A_ERR] / n_after) if n_after else None,
            "path_length_m": float(path_length[i]),
            "energy_J": float(energy[i]),
        }
    return {
        "formation_time_s": float(scalars[FORMATION_STEP] * dt) if formed else None,
        "formation_kept_fraction": float(scalars[KEPT] / scalars[WINDOW]) if formed and scalars[WINDOW] else None,
        "obstacle_collisions": int(scalars[OBSTACLE_HITS]),
        "drone_collisions": int(scalars[DRONE_HITS]),
        "min_obstacle_clearance_m": _finite(scalars[MIN_CLEAR]),
        "min_separation_m": _finite(scalars[MIN_SEP]),
        "formation_recovery_s": float(scalars[WORST_RECOVERY]) if scalars[WORST_RECOVERY] >= 0 else None,
        "formation_recovered": None if scalars[LAST_FAULT] < 0 else bool(scalars[UNRECOVERED] == 0),
        "per_drone": drones,
        "energy_J": float(energy.sum()),
    }
