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

from swarmnav.drones import ACTIVE, LOST, STUCK
from swarmnav.geometry import borrowing
from swarmnav.scenarios.model import Scenario

FAULT_KINDS = ("lost", "sensor_dropout", "sensor_noise", "comm_loss", "stuck")
F_LOST, F_SENSOR_DROPOUT, F_SENSOR_NOISE, F_COMM_LOSS, F_STUCK = range(len(FAULT_KINDS))

EV_FAULT = 1
EV_FAULT_END = 6


def fault_table(scn: Scenario) -> tuple[np.ndarray, ...]:
    """Faults as arrays: start step, drone index, kind code, end step (exclusive), value."""
    m = len(scn.faults)
    start = np.zeros(m, np.int64)
    drone = np.zeros(m, np.int64)
    kind = np.zeros(m, np.int64)
    end = np.zeros(m, np.int64)
    value = np.zeros(m)
    for q, f in enumerate(scn.faults):
        start[q] = int(round(f.time / scn.dt))
        drone[q] = f.drone - 1
        kind[q] = FAULT_KINDS.index(f.kind)
        end[q] = start[q] + int(round(f.duration / scn.dt)) if f.duration is not None else start[q]
        value[q] = f.noise_std if f.noise_std is not None else 0.0
    return start, drone, kind, end, value


@borrowing
def apply_faults(
    step,
    f_start,
    f_drone,
    f_kind,
    f_end,
    f_value,
    status,
    link_up,
    sensor_up,
    noise_std,
    base_noise,
    vel,
    speed,
    ev_step,
    ev_kind,
    ev_drone,
    ev_other,
    ev_value,
    ev_count,
):
    """Set this step's fault state; returns True when some drone's status changed."""
    changed = False
    for i in range(status.shape[0]):
        link_up[i] = True
        sensor_up[i] = True
        noise_std[i] = base_noise[i]
    for q in range(f_start.shape[0]):
        i = f_drone[q]
        kind = f_kind[q]
        if step == f_start[q] and status[i] != LOST:
            e = ev_count[0]
            if e < ev_step.shape[0]:
                ev_step[e] = step
                ev_kind[e] = EV_FAULT
                ev_drone[e] = i
                ev_other[e] = kind
                ev_value[e] = f_end[q] - f_start[q]
            ev_count[0] = e + 1
        if kind == F_LOST and step == f_start[q] and status[i] != LOST:
            status[i] = LOST
            changed = True
        elif kind == F_STUCK and step == f_start[q] and status[i] == ACTIVE:
            status[i] = STUCK
            vel[i, 0] = 0.0
            vel[i, 1] = 0.0
            speed[i] = 0.0
            changed = True
        elif f_start[q] <= step < f_end[q]:
            if kind == F_SENSOR_DROPOUT:
                sensor_up[i] = False
            elif kind == F_SENSOR_NOISE:
                noise_std[i] = f_value[q]
            elif kind == F_COMM_LOSS:
                link_up[i] = False
        elif step == f_end[q] and f_end[q] > f_start[q] and status[i] == ACTIVE:
            e = ev_count[0]
            if e < ev_step.shape[0]:
                ev_step[e] = step
                ev_kind[e] = EV_FAULT_END
                ev_drone[e] = i
                ev_other[e] = kind
                ev_value[e] = 0.0
            ev_count[0] = e + 1
    return changed


@borrowing
def queue_links(status, designated, reattach, followed, metric_leader):
    """Recompute, after a status change, whom each drone tracks and whom the metrics measure
    it against: the nearest active drone ahead in its queue. Without ``reattach`` (the paper's
    fail-safe) a drone keeps tracking its original leader, which it will simply not see."""
    n = status.shape[0]
    for i in range(n):
        j = designated[i]
        while j >= 0 and status[j] != ACTIVE:
            j = designated[j]
        metric_leader[i] = j
        followed[i] = j if reattach else designated[i]
