"""What a learning drone observes: the fields a controller sees (:class:`~swarmnav.core.records.Observations`),
one row of float32 per drone, in a documented order (docs/envs.md, Observations)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from swarmnav.core.jit import borrowing


class ObservationField(NamedTuple):
    """One field of a drone's observation row: ``size`` floats from ``start``."""

    name: str
    start: int
    size: int
    unit: str
    low: float
    high: float
    meaning: str


def observation_fields(beams: int, neighbours: int, sensor_range: float) -> tuple[ObservationField, ...]:
    """The fields of a row, in order, for ``beams`` beams of ``sensor_range`` and ``neighbours`` heard."""
    inf = math.inf
    spec = (
        ("position", 2, "m", -inf, inf, "its GPS position (x, y)"),
        ("velocity", 2, "m/s", -inf, inf, "its GPS velocity (x, y)"),
        ("heading", 2, "", -1.0, 1.0, "the cosine and sine of its heading"),
        ("to_destination", 2, "m", -inf, inf, "its destination less its position"),
        ("leader_heard", 1, "", 0.0, 1.0, "1 while the drone it follows is heard, else 0 (the leader fields 0)"),
        ("leader_position", 2, "m", -inf, inf, "the drone it follows, relative to it"),
        ("leader_velocity", 2, "m/s", -inf, inf, "that drone's velocity less its own"),
        ("leader_heading", 2, "", -1.0, 1.0, "the cosine and sine of that drone's heading"),
        ("slot", 2, "m", -inf, inf, "its slot (forward, left) from that drone, in that drone's frame"),
        ("ranges", beams, "m", 0.0, sensor_range, "the beam returns, rightmost first; the range where nothing is hit"),
        ("neighbours", 5 * neighbours, "", -inf, inf,
         "per drone heard, nearest first: 1, its position and velocity relative to it; 0s after the last"),
    )  # fmt: skip
    fields, start = [], 0
    for name, size, unit, low, high, meaning in spec:
        fields.append(ObservationField(name, start, size, unit, low, high, meaning))
        start += size
    return tuple(fields)


def row_size(fields: tuple[ObservationField, ...]) -> int:
    """Floats in a drone's observation row of these fields."""
    return fields[-1].start + fields[-1].size


def bounds(fields: tuple[ObservationField, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The row's lower and upper bounds, float32."""
    size = row_size(fields)
    low, high = np.empty(size, np.float32), np.empty(size, np.float32)
    for f in fields:
        low[f.start : f.start + f.size] = f.low
        high[f.start : f.start + f.size] = f.high
    return low, high


def split_row(fields: tuple[ObservationField, ...], row: np.ndarray, neighbours: int) -> dict[str, np.ndarray]:
    """A row (or rows, ``(..., size)``) as a dict of its fields (the neighbours as ``(..., K, 5)``)."""
    out = {}
    for f in fields:
        part = row[..., f.start : f.start + f.size]
        out[f.name] = part.reshape(*part.shape[:-1], neighbours, 5) if f.name == "neighbours" else part
    return out


@borrowing
def write_row(system, state, i, k_max, out):
    """Drone ``i``'s observation row into ``out`` (float32), as :func:`observation_fields` orders it."""
    swarm, sensed, config = state.swarm, state.sensed, system.config
    px, py = swarm.position[i, 0], swarm.position[i, 1]
    out[0] = px
    out[1] = py
    out[2] = swarm.velocity[i, 0]
    out[3] = swarm.velocity[i, 1]
    out[4] = math.cos(swarm.heading[i])
    out[5] = math.sin(swarm.heading[i])
    out[6] = system.fleet.destination[i, 0] - px
    out[7] = system.fleet.destination[i, 1] - py
    if sensed.leader_visible[i]:
        out[8] = 1.0
        out[9] = sensed.leader_position[i, 0]
        out[10] = sensed.leader_position[i, 1]
        out[11] = sensed.leader_velocity[i, 0]
        out[12] = sensed.leader_velocity[i, 1]
        out[13] = math.cos(sensed.leader_heading[i])
        out[14] = math.sin(sensed.leader_heading[i])
    else:
        for c in range(8, 15):
            out[c] = 0.0
    out[15] = state.formation.slot_offset[i, 0]
    out[16] = state.formation.slot_offset[i, 1]
    ranges = sensed.ranges
    beams = ranges.shape[1]
    for b in range(beams):
        r = ranges[i, b]
        out[17 + b] = r if r < config.sensor_range else config.sensor_range  # inf, or a noisy return past the range
    base = 17 + beams
    heard = min(sensed.neighbour_count[i], k_max)
    for k in range(k_max):
        c = base + 5 * k
        if k < heard:
            out[c] = 1.0
            out[c + 1] = sensed.neighbour_position[i, k, 0]
            out[c + 2] = sensed.neighbour_position[i, k, 1]
            out[c + 3] = sensed.neighbour_velocity[i, k, 0]
            out[c + 4] = sensed.neighbour_velocity[i, k, 1]
        else:
            for q in range(5):
                out[c + q] = 0.0
