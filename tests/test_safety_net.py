"""The safety net: over many worlds, ``coaware`` touches nothing and every live drone arrives, and the
faithful ``coaware-literal`` does so on the paper's own scene. Seeds are ranges, not picks."""

from __future__ import annotations

import pytest

import swarmnav
from swarmnav.experiments.stress import stress_world


def live_drones(scn) -> int:
    """Drones that can still arrive: all but those a fault takes out of the run."""
    gone = {f.drone for f in scn.faults if f.kind in ("lost", "stuck")}
    return scn.swarm.count - len(gone)


def assert_safe_and_arrived(scn, controller: str, seed: int) -> None:
    m = swarmnav.simulate(scn, controller=controller, seed=seed).metrics
    assert m["status"] == "completed"
    assert (m["obstacle_collisions"], m["drone_collisions"]) == (0, 0)
    assert m["arrived"] == live_drones(scn), f"{m['arrived']} of {live_drones(scn)} live drones arrived"
    assert m["min_obstacle_clearance_m"] is None or m["min_obstacle_clearance_m"] > 0.0


@pytest.mark.parametrize("seed", range(5))
def test_coaware_crosses_the_crossing_world_without_contact(seed):
    assert_safe_and_arrived(swarmnav.load_scenario("crossing"), "coaware", seed)


@pytest.mark.parametrize("seed", range(3))
def test_coaware_flies_a_hundred_drone_fleet_without_contact(seed):
    assert_safe_and_arrived(swarmnav.load_scenario("fleet"), "coaware", seed)


@pytest.mark.parametrize("noise", [0.0, 0.3])
@pytest.mark.parametrize("seed", range(300, 310))
def test_coaware_is_safe_in_random_worlds_with_faults_and_noise(seed, noise):
    # experiments/stress.py: circles, rotated rectangles and concave stars, half the worlds with a fault
    assert_safe_and_arrived(stress_world(seed, noise), "coaware", seed)


@pytest.mark.parametrize("seed", range(10))
def test_the_faithful_literal_reading_flies_the_papers_scene_without_contact(seed):
    assert_safe_and_arrived(swarmnav.load_scenario("paper"), "coaware-literal", seed)
