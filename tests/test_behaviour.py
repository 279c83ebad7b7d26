"""What the simulator and the controllers must do, each stated as the rule it checks: sensing,
contacts, energy, the formation measure, the slot tracker and Algorithm 1's switch. Small worlds
and constructed observations, with the defaults, so that a deliberate bug fails a test here
(benchmarks/mutants.py) and not only the golden digests."""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.codes import MODES
from swarmnav.controllers.coaware.decision import Coaware, CoawareParams
from swarmnav.controllers.shared.slots import Slot, preferred_velocity, slot_behind
from swarmnav.core.drones import propulsion_power
from swarmnav.core.records import DroneParams
from swarmnav.scenarios.model import Scenario
from swarmnav.testing import decide, observation, obstacles_from, scan, score_trajectory

DEFAULTS = CoawareParams()


class Recorder(swarmnav.PerDroneController):
    """Flies each drone at a fixed velocity and keeps every observation it is given."""

    name = "recorder"

    def __init__(self, velocities):
        super().__init__()
        self.velocities = velocities
        self.seen: list = []

    def act_one(self, o):
        self.seen.append(o)
        i = len(self.seen) % len(self.velocities)
        return swarmnav.Command(self.velocities[i - 1], "self_lead")


def fly(overrides, velocities, controller=None) -> list:
    """The observations of ``Recorder`` drones in the ``open`` world with ``overrides``."""
    recorder = controller or Recorder(velocities)
    swarmnav.simulate(swarmnav.load_scenario("open", overrides), controller=recorder)
    return recorder.seen


# --- sensing --------------------------------------------------------------------------------


def test_noisy_returns_stay_within_the_sensors_range():
    # docs/method.md, sensors: a return pushed past the range by its noise is lost; none is negative
    seen = fly(["swarm.count=1", "swarm.positions=[[100, 250]]", "duration=10",
                "obstacles=[{rectangle: {center: [144.7, 250], size: [10, 200]}}]",  # its face 39.7 m ahead
                "sensors.obstacle.noise_std=0.5", "sensors.obstacle.beams=5", "sensors.obstacle.fov=10"],
               [(0.0, 0.0)])  # fmt: skip
    ranges = np.array([o.ranges for o in seen])
    finite = ranges[np.isfinite(ranges)]
    assert finite.size and finite.max() <= 40.0 and finite.min() >= 0.0
    # 0.3 m short of the range, noise of 0.5 m pushes about 27 % past it (1 - Phi(0.6))
    assert np.isinf(ranges).mean() == pytest.approx(0.27, abs=0.06)


def test_a_drone_at_the_worlds_edge_sees_an_obstacle_there():
    # the range sensor sees every obstacle within its range, also in the grid's last row and column
    world = obstacles_from(circles=[(990.0, 0.0, 5.0), (0.0, 990.0, 5.0)], extent=1000.0, cell=40.0)
    assert scan((970.0, 0.0), 0.0, world)[15] == pytest.approx(15.0)
    assert scan((0.0, 970.0), 90.0, world)[15] == pytest.approx(15.0)


def test_the_leader_is_heard_relative_to_the_follower_and_only_within_range():
    # docs/method.md, neighbour sensing: the followed drone's position and velocity relative to the
    # observer, while it is within sensors.neighbour.range
    base = ["swarm.count=2", "duration=3", "sensors.neighbour.range=50"]
    near = fly([*base, "swarm.positions=[[100, 250], [70, 250]]"], [(5.0, 0.0), (2.0, 3.0)])
    leader, follower = near[-2], near[-1]  # the last step's, drone 1's first
    assert follower.leader_visible, "the follower 30 m behind hears its leader"
    assert np.array_equal(follower.leader_position, leader.position - follower.position)
    assert np.array_equal(follower.leader_velocity, leader.velocity - follower.velocity)
    assert follower.leader_heading == leader.heading
    assert leader.velocity == pytest.approx((5.0, 0.0)) and follower.velocity == pytest.approx((2.0, 3.0))
    far = fly([*base, "swarm.positions=[[100, 250], [40, 250]]"], [(0.0, 0.0), (0.0, 0.0)])
    assert not any(o.leader_visible for o in far), "60 m away, beyond the 50 m range, it is not heard"


# --- contacts and energy --------------------------------------------------------------------


@pytest.mark.parametrize(("centre_gap", "contacts"), [(0.1, 1), (0.24, 1), (0.3, 0)])
def test_an_obstacle_contact_is_the_body_touching_it(centre_gap, contacts):
    # docs/outputs.md, obstacle_collisions: a contact begins when the drone's body (width 0.5 m)
    # meets the obstacle, its centre still outside
    x = np.linspace(0.0, 40.0, 81)
    y = np.full_like(x, 10.0 + 5.0 + centre_gap)  # past a circle of radius 5 at (20, 10)
    path = np.stack([x, y], axis=-1)[:, None, :]
    m = score_trajectory(path, 0.05, 12.0, 1.5, [-1], obstacles=obstacles_from(circles=[(20.0, 10.0, 5.0)]))
    assert m["obstacle_collisions"] == contacts
    assert m["min_obstacle_clearance_m"] == pytest.approx(centre_gap - 0.25, abs=1e-9)


def test_power_has_the_published_best_endurance_and_range_speeds():
    # Zeng, Xu and Zhang (2019), with their parameters (our defaults): the power is least near
    # 10.2 m/s (maximum endurance) and the energy per metre near 18.3 m/s (maximum range)
    spec = Scenario(name="p", destination=(1, 1)).swarm.drone.power
    power = DroneParams(*([0.0] * 5), *(float(getattr(spec, k)) for k in ("P0", "Pi", "U_tip", "v0", "d0", "rho",
                                                                          "s", "A")), 1.0, False)  # fmt: skip
    v = np.linspace(1.0, 30.0, 2901)
    p = np.array([propulsion_power(x, power) for x in v])
    assert p[0] < propulsion_power(0.0, power) + 1.0 and propulsion_power(0.0, power) == pytest.approx(79.86 + 88.63)
    assert v[np.argmin(p)] == pytest.approx(10.2, abs=0.4)
    assert v[np.argmin(p / v)] == pytest.approx(18.3, abs=0.5)


# --- the formation measure ------------------------------------------------------------------


@pytest.mark.parametrize(("gap", "formed"), [(12.0, True), (13.4, True), (10.6, True), (14.0, False), (10.0, False)])
def test_formation_is_within_the_spacing_plus_or_minus_the_tolerance(gap, formed):
    # docs/outputs.md, formation_time_s: every follower within spacing ± tolerance for a second;
    # too close is out of formation as much as too far
    x = np.linspace(0.0, 50.0, 101)
    path = np.stack([np.stack([x + gap, x], axis=-1), np.stack([x, x], axis=-1)], axis=1) * [1.0, 0.0]
    m = score_trajectory(path, 0.05, 12.0, 1.5, [-1, 0])
    assert (m["formation_time_s"] is not None) == formed


# --- the slot tracker -----------------------------------------------------------------------


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, 200.0, -45.0])
def test_the_slot_is_the_spacing_behind_the_leader_along_its_heading(heading_deg):
    # docs/method.md: the slot is `spacing` behind the leader along the leader's heading
    h = math.radians(heading_deg)
    x, y = slot_behind(100.0, 50.0, h, 12.0, 0.0)
    assert (x, y) == pytest.approx((100.0 - 12.0 * math.cos(h), 50.0 - 12.0 * math.sin(h)))
    left = slot_behind(100.0, 50.0, h, 12.0, 3.0)
    assert (left[0] - x, left[1] - y) == pytest.approx((-3.0 * math.sin(h), 3.0 * math.cos(h)))


def test_a_follower_in_its_slot_flies_its_leaders_velocity():
    # controllers/shared/slots.py: the preferred velocity is v_leader + k (target - p)
    slot = Slot(112.0, 50.0, 6.0, 1.0, math.hypot(6, 1), 0.0, 100.0, 50.0, 100.0, 50.0)
    assert preferred_velocity(100.0, 50.0, slot, 0.8, 20.0) == pytest.approx((6.0, 1.0))
    assert preferred_velocity(98.0, 50.0, slot, 0.8, 20.0) == pytest.approx((6.0 + 1.6, 1.0))
    capped = np.multiply((7.6, 1.0), 3.0 / math.hypot(7.6, 1.0))
    assert preferred_velocity(98.0, 50.0, slot, 0.8, 3.0) == pytest.approx(capped)


@pytest.mark.parametrize("controller", ["direct", "coaware"])
def test_a_follower_takes_its_slot_behind_a_leader_in_open_air(controller):
    # Algorithm 2: a follower spawned off its slot reaches it and keeps it, spacing behind its
    # leader along the leader's heading
    scn = swarmnav.load_scenario("open", ["swarm.count=2", "swarm.positions=[[100, 250], [80, 240]]", "duration=40"])
    result = swarmnav.simulate(scn, controller=controller, seed=0)
    t, x, y, h = (result.trajectory.column(c).to_numpy() for c in ("t", "x", "y", "heading"))
    (lx, fx), (ly, fy), (lh, _) = x[t == t.max()], y[t == t.max()], h[t == t.max()]  # drone 1 first
    behind = (lx - fx) * math.cos(lh) + (ly - fy) * math.sin(lh)
    aside = -(lx - fx) * math.sin(lh) + (ly - fy) * math.cos(lh)
    assert behind == pytest.approx(12.0, abs=1.5) and abs(aside) < 1.5
    assert result.metrics["formation_time_s"] is not None and result.metrics["formation_time_s"] < 20.0


# --- Algorithm 1's switch -------------------------------------------------------------------


def post_at(distance: float) -> np.ndarray:
    """The returns of a drone at (100, 100) facing east with a 1 m post ``distance`` m ahead of it."""
    return scan((100, 100), 0, obstacles_from(circles=[(100 + distance + 1.0, 100, 1.0)]))


@pytest.mark.parametrize(("distance", "mode"), [(11.5, "avoidance"), (12.5, "collision_aware")])
def test_collision_avoidance_begins_as_soon_as_a_return_is_within_the_collision_radius(distance, mode):
    # Algorithm 1, lines 5-7: E_collision = R_c - D_obstacle; collision avoidance while it is positive
    obs = observation((100, 100), 0, (600, 100), post_at(distance), velocity=(4, 0))
    assert decide(Coaware(), obs)[1] == mode


def test_avoidance_is_left_and_entered_again_step_by_step():
    # Algorithm 1, lines 6-13: the mode follows E_collision's sign at every step; neither leaving
    # nor entering avoidance waits
    controller = Coaware()
    first = observation((100, 100), 0, (600, 100), post_at(11.0), velocity=(4, 0))
    controller.reset(1, first.config)

    def mode_at(distance, t):
        commands = controller.act(observation((100, 100), 0, (600, 100), post_at(distance), velocity=(4, 0), t=t))
        return MODES[int(commands.mode[0])]

    assert mode_at(11.0, 0.0) == "avoidance"
    assert mode_at(12.5, 0.05) == "collision_aware"
    assert mode_at(11.5, 0.10) == "avoidance"
