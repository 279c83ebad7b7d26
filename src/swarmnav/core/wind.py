"""Wind: a steady velocity and Dryden gusts, the same over the whole arena (docs/method.md, Wind).

The gusts are the Dryden form of MIL-F-8785C for each horizontal component, ``u`` along the mean
wind and ``v`` across it (with no mean wind, along x and y): a first-order filter of white noise
with intensity ``σ`` and length scale ``L``, seen at the speed ``V`` of the air past a drone,

    H(s) = σ sqrt(2 L / (π V)) / (1 + (L / V) s),

whose exact discrete form over a step ``dt`` is ``g ← a g + σ sqrt(1 - a²) η``, ``a = exp(-V dt / L)``:
variance ``σ²`` and autocorrelation ``exp(-V τ / L)`` at every step size. (The lateral component of
MIL-F-8785C has a second-order filter; this one keeps its variance and length scale, not the
shape of its spectrum.) ``η`` is keyed on the run's seed and the step (sensors.range.hash_normal),
so the same seed blows the same gusts, compiled or not. ``V`` is the cruise speed plus the mean
wind speed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from swarmnav.core.jit import borrowing
from swarmnav.sensors.range import hash_normal

GUST_STREAM = 1 << 20  # the noise's index, apart from every drone's beams


class WindParams(NamedTuple):
    """The scenario's wind (Scenario.wind)."""

    steady_x: float  # m/s
    steady_y: float  # m/s
    sigma: float  # m/s, the gusts' intensity (0: none)
    length: float  # m, their length scale L
    airspeed: float  # m/s, V
    seed: int  # the run's


def wind_params(scn, seed: int) -> WindParams:
    w = scn.wind
    speed = math.hypot(*w.velocity)
    return WindParams(float(w.velocity[0]), float(w.velocity[1]), float(w.gusts.intensity),
                      float(w.gusts.length_scale), float(scn.swarm.drone.cruise_speed + speed), int(seed))  # fmt: skip


def new_wind(params: WindParams) -> np.ndarray:
    """The wind before the first step: (x, y, u, v), m/s; the gusts drawn from their stationary spread."""
    wind = np.zeros(4)
    if params.sigma > 0.0:
        wind[2] = params.sigma * hash_normal(params.seed, 0, 1, GUST_STREAM)  # drone 1: apart from step 0's
        wind[3] = params.sigma * hash_normal(params.seed, 0, 1, GUST_STREAM + 1)
    blow_along(params, wind)
    return wind


@borrowing
def blow(step, dt, params, wind):
    """One step of the gusts (``wind[2:]``), then the wind of this step (``wind[:2]``)."""
    if params.sigma > 0.0:
        a = math.exp(-params.airspeed * dt / params.length)
        spread = params.sigma * math.sqrt(1.0 - a * a)
        wind[2] = a * wind[2] + spread * hash_normal(params.seed, step, 0, GUST_STREAM)
        wind[3] = a * wind[3] + spread * hash_normal(params.seed, step, 0, GUST_STREAM + 1)
    blow_along(params, wind)


@borrowing
def blow_along(params, wind):
    """``wind[:2]``: the steady wind plus the gusts, ``u`` along it and ``v`` to its left."""
    speed = math.sqrt(params.steady_x * params.steady_x + params.steady_y * params.steady_y)
    ux, uy = (params.steady_x / speed, params.steady_y / speed) if speed > 0.0 else (1.0, 0.0)
    wind[0] = params.steady_x + wind[2] * ux - wind[3] * uy
    wind[1] = params.steady_y + wind[2] * uy + wind[3] * ux
