"""Metrics of a run (docs/outputs.md), folded in every step so that they are exact whatever the
recording interval, then finalised into the ``metrics.json`` mapping.

A family of measures is a module of this package, holding its definitions, its accumulator, its
fold and its finalize: :mod:`.clearance`, :mod:`.stall`, :mod:`.formation`, :mod:`.recovery`,
:mod:`.squads`, :mod:`.jam` and :mod:`.shape` (energy is :mod:`swarmnav.core.drones`').
:func:`accumulate` and :func:`finalize` compose them; a new family adds its module, its array to
:class:`Accumulators`, a line in each of the two, and its keys to :mod:`.table`, which the docs,
compare, sweeps and the leaderboard read.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from swarmnav.metrics.clearance import finalize_clearance, fold_clearance, new_clearance
from swarmnav.metrics.formation import (
    FORMATION_STEP,
    drone_formation,
    finalize_formation,
    fold_spacing,
    fold_window,
    new_formation,
)
from swarmnav.metrics.jam import drone_jam, finalize_jam, fold_jam, new_jam
from swarmnav.metrics.recovery import finalize_recovery, fold_recovery, new_recovery, note_fault
from swarmnav.metrics.shape import (
    ShapeAccumulator,
    drone_shape,
    finalize_shape,
    fold_shape,
    new_shape,
    squad_shape,
)
from swarmnav.metrics.squads import finalize_squads, fold_squads, new_squads, squad_formed
from swarmnav.metrics.stall import drone_stall, finalize_stall, fold_stall, new_stall


class Accumulators(NamedTuple):
    """Every family's accumulator, folded in every step."""

    clearance: np.ndarray  # (clearance.CELLS,) float64
    stall: np.ndarray  # (N, stall.COLUMNS) float64
    formation_drone: np.ndarray  # (N, formation.DRONE_COLUMNS) float64
    formation: np.ndarray  # (formation.CELLS,) float64: the whole swarm's window
    recovery: np.ndarray  # (recovery.CELLS,) float64
    squad: np.ndarray  # (N,) int64: each drone's squad, 0 .. S - 1
    squads: np.ndarray  # (S, squads.COLUMNS) float64: each squad's window
    jam: np.ndarray  # (N, jam.COLUMNS) float64
    shape: ShapeAccumulator  # each squad's shape error and each follower's slot error


def new_accumulators(n: int, squad: np.ndarray, places: np.ndarray, column: np.ndarray, tolerance: float,
                     shape_band: float | None = None, settle: float = 0.0) -> Accumulators:  # fmt: skip
    """Accumulators for ``n`` drones before the first step; ``squad`` (N,): each drone's squad;
    ``places`` and ``column`` (N, 2): its place in its squad's shape and in its column;
    ``tolerance`` and ``shape_band`` the shape's kept band and ``settle`` the time a reshape may
    take (:func:`.shape.new_shape`)."""
    squad = np.ascontiguousarray(squad, dtype=np.int64)
    drone, cells = new_formation(n)
    return Accumulators(new_clearance(), new_stall(n), drone, cells, new_recovery(), squad, new_squads(squad),
                        new_jam(n), new_shape(squad, places, column, tolerance, shape_band, settle))  # fmt: skip


# ten parameters: the step, the swarm and what this step measured of it, and the accumulators
@njit(cache=True, inline="always")
def accumulate(k, dt, swarm, active, formation, shape, acc, contacts, clearance, error):
    """Fold the state after step ``k`` (time ``k·dt``) of ``swarm`` into ``acc``, with the
    formation's parameters and state (``shape``, a :class:`~swarmnav.core.records.FormationState`),
    the step's ``contacts`` (least clearance, least separation, new
    obstacle and drone contacts) and each drone's ``clearance`` to the nearest obstacle; ``error``
    (drones) is scratch for each follower's distance error this step."""
    fold_clearance(acc.clearance, contacts)
    arrived = swarm.arrived
    for i in range(arrived.shape[0]):
        fold_stall(i, active[i] and not arrived[i], swarm.velocity, acc.stall)
        follower = active[i] and not arrived[i] and swarm.metric_leader[i] >= 0
        fold_jam(i, follower, swarm.velocity, clearance, formation.jam_clearance, acc.jam)
    with_squads = acc.squads.shape[0] > 1
    all_in, any_follower = fold_spacing(swarm, active, formation, with_squads, acc.formation_drone, error,
                                        shape.metric_offset)  # fmt: skip
    fold_shape(k, dt, swarm, active, with_squads, shape, acc.shape)
    fold_recovery(k, dt, all_in, any_follower, acc.recovery)
    if with_squads:
        fold_squads(k, dt, formation.tolerance, acc.squad, acc.squads, acc.formation_drone, error)
    if any_follower:
        fold_window(k, dt, all_in, with_squads, acc.formation_drone, acc.formation, error)


def finalize(acc: Accumulators, dt: float, spacing: float, path_length: np.ndarray, energy: np.ndarray) -> dict:
    """The formation, clearance, recovery, stall and per-drone part of ``metrics.json``."""
    with_squads = acc.squads.shape[0] > 1
    formed = acc.formation[FORMATION_STEP] >= 0
    drones = {}
    for i in range(acc.stall.shape[0]):
        counted = squad_formed(acc.squads, acc.squad[i]) if with_squads else formed
        drones[str(i + 1)] = {
            **drone_formation(acc.formation_drone, i, counted, spacing),
            "path_length_m": float(path_length[i]),
            "energy_J": float(energy[i]),
            **drone_stall(acc.stall, i, dt),
            **drone_jam(acc.jam, i, dt),
            **drone_shape(acc.shape, i),
        }
    return {
        **finalize_formation(acc.formation, dt),
        **finalize_clearance(acc.clearance),
        **finalize_recovery(acc.recovery),
        **finalize_stall(acc.stall, dt),
        **finalize_jam(acc.jam, dt),
        **finalize_shape(acc.shape, dt),
        "per_drone": drones,
        "energy_J": float(energy.sum()),
    }


def squad_metrics(acc: Accumulators, dt: float, per_drone: dict, live: np.ndarray, arrival_step: np.ndarray,
                  arrived: np.ndarray) -> dict:  # fmt: skip
    """``squads`` and ``squad_summary`` of ``metrics.json`` (:func:`.squads.finalize_squads`), each
    squad with its shape's formation time and kept fraction (:func:`.shape.squad_shape`)."""
    out = finalize_squads(acc.squad, acc.squads, dt, per_drone, live, arrival_step, arrived)
    for key, entry in out.get("squads", {}).items():
        shape = squad_shape(acc.shape.squads, int(key) - 1, dt)
        entry.update({k: shape[k] for k in ("shape_formation_time_s", "shape_kept_fraction")})
    return out


__all__ = ["Accumulators", "accumulate", "finalize", "new_accumulators", "note_fault", "squad_metrics"]
