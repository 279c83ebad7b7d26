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
- ``stalled_time_s``: the drone-seconds live drones that had not arrived spent flying slower than
  :data:`STALL_SPEED` (0.5 m/s): the time a controller's known failure leaves drones stuck short of
  their goal (ORCA's symmetric deadlock, a barrier QP with no way out, a flocking local minimum, a
  drone that stops before a wall). ``longest_stall_s`` is the longest such stretch of one drone,
  and ``stalled_drones`` how many drones had one of at least :data:`STALL_COUNTED` (5 s).
  Per drone: ``stalled_s`` and ``longest_stall_s``.
- Squads (runs of more than one squad): each squad's ``formation_time_s`` and
  ``formation_kept_fraction`` are the definitions above over that squad's followers alone, and
  a drone's ``sigma_after`` and ``mean_spacing_error_after_m`` count from its own squad's
  formation time (the whole swarm's, above, is rarely within tolerance all at once: with squads it
  was always null). ``metrics.json`` lists the squads under ``squads`` and sums them up under
  ``squad_summary`` (mean and worst of each measure). In a run with squads, every formation
  measure of a drone (σ1, σ2, its spacing errors, its squad's window and kept steps, its place in
  the whole swarm's) ends at that drone's arrival: the run ends with the last squad's, and a
  squad that arrived early hovers in formation for the rest of it, which counted as formation
  kept (the 1,000-drone fleet's mean kept fraction over squads fell from 0.42-0.44 to 0.35-0.40
  when it no longer did).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmnav.core.jit import borrowing
from swarmnav.core.records import Accumulators

# columns of the per-drone accumulator
D_SUM, D_SQ, D_N, D_ERR, A_SUM, A_SQ, A_N, A_ERR, A_MARK, STALLED, STALL_RUN, STALL_LONGEST = range(12)
PER_DRONE_COLUMNS = 12
# a live drone short of its goal slower than this is stalled (m/s); a stall this long counts (s)
STALL_SPEED = 0.5
STALL_COUNTED = 5.0
# cells of the scalar accumulator
(STREAK_START, FORMATION_STEP, KEPT, WINDOW, MIN_CLEAR, MIN_SEP, OBSTACLE_HITS, DRONE_HITS, LAST_FAULT,
 RECOVERY_STREAK, WORST_RECOVERY, UNRECOVERED) = range(12)  # fmt: skip
SCALARS = 12
# columns of the per-squad accumulator: the four formation cells of the scalars, per squad, and
# this step's "every follower within tolerance" and "any follower" flags
SQ_STREAK, SQ_FORMED, SQ_KEPT, SQ_WINDOW, SQ_ALL_IN, SQ_ANY = range(6)
SQUAD_COLUMNS = 6


def new_accumulators(n: int, squad: np.ndarray | None = None) -> Accumulators:
    """Accumulators for ``n`` drones before the first step; ``squad`` (N,): each drone's squad
    (None: one squad)."""
    squad = np.zeros(n, np.int64) if squad is None else np.ascontiguousarray(squad, dtype=np.int64)
    squads = np.zeros((int(squad.max()) + 1 if n else 1, SQUAD_COLUMNS))
    squads[:, SQ_STREAK] = -1
    squads[:, SQ_FORMED] = -1
    per_drone = np.zeros((n, PER_DRONE_COLUMNS))
    scalars = np.zeros(SCALARS)
    scalars[STREAK_START] = -1
    scalars[FORMATION_STEP] = -1
    scalars[MIN_CLEAR] = np.inf
    scalars[MIN_SEP] = np.inf
    scalars[LAST_FAULT] = -1
    scalars[RECOVERY_STREAK] = -1
    scalars[WORST_RECOVERY] = -1
    return Accumulators(per_drone, scalars, squad, squads)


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
    per_drone, scalars = acc.per_drone, acc.scalars
    min_clear, min_sep, new_obstacle_hits, new_drone_hits = contacts
    n = pos.shape[0]
    scalars[MIN_CLEAR] = min(scalars[MIN_CLEAR], min_clear)
    scalars[MIN_SEP] = min(scalars[MIN_SEP], min_sep)
    scalars[OBSTACLE_HITS] += new_obstacle_hits
    scalars[DRONE_HITS] += new_drone_hits
    all_in = True
    any_follower = False
    with_squads = acc.squads.shape[0] > 1
    arrived = swarm.arrived
    for i in range(n):
        error[i] = np.nan
        note_stall(i, active[i] and not arrived[i], swarm.velocity, per_drone)
    for i in range(n):
        j = metric_leader[i]
        # with squads, a drone's measures end at its arrival: a squad that arrived early would
        # count its hover in place for the rest of the run (a single queue's run ends with it)
        if not active[i] or j < 0 or (with_squads and arrived[i]):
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
    if with_squads:
        accumulate_squads(k, dt, tolerance, acc, error)
    if not any_follower:
        return
    formed = scalars[FORMATION_STEP] >= 0
    if not formed:
        if not all_in:
            scalars[STREAK_START] = -1
            return
        if scalars[STREAK_START] < 0:
            scalars[STREAK_START] = k
            for i in range(0 if with_squads else n):  # squads: accumulate_squads' own
                for column in range(A_SUM, A_MARK + 1):
                    per_drone[i, column] = 0.0
            scalars[KEPT] = 0
            scalars[WINDOW] = 0
        if (k - scalars[STREAK_START]) * dt >= 1.0 - 1e-9:
            scalars[FORMATION_STEP] = scalars[STREAK_START]
    scalars[WINDOW] += 1
    if all_in:
        scalars[KEPT] += 1
    if with_squads:
        return  # each drone's after-formation columns count from its squad's formation
    for i in range(n):
        e = error[i]
        if math.isnan(e):
            continue
        per_drone[i, A_SUM] += e
        per_drone[i, A_SQ] += e * e
        per_drone[i, A_N] += 1.0
        per_drone[i, A_ERR] += abs(e)


@njit(cache=True, inline="always")
def note_stall(i, short_of_goal, velocity, per_drone):
    """Count a step of drone ``i`` in its stall columns when it is ``short_of_goal`` and slower
    than STALL_SPEED."""
    vx, vy = velocity[i, 0], velocity[i, 1]
    if short_of_goal and vx * vx + vy * vy < STALL_SPEED * STALL_SPEED:
        per_drone[i, STALLED] += 1.0
        per_drone[i, STALL_RUN] += 1.0
        per_drone[i, STALL_LONGEST] = max(per_drone[i, STALL_LONGEST], per_drone[i, STALL_RUN])
    else:
        per_drone[i, STALL_RUN] = 0.0


@njit(cache=True, inline="always")
def accumulate_squads(k, dt, tolerance, acc, error):
    """:func:`accumulate`'s formation measures per squad, from this step's distance errors
    ``error`` (nan: not a follower); each drone's after-formation columns count from its own
    squad's streak (column ``A_MARK`` notes which streak they hold, so that a new streak resets
    them without a pass over the squad)."""
    squads, squad, per_drone = acc.squads, acc.squad, acc.per_drone
    for s in range(squads.shape[0]):
        squads[s, SQ_ALL_IN] = 1.0
        squads[s, SQ_ANY] = 0.0
    for i in range(squad.shape[0]):
        if math.isnan(error[i]):
            continue
        squads[squad[i], SQ_ANY] = 1.0
        if abs(error[i]) > tolerance:
            squads[squad[i], SQ_ALL_IN] = 0.0
    for s in range(squads.shape[0]):
        if squads[s, SQ_ANY] == 0.0:
            continue
        all_in = squads[s, SQ_ALL_IN] == 1.0
        if squads[s, SQ_FORMED] < 0:
            if not all_in:
                squads[s, SQ_STREAK] = -1
                continue
            if squads[s, SQ_STREAK] < 0:
                squads[s, SQ_STREAK] = k
                squads[s, SQ_KEPT] = 0
                squads[s, SQ_WINDOW] = 0
            if (k - squads[s, SQ_STREAK]) * dt >= 1.0 - 1e-9:
                squads[s, SQ_FORMED] = squads[s, SQ_STREAK]
        squads[s, SQ_WINDOW] += 1
        if all_in:
            squads[s, SQ_KEPT] += 1
    for i in range(squad.shape[0]):
        e = error[i]
        streak = squads[squad[i], SQ_STREAK]
        if math.isnan(e) or streak < 0 or squads[squad[i], SQ_ANY] == 0.0:
            continue
        if per_drone[i, A_MARK] != streak + 1:  # a new streak of its squad: count afresh
            per_drone[i, A_SUM] = per_drone[i, A_SQ] = per_drone[i, A_N] = per_drone[i, A_ERR] = 0.0
            per_drone[i, A_MARK] = streak + 1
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


def finalize(acc: Accumulators, dt: float, spacing: float, path_length: np.ndarray, energy: np.ndarray) -> dict:
    """The formation, clearance and per-drone part of ``metrics.json``."""
    per_drone, scalars = acc.per_drone, acc.scalars
    with_squads = acc.squads.shape[0] > 1
    formed = scalars[FORMATION_STEP] >= 0
    drones = {}
    for i in range(per_drone.shape[0]):
        row = per_drone[i]
        counted = acc.squads[acc.squad[i], SQ_FORMED] >= 0 if with_squads else formed
        n_all, n_after = row[D_N], row[A_N] if counted else 0.0
        drones[str(i + 1)] = {
            "sigma_before": _std(row[D_SUM], row[D_SQ], n_all),
            "sigma_after": _std(row[A_SUM], row[A_SQ], n_after) if counted else None,
            "mean_leader_distance": float(spacing + row[D_SUM] / n_all) if n_all else None,
            "mean_spacing_error_m": float(row[D_ERR] / n_all) if n_all else None,
            "mean_spacing_error_after_m": float(row[A_ERR] / n_after) if n_after else None,
            "path_length_m": float(path_length[i]),
            "energy_J": float(energy[i]),
            "stalled_s": float(row[STALLED] * dt),
            "longest_stall_s": float(row[STALL_LONGEST] * dt),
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
        "stalled_time_s": float(per_drone[:, STALLED].sum() * dt),
        "longest_stall_s": float(per_drone[:, STALL_LONGEST].max() * dt) if per_drone.shape[0] else 0.0,
        "stalled_drones": int((per_drone[:, STALL_LONGEST] * dt >= STALL_COUNTED - 1e-9).sum()),
        "per_drone": drones,
        "energy_J": float(energy.sum()),
    }


def _mean(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def squad_metrics(acc: Accumulators, dt: float, per_drone: dict, live: np.ndarray, arrival_step: np.ndarray,
                  arrived: np.ndarray) -> dict:  # fmt: skip
    """``squads`` (one entry per squad, keyed ``"1"``…) and ``squad_summary`` of ``metrics.json``
    for a run of more than one squad (nothing for one squad), from the accumulators and the
    finalised ``per_drone`` entries; ``live``, ``arrival_step`` and ``arrived`` per drone. A
    squad's σ1 and σ2 are the means over its followers; it has arrived when every live drone of it
    has."""
    if acc.squads.shape[0] <= 1:
        return {}
    squads = {}
    for s in range(acc.squads.shape[0]):
        members = np.flatnonzero(acc.squad == s)
        if members.size == 0:
            continue
        row = acc.squads[s]
        formed = row[SQ_FORMED] >= 0
        entries = [per_drone[str(i + 1)] for i in members]
        members_live = members[live[members]]
        all_arrived = bool(members_live.size and arrived[members_live].all())
        squads[str(s + 1)] = {
            "drones": [int(i + 1) for i in members],
            "formation_time_s": float(row[SQ_FORMED] * dt) if formed else None,
            "formation_kept_fraction": float(row[SQ_KEPT] / row[SQ_WINDOW]) if formed and row[SQ_WINDOW] else None,
            "sigma_before": _mean([e["sigma_before"] for e in entries]),
            "sigma_after": _mean([e["sigma_after"] for e in entries]),
            "arrived": int(arrived[members_live].sum()),
            "all_arrived": all_arrived,
            "time_to_destination_s": float(arrival_step[members_live].max() * dt) if all_arrived else None,
        }

    def summary(key: str, worst) -> dict:
        values = [q[key] for q in squads.values()]
        known = [v for v in values if v is not None]
        return {"mean": _mean(values), "worst": float(worst(known)) if known else None,
                "missing": len(values) - len(known)}  # fmt: skip

    with_followers = {k: q for k, q in squads.items() if len(q["drones"]) > 1}
    return {
        "squads": squads,
        "squad_summary": {
            "squads": len(squads),
            "formed": sum(q["formation_time_s"] is not None for q in with_followers.values()),
            "all_arrived": sum(q["all_arrived"] for q in squads.values()),
            "formation_time_s": summary("formation_time_s", max),
            "formation_kept_fraction": summary("formation_kept_fraction", min),
            "sigma_before": summary("sigma_before", max),
            "sigma_after": summary("sigma_after", max),
            "time_to_destination_s": summary("time_to_destination_s", max),
        },
    }
