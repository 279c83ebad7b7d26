"""Which drone takes which place (core/assignment.py): drones spawned at random take their shape's
places so that each starts near where it should stand from its leader."""

from __future__ import annotations

import numpy as np
import pytest

import swarmnav
from swarmnav.core.assignment import assign_places
from swarmnav.core.shapes import followed_in, places
from swarmnav.core.world import build_world


def link_errors(points: np.ndarray, where: np.ndarray, ahead: np.ndarray) -> np.ndarray:
    k = np.flatnonzero(ahead >= 0)
    return np.hypot(*(points[k] - points[ahead[k]] - (where[k] - where[ahead[k]])).T)


@pytest.mark.parametrize(("shape", "topology"), [("queue", "chain"), ("wedge", "tree"), ("line", "tree"),
                                                 ("hexagon", "leader"), ("grid", "leader")])  # fmt: skip
@pytest.mark.parametrize("angle", [0.0, 2.0])
def test_drones_already_in_shape_but_numbered_at_random_get_their_places_back(shape, topology, angle):
    rng = np.random.default_rng(7)
    heading = np.array([np.cos(angle), np.sin(angle)])
    p = places(shape, 9, 12.0)
    ahead = followed_in(p, topology)
    where = p[:, :1] * heading + p[:, 1:2] * np.array([-heading[1], heading[0]])
    in_shape = where + [300.0, 200.0]
    got = assign_places(in_shape[rng.permutation(9)], heading, p, ahead)
    assert link_errors(got, where, ahead).max() < 1e-9


@pytest.mark.parametrize("name", ["queue-10", "queue-20"])
def test_a_queue_spawned_at_random_starts_with_every_follower_within_link_range_of_its_leader(name):
    """Drawn at random, a queue-20 link is 300 m and more in most seeds, beyond the 150 m within which
    a follower hears its leader: that follower never finds the queue."""
    places_, drawn = [], []
    for seed in range(10):
        for assignment, out in (("places", places_), ("drawn", drawn)):
            scn = swarmnav.load_scenario(name, [f"swarm.spawn.assignment={assignment}"])
            w = build_world(scn, seed)
            k = np.flatnonzero(w.designated_leader >= 0)
            out.append(np.hypot(*(w.spawn[k] - w.spawn[w.designated_leader[k]]).T))
    reach = scn.sensors.neighbour.range
    assert max(links.max() for links in places_) < reach
    assert sum(links.sum() for links in places_) < 0.5 * sum(links.sum() for links in drawn)


def test_the_assignment_only_renumbers_a_random_spawn_and_keeps_explicit_positions():
    scn = swarmnav.load_scenario("fleet", [])
    drawn = swarmnav.load_scenario("fleet", ["swarm.spawn.assignment=drawn"])
    a, b = build_world(scn, 3), build_world(drawn, 3)
    assert not np.array_equal(a.spawn, b.spawn)
    assert sorted(map(tuple, a.spawn)) == sorted(map(tuple, b.spawn))
    # each squad keeps its drones: only who takes which place in it changes
    for first in range(0, len(a.spawn), scn.squad_size):
        squad = slice(first, first + scn.squad_size)
        assert sorted(map(tuple, a.spawn[squad])) == sorted(map(tuple, b.spawn[squad]))
    positions = [[30.0 + 9.0 * k, 100.0 + 20.0 * (k % 2)] for k in range(5)]
    explicit = swarmnav.load_scenario("paper", [f"swarm.positions={positions}"])
    assert build_world(explicit, 0).spawn.tolist() == positions


@pytest.mark.parametrize("name", ["queue-10", "queue-20"])
def test_coaware_forms_a_queue_within_60_s_and_keeps_it(name):
    for seed in range(5):
        m = swarmnav.simulate(name, controller="coaware", seed=seed).metrics
        assert m["all_arrived"] and (m["obstacle_collisions"], m["drone_collisions"]) == (0, 0)
        assert m["formation_time_s"] is not None and m["formation_time_s"] <= 60.0
        assert m["formation_kept_fraction"] >= 0.85
