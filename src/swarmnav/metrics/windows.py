"""Measures over the part of a run that compares fairly: while the swarm is formed and flying.

A comparison of distance keeping or energy over whole runs favours a swarm that stops: a queue
that stalls in front of an obstacle keeps its spacing while it hovers until ``duration``, and
spends its energy hovering. So the paper's comparison measures each run over its *window*:

- from ``formation_time_s`` (every follower within ``spacing ± tolerance`` for a second);
- to the end of the run (which is the last arrival when every live drone arrives);
- only the steps in which the swarm is flying: the mean speed of its live drones at least
  :data:`FLYING_SPEED`.

A run *stalled* when it did not arrive and its drones, on average, moved less than
:data:`STALL_DISTANCE` over its last :data:`STALL_TIME` seconds. Stalled runs and runs that never
formed have no window; the reports leave them out of the window's means and say how many.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numba import njit

from swarmnav.core.drones import propulsion_power
from swarmnav.core.recording import dense_frames
from swarmnav.core.records import DroneParams

FLYING_SPEED = 1.0  # m/s
STALL_TIME = 30.0  # s
STALL_DISTANCE = 5.0  # m


def nanmean(values, axis=None):
    """``numpy.nanmean``, NaN where a slice holds no number at all, without numpy's warning: a
    drone gone or a run ended leaves such slices, and they are no news to the reader."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(values, axis=axis)


@dataclass(frozen=True)
class Window:
    """One run over its window (None where the run has none)."""

    start_s: float | None  # formation_time_s
    end_s: float  # the end of the run
    flying_s: float  # time in the window with the swarm flying
    stalled: bool
    spacing_error_m: float | None  # mean |d - spacing| over followers and the window's flying steps
    energy_per_drone_J: float | None  # energy each drone spent in those steps, on average
    energy_per_metre_J: float | None  # that energy over the distance flown in them

    @property
    def usable(self) -> bool:
        return self.spacing_error_m is not None and not self.stalled


def window_of(result) -> Window:
    """The :class:`Window` of a :class:`~swarmnav.core.result.Result` (measured on its trajectory, which
    should be recorded every step for the energy to be exact)."""
    m, scn = result.metrics, result.scenario
    frames = dense_frames(result.trajectory)
    times, x, y, speed = frames.t, frames.x, frames.y, frames.speed
    end = float(times[-1]) if times.size else 0.0
    stalled = _stalled(m, times, x, y)
    start = m["formation_time_s"]
    if start is None or stalled or times.size < 2:
        return Window(start, end, 0.0, stalled, None, None, None)
    size = scn.squad_size
    n = x.shape[1]
    followers = [i for i in range(n) if i % size != 0]
    flying = nanmean(speed, axis=1) >= FLYING_SPEED
    inside = (times >= start - 1e-9) & flying
    if not inside.any() or not followers:
        return Window(start, end, 0.0, stalled, None, None, None)
    gaps = np.hypot(
        x[:, followers] - x[:, [i - 1 for i in followers]], y[:, followers] - y[:, [i - 1 for i in followers]]
    )
    error = np.abs(gaps - scn.formation.spacing)[inside]
    dt = float(np.median(np.diff(times)))
    energy, distance = _energy_in(speed, inside, dt, DroneParams.from_spec(scn.swarm.drone))
    live = np.isfinite(energy)
    per_drone = float(np.mean(energy[live])) if live.any() else None
    per_metre = float(energy[live].sum() / distance[live].sum()) if live.any() and distance[live].sum() > 0 else None
    return Window(start, end, float(inside.sum() * dt), stalled, float(nanmean(error)), per_drone, per_metre)


def _stalled(metrics: dict, times: np.ndarray, x: np.ndarray, y: np.ndarray) -> bool:
    if metrics["all_arrived"] or times.size < 2 or times[-1] - times[0] < STALL_TIME:
        return False
    recent = times >= times[-1] - STALL_TIME
    first = int(np.argmax(recent))
    moved = np.hypot(x[-1] - x[first], y[-1] - y[first])
    return bool(nanmean(moved) < STALL_DISTANCE)


def _energy_in(speed: np.ndarray, inside: np.ndarray, dt: float, drone: DroneParams):
    """Per drone: the energy of the steps marked ``inside`` (the model of docs/energy.md, on the
    recorded speeds), and the distance flown in them."""
    n = speed.shape[1]
    energy = np.full(n, np.nan)
    distance = np.zeros(n)
    for i in range(n):
        v = speed[:, i]
        if not np.isfinite(v[inside]).any():
            continue
        energy[i], distance[i] = _energy(np.nan_to_num(v), inside, dt, drone)
    return energy, distance


@njit(cache=True)
def _energy(speed, inside, dt, drone):
    energy = 0.0
    distance = 0.0
    for k in range(1, speed.shape[0]):
        if not inside[k]:
            continue
        v0 = speed[k - 1]
        v1 = speed[k]
        energy += propulsion_power(v1, drone) * dt + max(0.0, 0.5 * drone.mass * (v1 * v1 - v0 * v0))
        distance += v1 * dt
    return energy, distance
