"""The force-field baseline's pieces: Khatib's law, the both-edges trigger, merged gaps."""

import math

import numpy as np
import pytest

from swarmnav.controllers.base import DroneConfig
from swarmnav.controllers.forcefield import Forcefield, _repulsion, repulsive_field
from swarmnav.core.geometry import beam_directions
from swarmnav.scenarios.model import Scenario
from swarmnav.testing import decide, observation, obstacles_from, scan

CONFIG = DroneConfig.from_scenario(Scenario(name="t", destination=(600, 100)))


def params(**overrides):
    c = Forcefield(**overrides)
    c.reset(1, CONFIG)
    return c.kernel_params


def test_khatib_repulsion_law():
    # a point 5 m ahead of the body's edge (drone width 0.5 -> centre distance 5.25)
    fx, fy = _repulsion(0.0, 0.0, 5.25, 0.0, 10.0, 60.0, 0.25)
    assert fx == pytest.approx(-60.0 * (1 / 5.0 - 1 / 10.0) / 25.0)
    assert fy == pytest.approx(0.0)
    assert _repulsion(0.0, 0.0, 10.5, 0.0, 10.0, 60.0, 0.25) == (0.0, 0.0)  # beyond ρ0


def test_reacts_only_once_both_edges_are_seen():
    beta = np.linspace(-math.pi / 2, math.pi / 2, 31)
    small = scan((100, 100), 0, obstacles_from(circles=[(108, 100, 2)]))  # both edges in view
    wall = scan((100, 100), 0, obstacles_from(rectangles=[((108, 100), (2, 400), 0)]))  # fills the view
    p = params(always_within=0.0)
    fx, _, both = repulsive_field(small, beta, beam_directions(beta), np.isfinite(small), CONFIG, p, False)
    assert both and fx < 0
    fx, fy, both = repulsive_field(wall, beta, beam_directions(beta), np.isfinite(wall), CONFIG, p, False)
    assert not both and (fx, fy) == (0.0, 0.0)
    # engaged earlier: reacts
    fx, _, _ = repulsive_field(wall, beta, beam_directions(beta), np.isfinite(wall), CONFIG, p, True)
    assert fx < 0


def test_close_obstacles_are_merged_even_with_a_gap():
    # two posts with an 8 m gap straight ahead: the filled gap repels the drone flying at it
    posts = obstacles_from(circles=[(108, 95, 1), (108, 105, 1)])
    r = scan((100, 100), 0, posts)
    beta = np.linspace(-math.pi / 2, math.pi / 2, 31)
    directions = beam_directions(beta)
    merged, _, _ = repulsive_field(r, beta, directions, np.isfinite(r), CONFIG, params(), False)
    apart, _, _ = repulsive_field(r, beta, directions, np.isfinite(r), CONFIG, params(merge_distance=0.0), False)
    assert merged < apart <= 0.0  # more push back with the gap filled


def test_leader_heads_for_destination_and_follower_for_slot():
    v, mode, following = decide(Forcefield(), observation((100, 100), 0, (600, 100)))
    assert mode == "self_lead" and not following and v[0] > 0 and abs(v[1]) < 1e-9
    v, mode, following = decide(
        Forcefield(), observation((100, 100), 0, (600, 100), leader=(130, 100), leader_velocity=(8, 0))
    )
    assert following and mode == "formation" and np.hypot(*v) == pytest.approx(CONFIG.max_speed)
