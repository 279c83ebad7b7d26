"""Collision counting and every metric of docs/outputs.md on constructed trajectories."""

import numpy as np
import pytest

from swarmnav.core.collisions import SLOTS, check_contacts, new_contact_memory
from swarmnav.core.events import new_event_buffer
from swarmnav.core.geometry import bin_points
from swarmnav.core.records import Scene
from swarmnav.core.world import drone_grid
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


def test_a_clearance_kept_as_its_bound_is_exact_wherever_a_reader_could_tell():
    # three drones, one from beyond the search's reach, weave between a circle and a square, in and
    # out of both, and two meet head on; with a reader's threshold (here 3 m) and without any: at or
    # below it the clearances and separations agree bit for bit, above it each bound lies between
    # the threshold and the exact value, and the contacts agree
    obstacles = obstacles_from(circles=[(30.0, 0.0, 4.0)], polygons=[[(60, 10), (70, 10), (70, 20), (60, 20)]])
    t = np.linspace(0.0, 1.0, 400)
    paths = [
        np.column_stack([100.0 * t, 12.0 * np.sin(12.0 * t)]),
        np.column_stack([400.0 - 390.0 * t, 15.0 - 30.0 * t]),
        np.column_stack([100.0 - 100.0 * t, 12.0 * np.sin(12.0 * (1.0 - t))]),
    ]
    positions = np.stack(paths, axis=1)
    n = positions.shape[1]
    exact, bounded = new_contact_memory(n, obstacles.count), new_contact_memory(n, obstacles.count)
    bounded.exact_below[0] = bounded.apart_below[0] = 3.0
    present = np.ones(n, np.bool_)
    grid = drone_grid(obstacles, n, cells_per_drone=5000)  # cells of 16 m, as in a fleet: drone 2 starts out of reach
    cells, fill = np.empty(n, np.int64), np.empty(grid.nx * grid.ny, np.int64)
    kept = {"clearance": 0, "separation": 0}
    touched = 0
    for k in range(positions.shape[0]):
        pos = np.ascontiguousarray(positions[k])
        bin_points(pos, present, grid, cells, fill)
        scene = Scene(obstacles, grid, pos, present)
        for memory in (exact, bounded):
            check_contacts(k, scene, present, 0.5, memory, new_event_buffer(64), np.empty(SLOTS, np.int64))
        assert np.array_equal(exact.new_contacts, bounded.new_contacts), k
        touched += int((exact.new_contacts >= 0).sum())
        for name in kept:
            right, bound = getattr(exact, name), getattr(bounded, name)
            for i in range(n):
                if right[i] <= 3.0:
                    assert bound[i] == right[i], (name, k, i)
                else:
                    assert 3.0 < bound[i] <= right[i], (name, k, i)
                    kept[name] += bound[i] != right[i]
    assert touched >= 3  # the circle, the square and the two drones were each touched
    assert min(kept.values()) > positions.shape[0]  # the bounds did stand in for searches, often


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


def test_nearest_drone_and_contacts_in_a_crowd_are_brute_forces():
    """A crowd over the corners of four grid cells, and a clump beyond the grid's edge (binned in
    its edge cells), wandering: the least separation and the contacts counted are what comparing
    every pair gives, though the nearest search stops as soon as no unsearched cell can hold a
    nearer drone."""
    rng = np.random.default_rng(5)
    n, steps, width = 340, 25, 0.5
    start = np.concatenate([rng.uniform(-30.0, 30.0, (300, 2)), rng.uniform((195.0, -10.0), (235.0, 10.0), (40, 2))])
    positions = start + np.cumsum(rng.normal(0.0, 0.3, (steps, n, 2)), axis=0)
    m = score_trajectory(positions, 0.1, 12.0, 1.5, [-1] * n, obstacles_from(extent=200.0), width=width)
    least, contacts, touching = np.inf, 0, set()
    for k in range(1, steps):
        d = np.hypot(*(positions[k][:, None, :] - positions[k][None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        least = min(least, d.min() - width)
        now = {(i, j) for i, j in zip(*np.nonzero(d < width), strict=True) if i < j}
        contacts += len(now - touching)
        touching = now
    assert (positions[1:, 300:, 0] > 200.0).any()  # some of the clump is beyond the grid
    assert contacts > 20
    assert m["drone_collisions"] == contacts
    assert m["min_separation_m"] == pytest.approx(least, abs=1e-12)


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


def test_squads_measured_each_on_its_own():
    # squad 1 (drones 1, 2) is in tolerance from step 3; squad 2 (drones 3, 4) only from step 6, and
    # never both at once for long enough before: the swarm's own formation time is step 6's
    d1 = [20.0, 16.0, 12.0, 12.5, 11.0, 12.0, 12.0, 14.0, 12.0]
    d2 = [30.0, 25.0, 20.0, 18.0, 15.0, 12.0, 12.0, 12.0, 12.0]
    dt = 0.5
    lead1 = line(np.arange(10) * 4.0 + 100.0)
    lead2 = lead1 + np.array([0.0, 50.0])
    follow1, follow2 = lead1.copy(), lead2.copy()
    follow1[1:, 0] -= d1
    follow2[1:, 0] -= d2
    follow1[0, 0] -= 30.0
    follow2[0, 0] -= 30.0
    positions = np.stack([lead1, follow1, lead2, follow2], axis=1)
    m = score_trajectory(positions, dt, 12.0, 1.5, [-1, 0, -1, 2], squads=[0, 0, 1, 1])
    one, two = m["squads"]["1"], m["squads"]["2"]
    assert one["drones"] == [1, 2] and two["drones"] == [3, 4]
    assert one["formation_time_s"] == pytest.approx(1.5)  # as the one-squad test above
    assert one["formation_kept_fraction"] == pytest.approx(6 / 7)
    assert two["formation_time_s"] == pytest.approx(3.0)  # step 6
    assert two["formation_kept_fraction"] == pytest.approx(1.0)
    # each follower's sigma_after from its own squad's formation time
    assert m["per_drone"]["2"]["sigma_after"] == pytest.approx(np.std(d1[2:]))
    assert m["per_drone"]["4"]["sigma_after"] == pytest.approx(np.std(d2[5:]))
    assert one["sigma_before"] == pytest.approx(np.std(d1))
    summary = m["squad_summary"]
    assert summary["squads"] == 2 and summary["formed"] == 2
    assert summary["formation_time_s"]["worst"] == pytest.approx(3.0)
    assert summary["formation_time_s"]["mean"] == pytest.approx(2.25)
    assert summary["formation_kept_fraction"]["worst"] == pytest.approx(6 / 7)
    # the whole swarm: every follower within tolerance at once only at steps 6 and 7 (step 8 breaks
    # it), not for a second: null, which is why squads are measured on their own
    assert m["formation_time_s"] is None


def test_a_squad_that_never_forms_is_counted_missing():
    d = [12.0, 12.0, 12.0, 12.0, 12.0, 12.0]
    lead1 = line(np.arange(7) * 1.0)
    lead2 = lead1 + np.array([0.0, 50.0])
    follow1, follow2 = lead1.copy(), lead2.copy()
    follow1[1:, 0] -= d
    follow2[1:, 0] -= 20.0
    m = score_trajectory(np.stack([lead1, follow1, lead2, follow2], axis=1), 0.5, 12.0, 1.5, [-1, 0, -1, 2],
                         squads=[0, 0, 1, 1])  # fmt: skip
    assert m["formation_time_s"] is None  # never all at once
    assert m["squads"]["1"]["formation_time_s"] == pytest.approx(0.5)
    assert m["squads"]["2"]["formation_time_s"] is None and m["per_drone"]["4"]["sigma_after"] is None
    assert m["squad_summary"]["formation_time_s"]["missing"] == 1
    assert m["squad_summary"]["formed"] == 1


def test_stalls_are_counted_as_time_short_of_the_goal():
    # 2 m/s for 4 steps, stopped for 12 (6 s at dt 0.5), 0.2 m/s for 4 (slower than 0.5 m/s), on again
    x = np.concatenate([np.arange(5) * 1.0, np.full(12, 4.0), 4.0 + np.arange(1, 5) * 0.1, 4.4 + np.arange(1, 6)])
    m = score_trajectory(np.stack([line(x)], axis=1), 0.5, 12.0, 1.5, [-1])
    assert m["per_drone"]["1"]["stalled_s"] == pytest.approx((12 + 4) * 0.5)
    assert m["per_drone"]["1"]["longest_stall_s"] == pytest.approx((12 + 4) * 0.5)
    assert m["stalled_time_s"] == pytest.approx(8.0)
    assert m["stalled_drones"] == 1
    moving = score_trajectory(np.stack([line(np.arange(30) * 1.0)], axis=1), 0.5, 12.0, 1.5, [-1])
    assert moving["stalled_time_s"] == 0.0 and moving["stalled_drones"] == 0


def test_a_follower_hovering_with_nothing_near_is_jammed_and_one_by_an_obstacle_is_not():
    # metrics.jam: a follower short of its goal, slower than 0.5 m/s, with no obstacle within R_c
    steps, dt = 200, 0.05  # 10 s
    still = np.zeros((steps, 2, 2))
    still[:, 0] = [0.0, 0.0]  # the leader
    still[:, 1] = [-12.0, 0.0]  # its follower, hovering in its place
    m = score_trajectory(still, dt, 12.0, 1.5, leaders=[-1, 0])
    # every step after the first sample is folded
    assert m["per_drone"]["2"]["longest_jam_s"] == pytest.approx((steps - 1) * dt)
    assert m["jammed_drones"] == 1 and m["per_drone"]["1"]["longest_jam_s"] == 0.0  # a leader is no follower
    near = score_trajectory(still, dt, 12.0, 1.5, leaders=[-1, 0],
                            obstacles=obstacles_from(circles=[(-12.0, 8.0, 2.0)]))  # 5.75 m from its body
    assert near["jammed_drones"] == 0
