"""Collision counting and every metric of docs/outputs.md on constructed trajectories."""

import numpy as np
import pytest

from swarmnav.testing import obstacles_from, score_trajectory


def line(xs, y=0.0):
    return np.column_stack([np.asarray(xs, float), np.full(len(xs), y)])


def test_obstacle_contact_counted_once_per_entry():
    xs = np.arange(0.0, 60.0, 0.5)
    positions = line(xs)[:, None, :]  # one drone along y = 0
    obstacles = obstacles_from(circles=[(15.0, 0.0, 2.0), (40.0, 0.0, 2.0)])
    m = score_trajectory(positions, 0.1, 12.0, 1.5, [-1], obstacles)
    assert m["obstacle_collisions"] == 2  # two circles, each entered once although touched for many steps
    assert m["min_obstacle_clearance_m"] == pytest.approx(-2.25)  # centre crosses the centre: -(r + w/2)


def test_clearance_of_a_near_miss():
    positions = line(np.arange(0.0, 30.0, 0.5), y=5.0)[:, None, :]
    m = score_trajectory(positions, 0.1, 12.0, 1.5, [-1], obstacles_from(circles=[(15.0, 0.0, 2.0)]))
    assert m["obstacle_collisions"] == 0
    assert m["min_obstacle_clearance_m"] == pytest.approx(5.0 - 2.0 - 0.25)


def test_polygon_entry_from_inside_counts():
    # a drone that starts outside and ends deep inside a square (centre inside: signed distance < 0)
    positions = line(np.linspace(0.0, 15.0, 31))[:, None, :]
    m = score_trajectory(
        positions,
        0.1,
        12.0,
        1.5,
        [-1],
        obstacles_from(polygons=[[(10, -3), (20, -3), (20, 3), (10, 3)]]),
    )
    assert m["obstacle_collisions"] == 1
    assert m["min_obstacle_clearance_m"] == pytest.approx(-3.25)


def test_drone_contacts_counted_once_per_contact():
    # drone 2 closes on drone 1, touches it for several steps, backs off, touches again
    gaps = [3.0, 1.0, 0.4, 0.3, 0.2, 0.3, 2.0, 3.0, 0.1, 0.45, 2.0]
    a = np.zeros((len(gaps), 2))
    b = np.column_stack([np.array(gaps), np.zeros(len(gaps))])
    m = score_trajectory(np.stack([a, b], axis=1), 0.1, 12.0, 1.5, [-1, 0])
    assert m["drone_collisions"] == 2
    assert m["min_separation_m"] == pytest.approx(0.1 - 0.5)


def test_formation_metrics_by_hand():
    # follower distances after steps 1..9 (sample 0 is the start and is not scored)
    d = [20.0, 16.0, 12.0, 12.5, 11.0, 12.0, 12.0, 14.0, 12.0]
    dt = 0.5
    lead = line(np.arange(10) * 4.0 + 100.0)
    follow = lead.copy()
    follow[1:, 0] -= d
    follow[0, 0] -= 30.0
    m = score_trajectory(np.stack([lead, follow], axis=1), dt, 12.0, 1.5, [-1, 0])
    # in tolerance from step 3 to 7 -> formed at step 3 (held 1 s = 2 steps later), t = 1.5 s
    assert m["formation_time_s"] == pytest.approx(1.5)
    # from step 3 to 9: 7 steps, all but step 8 (14 m) in tolerance
    assert m["formation_kept_fraction"] == pytest.approx(6 / 7)
    f = m["per_drone"]["2"]
    assert f["sigma_before"] == pytest.approx(np.std(d))
    assert f["sigma_after"] == pytest.approx(np.std(d[2:]))
    assert f["mean_leader_distance"] == pytest.approx(np.mean(d))
    assert f["mean_spacing_error_m"] == pytest.approx(np.mean(np.abs(np.array(d) - 12.0)))
    assert f["path_length_m"] == pytest.approx(30.0 + 36.0 - 12.0)
    assert m["per_drone"]["1"]["sigma_before"] is None
    assert m["per_drone"]["1"]["path_length_m"] == pytest.approx(36.0)


def test_formation_never_held_for_a_second():
    d = [12.0, 12.0, 20.0, 12.0, 12.0, 20.0]
    lead = line(np.arange(7) * 1.0)
    follow = lead.copy()
    follow[1:, 0] -= d
    m = score_trajectory(np.stack([lead, follow], axis=1), 0.5, 12.0, 1.5, [-1, 0])
    assert m["formation_time_s"] is None and m["formation_kept_fraction"] is None
    assert m["per_drone"]["2"]["sigma_after"] is None
