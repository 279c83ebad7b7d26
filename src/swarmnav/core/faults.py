"""Faults scheduled in a scenario's ``faults`` list, applied by the engine at the start of a step.

- ``lost``: the drone disappears for good (its followers lose their leader).
- ``stuck``: the drone stops where it is and stays there as an obstacle; it no longer flies,
  senses or is tracked by its followers.
- ``sensor_dropout`` (for ``duration``): every range beam returns nothing.
- ``sensor_noise`` (for ``duration``): the range noise becomes ``noise_std``.
- ``comm_loss`` (for ``duration``): neighbour sensing is off, so the drone loses its leader.
"""

from __future__ import annotations

import numpy as np

from swarmnav.codes import (
    ACTIVE,
    EV_FAULT,
    EV_FAULT_END,
    F_COMM_LOSS,
    F_LOST,
    F_SENSOR_DROPOUT,
    F_SENSOR_NOISE,
    F_STUCK,
    FAULT_KINDS,
    LOST,
    STUCK,
)
from swarmnav.core.drones import stop_for_good
from swarmnav.core.events import raise_event
from swarmnav.core.jit import borrowing, compiled_only
from swarmnav.core.records import FaultTable
from swarmnav.scenarios.model import Scenario


def fault_table(scn: Scenario) -> FaultTable:
    """The scenario's faults as a :class:`~swarmnav.core.records.FaultTable`."""
    m = len(scn.faults)
    table = FaultTable(np.zeros(m, np.int64), np.zeros(m, np.int64), np.zeros(m, np.int64), np.zeros(m, np.int64),
                       np.zeros(m))  # fmt: skip
    for q, f in enumerate(scn.faults):
        table.start[q] = int(round(f.time / scn.dt))
        table.drone[q] = f.drone - 1
        table.kind[q] = FAULT_KINDS.index(f.kind)
        table.end[q] = table.start[q] + int(round(f.duration / scn.dt)) if f.duration is not None else table.start[q]
        table.value[q] = f.noise_std if f.noise_std is not None else 0.0
    return table


@compiled_only
def apply_faults(step, faults, swarm, base_noise, events):
    """Set this step's fault state of ``swarm`` (its links, sensors and noise, from ``base_noise``
    where no fault changes it), raising an event as each fault begins and ends; returns whether
    some drone's status changed."""
    status = swarm.status
    changed = False
    for i in range(status.shape[0]):
        swarm.link_up[i] = True
        swarm.sensor_up[i] = True
        swarm.noise_std[i] = base_noise[i]
    for q in range(faults.start.shape[0]):
        i = faults.drone[q]
        kind = faults.kind[q]
        start, end = faults.start[q], faults.end[q]
        if step == start and status[i] != LOST:
            raise_event(events, step, EV_FAULT, i, kind, end - start)
        if kind == F_LOST and step == start and status[i] != LOST:
            status[i] = LOST
            changed = True
        elif kind == F_STUCK and step == start and status[i] == ACTIVE:
            stop_for_good(swarm, i, STUCK)
            changed = True
        elif start <= step < end:
            if kind == F_SENSOR_DROPOUT:
                swarm.sensor_up[i] = False
            elif kind == F_SENSOR_NOISE:
                swarm.noise_std[i] = faults.value[q]
            elif kind == F_COMM_LOSS:
                swarm.link_up[i] = False
        elif step == end and end > start and status[i] == ACTIVE:
            raise_event(events, step, EV_FAULT_END, i, kind, 0.0)
    return changed


@compiled_only
def queue_links(swarm, fleet, formation, shape):
    """Recompute, after a status change, whom each drone tracks and whom the metrics measure
    it against: the nearest active drone ahead of it in its squad's shape. Without ``reattach``
    (the paper's fail-safe) a drone keeps tracking its original leader, which it will simply not
    see. Then the offsets of ``shape`` (a :class:`~swarmnav.core.records.FormationState`) from
    them: in a queue (``closes_up``) ``spacing`` behind whichever drone, else the difference of
    the two drones' places, so that a shape keeps the hole of a drone lost."""
    status = swarm.status
    designated = fleet.designated
    for i in range(status.shape[0]):
        j = designated[i]
        while j >= 0 and status[j] != ACTIVE:
            j = designated[j]
        swarm.metric_leader[i] = j
        swarm.followed[i] = j if formation.reattach else designated[i]
    shape_offsets(swarm, fleet, formation, shape)


@borrowing
def shape_offsets(swarm, fleet, formation, shape):
    """Each drone's offsets (:class:`~swarmnav.core.records.FormationState`) from the drone it
    follows and from its metric leader."""
    places, column = fleet.places, fleet.column
    for i in range(swarm.followed.shape[0]):
        j = swarm.followed[i]
        m = swarm.metric_leader[i]
        for c in range(2):
            if formation.closes_up:
                queue = -formation.spacing if c == 0 else 0.0
                shape.place_offset[i, c] = queue if j >= 0 else 0.0
                shape.column_offset[i, c] = queue if j >= 0 else 0.0
                shape.metric_offset[i, c] = queue if m >= 0 else 0.0
            else:
                shape.place_offset[i, c] = places[i, c] - places[j, c] if j >= 0 else 0.0
                shape.column_offset[i, c] = column[i, c] - column[j, c] if j >= 0 else 0.0
                shape.metric_offset[i, c] = places[i, c] - places[m, c] if m >= 0 else 0.0
            shape.slot_offset[i, c] = shape.place_offset[i, c]
