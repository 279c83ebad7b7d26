"""The kinematic model's limits and the energy model."""

import math

import numpy as np
import pytest

from swarmnav.core.drones import DroneParams, initial_headings, integrate, propulsion_power
from swarmnav.core.records import SwarmState
from swarmnav.scenarios.model import DroneSpec


def step(command, heading=0.0, speed=0.0, steps=1, dt=0.05, **spec):
    p = DroneParams.from_spec(DroneSpec(**spec))
    zeros, flags, codes = np.zeros(1), np.zeros(1, np.bool_), np.zeros(1, np.int64)
    swarm = SwarmState(np.zeros((1, 2)), np.array([[speed * math.cos(heading), speed * math.sin(heading)]]),
                       np.array([heading]), np.array([speed]), codes, np.zeros(1), np.zeros(1), flags, codes, codes,
                       flags, codes, codes, flags, flags, zeros)  # fmt: skip
    for _ in range(steps):
        integrate(dt, np.array([command], dtype=float), np.array([True]), swarm, p, np.zeros(2))
    return swarm.position[0], swarm.velocity[0], swarm.heading[0], swarm.speed[0], swarm.energy[0], swarm.path_length[0]


def test_acceleration_is_limited():
    _, _, _, speed, _, _ = step((100.0, 0.0), steps=10, max_accel=4.0)
    assert speed == pytest.approx(4.0 * 0.5)


def test_speed_is_capped():
    _, vel, _, speed, _, _ = step((100.0, 0.0), steps=400, max_speed=14.0)
    assert speed == pytest.approx(14.0)
    assert np.hypot(*vel) == pytest.approx(14.0)


def test_turn_rate_is_limited_and_reversal_stops_first():
    _, _, heading, speed, _, _ = step((0.0, 5.0), heading=0.0, speed=5.0, steps=4, max_turn_rate=90.0)
    assert heading == pytest.approx(math.radians(4 * 90 * 0.05))
    # told to go backwards: the drone brakes instead of flying on at speed
    _, _, _, speed, _, _ = step((-5.0, 0.0), heading=0.0, speed=5.0, steps=1)
    assert speed == pytest.approx(5.0 - 4.0 * 0.05)


def test_hover_power_and_energy():
    # at V = 0: P0 + Pi (docs/energy.md)
    assert propulsion_power(0.0, DroneParams.from_spec(DroneSpec())) == pytest.approx(79.86 + 88.63)
    _, _, _, _, energy, _ = step((0.0, 0.0), steps=20)
    assert energy == pytest.approx((79.86 + 88.63) * 1.0)


def test_energy_includes_work_of_acceleration():
    _, _, _, speed, energy, path = step(
        (100.0, 0.0), steps=1, max_accel=4.0, power={"P0": 0, "Pi": 0, "d0": 0, "mass": 2.0}
    )
    assert energy == pytest.approx(0.5 * 2.0 * speed**2)
    assert path == pytest.approx(speed * 0.05)


def test_initial_headings_are_the_c_librarys_atan2_bit_for_bit():
    # numpy's own arctan2 differs in the last bit between CPUs with AVX-512 and without; the C
    # library's is the same on both, so a run starts the same wherever it runs
    rng = np.random.default_rng(7)
    spawn, destination = rng.uniform(-500, 500, (1000, 2)), rng.uniform(-500, 500, (1000, 2))
    got = initial_headings(spawn, destination)
    want = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(spawn, destination, strict=True)]
    assert got.dtype == np.float64 and got.tolist() == want
    assert initial_headings(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
