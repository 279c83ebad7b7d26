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
                       flags, codes, codes, flags, flags, zeros, np.zeros((1, 2)))  # fmt: skip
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


# --- the multirotor (DroneSpec.dynamics == "multirotor", core/drones.py) --------------------------


def fly(command, steps, wind=(0.0, 0.0), dt=0.05, **multirotor):
    """A multirotor at rest given ``command`` for ``steps``: its tilt acceleration and velocity each step."""
    from swarmnav.scenarios.model import Multirotor

    p = DroneParams.from_spec(DroneSpec(dynamics="multirotor", multirotor=Multirotor(**multirotor)))
    zeros, flags, codes = np.zeros(1), np.zeros(1, np.bool_), np.zeros(1, np.int64)
    swarm = SwarmState(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1), np.zeros(1), codes, np.zeros(1), np.zeros(1),
                       flags, codes, codes, flags, codes, codes, flags, flags, zeros, np.zeros((1, 2)))  # fmt: skip
    tilt, velocity = [], []
    for _ in range(steps):
        integrate(dt, np.array([command], dtype=float), np.array([True]), swarm, p, np.array([*wind, 0.0, 0.0]))
        tilt.append(swarm.tilt[0].copy())
        velocity.append(swarm.velocity[0].copy())
    return np.array(tilt), np.array(velocity), swarm


def swarm_params():
    from swarmnav.scenarios.model import Multirotor

    return DroneParams.from_spec(DroneSpec(dynamics="multirotor", multirotor=Multirotor()))


def test_the_tilt_answers_in_first_order_with_its_time_constant_and_gain():
    # a command far away saturates the velocity loop at g tan(max_tilt): the tilt then rises as
    # gain * a_max * (1 - exp(-t / tau)), and tau is recovered from the trace
    dt = 0.01
    tilt, _, _ = fly((14.0, 0.0), 100, dt=dt)
    a_max = 9.81 * math.tan(math.radians(25.0))
    t = dt * np.arange(1, 101)
    assert tilt[:, 0] == pytest.approx(0.75 * a_max * (1.0 - np.exp(-t / 0.257)), rel=1e-9)
    k = np.argmax(tilt[:, 0] >= 0.75 * a_max * (1.0 - math.exp(-1.0)))
    assert t[k] == pytest.approx(0.257, abs=dt)
    assert np.abs(tilt[:, 1]).max() == 0.0


def test_the_velocity_settles_on_the_command_and_stays_within_the_tilt():
    # a proportional loop against drag settles at k_v k / (k_v k + k_D) of the command (0.993)
    tilt, velocity, swarm = fly((6.0, -3.0), 600)
    held = 2.0 * 0.75 / (2.0 * 0.75 + 0.01)
    assert velocity[-1] == pytest.approx((6.0 * held, -3.0 * held), rel=1e-6)
    assert np.hypot(*tilt.T).max() <= 0.75 * 9.81 * math.tan(math.radians(25.0)) + 1e-12
    assert swarm.speed[0] == pytest.approx(math.hypot(6.0, -3.0) * held, rel=1e-6)
    assert swarm.heading[0] == pytest.approx(math.atan2(-3.0, 6.0), abs=1e-3)  # it faces where it flies


def test_a_multirotor_turns_before_it_flies_where_its_sensor_does_not_look():
    # at rest facing east, told to fly west: it turns at max_turn_rate first (the range sensor
    # looks along the heading), flies only the command's share its nose can see, then goes west
    _, velocity, swarm = fly((-5.0, 0.0), 600)
    heading = math.atan2(swarm.velocity[0, 1], swarm.velocity[0, 0])
    assert velocity[:19, 0].max() <= 0.0 and velocity[:19, 0].min() == 0.0  # nothing before 90 degrees of turn
    assert abs(abs(heading) - math.pi) < 1e-3 and abs(abs(swarm.heading[0]) - math.pi) < 1e-3
    assert velocity[-1, 0] == pytest.approx(-5.0 * 2.0 * 0.75 / (2.0 * 0.75 + 0.01), rel=1e-6)


def test_a_moving_multirotor_brakes_for_a_command_its_nose_does_not_face():
    # flying east at speed, told to fly north: the heading follows the ground velocity, so the
    # drone brakes along its way and turns as it slows, never sliding on beside a nose turned away
    _, velocity, swarm = fly((8.0, 0.0), 400)
    heading, velocity = [], []
    for _ in range(200):
        integrate(0.05, np.array([(0.0, 8.0)]), np.array([True]), swarm, swarm_params(), np.zeros(4))
        velocity.append(swarm.velocity[0].copy())
        heading.append(swarm.heading[0])
    velocity = np.array(velocity)
    moving = np.hypot(*velocity.T) > 0.3
    off = np.abs(np.angle(np.exp(1j * (np.arctan2(velocity[:, 1], velocity[:, 0]) - np.array(heading)))))
    assert off[moving].max() < 0.5 * math.pi  # within a 180-degree sensor's view
    stopped = np.argmax(velocity[:, 0] < 0.05)
    assert stopped > 0 and np.all(np.diff(velocity[: stopped + 1, 0]) < 0.0)  # it brakes along its way
    assert velocity[-1] == pytest.approx((0.0, 8.0 * 2.0 * 0.75 / (2.0 * 0.75 + 0.01)), abs=1e-3)


def test_the_wind_acts_through_drag_and_the_velocity_loop_holds_against_it():
    # hovering in a steady wind w, drag k_D and loop gain k_v k leave a drift of k_D w / (k_v k + k_D)
    for drag in (0.01, 0.3):
        _, velocity, _ = fly((0.0, 0.0), 2000, wind=(5.0, 0.0), drag=drag)
        assert velocity[-1, 0] == pytest.approx(drag * 5.0 / (2.0 * 0.75 + drag), rel=1e-6)


def test_a_multirotor_pays_for_its_airspeed_and_the_thrust_it_tilts():
    power = DroneParams.from_spec(DroneSpec())
    _, _, hovering = fly((0.0, 0.0), 100)
    assert hovering.energy[0] == pytest.approx(propulsion_power(0.0, power) * 5.0)
    # holding still in a 6 m/s wind is flying at 6 m/s of airspeed
    _, velocity, windy = fly((0.0, 0.0), 100, wind=(6.0, 0.0))
    air = np.hypot(velocity[:, 0] - 6.0, velocity[:, 1])
    assert windy.energy[0] == pytest.approx(sum(propulsion_power(v, power) for v in air) * 0.05, rel=1e-3)
    # accelerating, the tilt's extra thrust costs more than the airspeed alone would
    _, velocity, accelerating = fly((8.0, 0.0), 100)
    at_airspeed = sum(propulsion_power(v, power) for v in np.hypot(*velocity.T)) * 0.05
    assert accelerating.energy[0] > 1.01 * at_airspeed


def test_a_multirotors_controller_brakes_by_what_its_tilt_gives():
    import swarmnav
    from swarmnav.core.records import DroneConfig

    kinematic = DroneConfig.from_scenario(swarmnav.load_scenario("paper"))
    multirotor = DroneConfig.from_scenario(swarmnav.load_scenario("paper", ["swarm.drone.dynamics=multirotor"]))
    assert kinematic.max_accel == 4.0
    assert multirotor.max_accel == pytest.approx(0.75 * 9.81 * math.tan(math.radians(25.0)))
    _, velocity, _ = fly((14.0, 0.0), 2000)
    assert np.diff(velocity[:, 0]).max() / 0.05 <= multirotor.max_accel + 1e-9  # never faster than that
