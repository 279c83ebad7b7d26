"""Squads: in a run of more than one squad, each squad's formation measured over its own followers.

Each squad's ``formation_time_s`` and ``formation_kept_fraction`` are :mod:`.formation`'s
definitions over that squad's followers alone, and a drone's ``sigma_after`` and
``mean_spacing_error_after_m`` count from its own squad's formation time (the whole swarm is rarely
within tolerance all at once: with squads, its own was always null). ``metrics.json`` lists the
squads under ``squads`` and sums them up under ``squad_summary`` (mean and worst of each measure).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from swarmnav.metrics.formation import A_ERR, A_MARK, A_N, A_SQ, A_SUM

# columns of the per-squad accumulator: the whole swarm's window cells, per squad, and this step's
# "every follower within tolerance" and "any follower" flags
SQ_STREAK, SQ_FORMED, SQ_KEPT, SQ_WINDOW, SQ_ALL_IN, SQ_ANY = range(6)
COLUMNS = 6


def new_squads(squad: np.ndarray) -> np.ndarray:
    squads = np.zeros((int(squad.max()) + 1 if squad.shape[0] else 1, COLUMNS))
    squads[:, SQ_STREAK] = -1
    squads[:, SQ_FORMED] = -1
    return squads


@njit(cache=True, inline="always")
def fold_squads(k, dt, tolerance, squad, squads, drone, error):
    """Each squad's window from this step's distance errors ``error`` (nan: not a follower), and its
    drones' after-formation sums from its own streak (``A_MARK`` notes which streak they hold, so
    that a new streak resets them without a pass over the squad)."""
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
        if drone[i, A_MARK] != streak + 1:  # a new streak of its squad: count afresh
            drone[i, A_SUM] = drone[i, A_SQ] = drone[i, A_N] = drone[i, A_ERR] = 0.0
            drone[i, A_MARK] = streak + 1
        drone[i, A_SUM] += e
        drone[i, A_SQ] += e * e
        drone[i, A_N] += 1.0
        drone[i, A_ERR] += abs(e)


def squad_formed(squads: np.ndarray, s: int) -> bool:
    return bool(squads[s, SQ_FORMED] >= 0)


def _mean(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def finalize_squads(squad: np.ndarray, squads: np.ndarray, dt: float, per_drone: dict, live: np.ndarray,
                    arrival_step: np.ndarray, arrived: np.ndarray) -> dict:  # fmt: skip
    """``squads`` (one entry per squad, keyed ``"1"``…) and ``squad_summary``, for a run of more than
    one squad (nothing for one squad), from the finalised ``per_drone`` entries; ``live``,
    ``arrival_step`` and ``arrived`` per drone. A squad's σ1 and σ2 are the means over its
    followers; it has arrived when every live drone of it has."""
    if squads.shape[0] <= 1:
        return {}
    out = {}
    for s in range(squads.shape[0]):
        members = np.flatnonzero(squad == s)
        if members.size == 0:
            continue
        row = squads[s]
        formed = row[SQ_FORMED] >= 0
        entries = [per_drone[str(i + 1)] for i in members]
        members_live = members[live[members]]
        all_arrived = bool(members_live.size and arrived[members_live].all())
        out[str(s + 1)] = {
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
        values = [q[key] for q in out.values()]
        known = [v for v in values if v is not None]
        return {"mean": _mean(values), "worst": float(worst(known)) if known else None,
                "missing": len(values) - len(known)}  # fmt: skip

    with_followers = {k: q for k, q in out.items() if len(q["drones"]) > 1}
    return {
        "squads": out,
        "squad_summary": {
            "squads": len(out),
            "formed": sum(q["formation_time_s"] is not None for q in with_followers.values()),
            "all_arrived": sum(q["all_arrived"] for q in out.values()),
            "formation_time_s": summary("formation_time_s", max),
            "formation_kept_fraction": summary("formation_kept_fraction", min),
            "sigma_before": summary("sigma_before", max),
            "sigma_after": summary("sigma_after", max),
            "time_to_destination_s": summary("time_to_destination_s", max),
        },
    }
