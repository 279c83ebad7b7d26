"""The paper's controller on constructed observations (every case of Algorithms 1-4) and on
the built-in scenarios."""

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.codes import MODES
from swarmnav.controllers.coaware.decision import Coaware, choose_course, new_workspace, situation
from swarmnav.controllers.coaware.records import Aim
from swarmnav.controllers.shared.common import heard_clearance, keep_off_line, obey_together
from swarmnav.controllers.shared.edges import (
    Groups,
    Scan,
    a1_a2,
    detect_edges,
    hit_points,
    merge_close_obstacles,
    turn_clearance,
)
from swarmnav.controllers.shared.orca_core import new_lines
from swarmnav.core.geometry import beam_directions
from swarmnav.sensors.range import beam_angles
from swarmnav.testing import decide, observation, obstacles_from, scan

DEST = (600.0, 100.0)  # far east of every constructed scene at (100, 100)


def course_of(velocity, heading_deg=0.0):
    return math.degrees(math.atan2(velocity[1], velocity[0])) - heading_deg


# --- Algorithm 1: the state machine and the fail-safe -----------------------------------


def test_follower_far_from_its_slot_is_in_formation():
    obs = observation((100, 100), 0, DEST, leader=(130, 100), leader_velocity=(8, 0))
    v, mode, following = decide(Coaware(), obs)
    assert (mode, following) == ("formation", True)
    assert np.hypot(*v) > 8.0  # E_f > 0 and too far: speed up (eq. 1)


def test_follower_too_close_slows_down():
    obs = observation((100, 100), 0, DEST, leader=(106, 100), leader_velocity=(8, 0), velocity=(8, 0))
    v, mode, _ = decide(Coaware(), obs)
    assert mode == "formation" and np.hypot(*v) < 8.0


def test_follower_within_tolerance_cruises_with_its_leader():
    obs = observation((100, 100), 0, DEST, leader=(112.5, 100), leader_velocity=(8, 0), velocity=(8, 0))
    v, mode, following = decide(Coaware(), obs)
    assert (mode, following) == ("cruise", True)
    assert v == pytest.approx([8.0 + 0.3 * 0.5, 0.0])


def test_angular_error_alone_triggers_formation():
    # at the right distance but 45° off the leader's tail
    obs = observation(
        (100, 100), 0, DEST, leader=(100 + 12 / math.sqrt(2), 100 + 12 / math.sqrt(2)), leader_heading_deg=0
    )
    _, mode, _ = decide(Coaware(), obs)
    assert mode == "formation"


def test_obstacle_sensed_beyond_collision_radius_is_collision_aware():
    ranges = scan((100, 100), 0, obstacles_from(circles=[(130, 100, 3)]))
    _, mode, _ = decide(Coaware(), observation((100, 100), 0, DEST, ranges))
    assert mode == "collision_aware"


def test_obstacle_inside_collision_radius_is_avoidance():
    ranges = scan((100, 100), 0, obstacles_from(circles=[(110, 100, 3)]))
    _, mode, _ = decide(Coaware(), observation((100, 100), 0, DEST, ranges))
    assert mode == "avoidance"


def test_followed_leader_is_not_an_obstacle():
    ranges = scan((100, 100), 0, obstacles_from(), others=[(112, 100)])
    assert np.isfinite(ranges).any()
    obs = observation((100, 100), 0, DEST, ranges, leader=(112, 100), leader_velocity=(8, 0), velocity=(8, 0))
    _, mode, _ = decide(Coaware(), obs)
    assert mode == "cruise"


def test_fail_safe_leads_itself_and_rejoins():
    lost = observation((100, 100), 90, DEST)
    v, mode, following = decide(Coaware(), lost)
    assert (mode, following) == ("self_lead", False)
    assert course_of(v) == pytest.approx(math.degrees(math.atan2(0, 500)), abs=1e-6)  # toward the destination
    seen = observation((100, 100), 90, DEST, leader=(100, 130), leader_heading_deg=90, leader_velocity=(0, 8))
    _, mode, following = decide(Coaware(), seen)
    assert following and mode == "formation"


def test_a_follower_that_lost_its_leader_catches_up_then_cruises():
    # lines 14-17: leading itself, a follower that lost its leader beyond half the link range
    # flies at max_speed for catch_up after it last saw it, so that it can close on a squad flying
    # at cruise speed; a follower that never saw its leader, or saw it vanish nearer, a squad's
    # head and a follower lost for longer fly at cruise speed
    controller = Coaware()
    config = observation((100, 100), 0, DEST).config
    controller.reset(1, config)

    def speed(t, slot_offset=None):
        obs = observation((100, 100), 0, DEST, t=t, slot_offset=slot_offset, velocity=(8, 0))
        commands = controller.act(obs)
        assert MODES[int(commands.mode[0])] == "self_lead"
        return float(np.hypot(*commands.velocity[0]))

    catch_up = controller.params.catch_up
    assert speed(0.0) == pytest.approx(config.cruise_speed)  # never saw its leader
    controller.act(observation((100, 100), 0, DEST, t=5.0, leader=(112, 100), leader_velocity=(8, 0)))
    assert speed(5.05) == pytest.approx(config.cruise_speed)  # it vanished 12 m ahead
    far = (100 + 0.9 * config.neighbour_range, 100)
    controller.act(observation((100, 100), 0, DEST, t=10.0, leader=far, leader_velocity=(8, 0)))
    assert speed(10.05) == pytest.approx(config.max_speed)  # it fell out of range
    assert speed(10.0 + catch_up - 1.0) == pytest.approx(config.max_speed)
    assert speed(10.0 + catch_up + 1.0) == pytest.approx(config.cruise_speed)
    assert speed(10.05, slot_offset=(0.0, 0.0)) == pytest.approx(config.cruise_speed)  # a squad's head
    off = Coaware(catch_up=0.0)  # the paper's fail-safe at cruise speed
    off.reset(1, config)
    off.act(observation((100, 100), 0, DEST, t=10.0, leader=far, leader_velocity=(8, 0)))
    commands = off.act(observation((100, 100), 0, DEST, t=10.05, velocity=(8, 0)))
    assert float(np.hypot(*commands.velocity[0])) == pytest.approx(config.cruise_speed)


# --- Algorithm 4: edges, gaps, sides ------------------------------------------------------


def single_beam_pair(distance, beams=(14, 16)):
    """Two one-beam obstacles at ``distance`` either side of straight ahead (beam 15)."""
    r = np.full(31, np.inf)
    r[list(beams)] = distance
    return r


def groups_of(r, beta, link=4.5):
    """The groups of a scan (detect_edges) and its Scan record."""
    P = np.empty((2, len(r)))
    hit_points(r, beam_directions(beta), P)
    scan = Scan(r, beta, P, np.isfinite(r))
    groups = Groups(np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_))
    return scan, groups, detect_edges(scan, 40.0, link, 0.5, groups)


def merged(scan, groups, n, link=4.5):
    clusters = Groups(np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_))
    m = merge_close_obstacles(scan, groups, n, link, True, clusters)
    return [(int(clusters.first[c]), int(clusters.last[c])) for c in range(m)]


@pytest.mark.parametrize(("gap", "clusters"), [(4.4, 1), (4.6, 2)])
def test_gap_rule_at_two_safe_distances_plus_width(gap, clusters):
    beta = beam_angles(31, 180)
    distance = gap / (2 * math.sin(math.radians(6)))  # beams 14 and 16 are 12° apart
    scan, groups, n = groups_of(single_beam_pair(distance), beta)
    assert n == 2 and groups.left_visible[0] and groups.right_visible[1]  # both inner edges seen end
    # the gap rule: D_fs >= 2 f_s + d_u = 4.5 passes
    assert len(merged(scan, groups, n)) == clusters


def clusters_of(r, beta, link=4.5):
    scan, groups, n = groups_of(r, beta, link)
    return merged(scan, groups, n, link)


def test_unseen_inner_edge_closes_only_a_gap_the_free_beams_do_not_open():
    beta = beam_angles(31, 180)
    # a far wall whose right end is out of range (its edge toward the gap is not seen) ...
    r = np.full(31, np.inf)
    r[28:31] = [37.3, 33.4, 30.5]
    # ... and a post 11.7 m away on the other side of 25 free beams: two obstacles, not one
    r[1] = 11.7
    assert clusters_of(r, beta) == [(1, 1), (28, 30)]
    # a near wall reaching to the one beam left free before the far one: the gap's width is
    # unknown, so the two are taken as one obstacle
    r[:27] = 11.7
    assert clusters_of(r, beta) == [(0, 30)]


def scene(obstacles, heading=0.0, destination=DEST, **params):
    ranges = scan((100, 100), heading, obstacles)
    obs = observation((100, 100), heading, destination, ranges)
    controller = Coaware(**params)
    v, mode, _ = decide(controller, obs)
    return course_of(v, heading), mode


def test_passable_gap_is_flown_through():
    # two long walls 10 m ahead with an 8 m gap straight ahead
    course, mode = scene(obstacles_from(rectangles=[((112, 90), (4, 12), 0), ((112, 110), (4, 12), 0)]))
    assert mode == "avoidance"
    assert abs(course) < 10  # through the gap


def test_too_narrow_gap_is_merged_and_bypassed():
    course, _ = scene(obstacles_from(rectangles=[((112, 93.5), (4, 12), 0), ((112, 106.5), (4, 12), 0)]))
    assert abs(course) > 30  # 1 m gap: around the pair


@pytest.mark.parametrize(("offset", "sign"), [(-2.0, 1), (2.0, -1)])
def test_single_obstacle_passed_on_the_side_of_least_deviation(offset, sign):
    # a circle just right of the way (offset < 0): pass it on the left, and vice versa
    course, _ = scene(obstacles_from(circles=[(110, 100 + offset, 3)]))
    assert np.sign(course) == sign


@pytest.mark.parametrize(("a2", "blocked"), [(2.4, False), (2.1, True)])
def test_a2_rule(a2, blocked):
    # a wall parallel to the way on the right, a2 from the drone's line of flight
    wall = obstacles_from(rectangles=[((120, 100 - a2 - 1), (30, 2), 0)])
    r = scan((100, 100), 0, wall)
    beta = beam_angles(31, 180)
    near_a1, near_a2 = a1_a2(r, beta, 0, 30, 0.0, 2.25)
    assert near_a2 == pytest.approx(a2, abs=0.05) and near_a1 == math.inf
    controller = Coaware(edge_margin_beams=0.0)
    obs = observation((100, 100), 0, DEST, r)
    controller.reset(1, obs.config)
    W = new_workspace(beta)
    W.returns[:] = r  # what obstacle_distance leaves: the usable returns, inf elsewhere
    W.valid[:] = np.isfinite(r)
    s = situation(0, obs, controller.kernel_params, controller.memory)
    course, _, side, _ = choose_course(s, Aim(0.0, 0.0), True, W, obs.config, controller.kernel_params,
                                       controller.memory)  # fmt: skip
    assert (side != 0.0) == blocked
    assert (course > 0) == blocked  # a2 < d_u/2 + f_s: divert left; otherwise keep the course


@pytest.mark.parametrize(("destination", "sign"), [((300.0, 300.0), 1), ((300.0, -100.0), -1)])
def test_no_visible_edge_takes_the_tangent_side_toward_the_destination(destination, sign):
    wall = obstacles_from(rectangles=[((110, 100), (4, 400), 0)])  # far wider than the view
    course, mode = scene(wall, destination=destination)
    assert mode == "avoidance"
    assert np.sign(course) == sign


def test_decision_is_per_drone():
    """Each drone's command depends on its own row only: shuffling the others changes nothing."""
    obs = swarmnav.testing.observation((100, 100), 0, DEST, leader=(130, 100))
    alone, _, _ = decide(Coaware(), obs)
    two = obs._replace(
        position=np.vstack([obs.position, [[5.0, 5.0]]]),
        velocity=np.vstack([obs.velocity, [[3.0, 1.0]]]),
        heading=np.append(obs.heading, 2.0),
        destination=np.vstack([obs.destination, [[0.0, 0.0]]]),
        leader_visible=np.append(obs.leader_visible, False),
        leader_position=np.vstack([obs.leader_position, [[0.0, 0.0]]]),
        leader_velocity=np.vstack([obs.leader_velocity, [[0.0, 0.0]]]),
        leader_heading=np.append(obs.leader_heading, 0.0),
        ranges=np.vstack([obs.ranges, np.full((1, 31), 3.0)]),
        active=np.array([True, True]),
        neighbour_count=np.append(obs.neighbour_count, 0),
        neighbour_id=np.vstack([obs.neighbour_id, obs.neighbour_id]),
        neighbour_position=np.concatenate([obs.neighbour_position, obs.neighbour_position]),
        neighbour_velocity=np.concatenate([obs.neighbour_velocity, obs.neighbour_velocity]),
    )
    controller = Coaware()
    controller.reset(2, obs.config)
    assert controller.act(two).velocity[0] == pytest.approx(alone)


# --- behaviour on the built-in scenarios ---------------------------------------------------


def crossings(result, x_line):
    """Each drone's y where its path first crosses x = x_line."""
    t = result.trajectory
    drone, x, y = (t.column(c).to_numpy() for c in ("drone", "x", "y"))
    out = {}
    for d in np.unique(drone):
        xs, ys = x[drone == d], y[drone == d]
        k = np.flatnonzero((xs[:-1] < x_line) & (xs[1:] >= x_line))
        out[int(d)] = float(ys[k[0]]) if k.size else None
    return out


def assert_clean(m):
    assert m["status"] == "completed"
    assert m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0
    assert m["all_arrived"]


SEEDS = range(5)  # every behaviour test runs on these seeds, not one


@pytest.mark.parametrize("seed", SEEDS)
def test_gap_scenario_flies_through_the_gap(seed):
    result = swarmnav.simulate("gap", seed=seed)
    assert_clean(result.metrics)
    assert all(240 < y < 260 for y in crossings(result, 350).values())


def test_gap_beside_the_obstacle_in_the_way_is_taken_over_its_outer_side():
    # Algorithm 4, lines 4-7: with more than one obstacle and a passable gap between them, the drone
    # flies through the gap. The way is blocked by the upper wall; its outer side is the shorter turn
    # from the drone's point of view, yet the gap beside it is taken (gap seed 8 once went over the top).
    # 10 m ahead, a short wall (y 101-105) in the way and a long one below it, with a 9 m gap between
    # them (y 83-92); the destination's bearing makes the way over the short wall the smaller turn
    walls = obstacles_from(rectangles=[((110, 103), (2, 4), 0), ((110, 75), (2, 16), 0)])
    goal = math.degrees(math.atan2(100, 500))
    for heading in (goal - 4.0, goal, goal + 4.0):
        course, mode = scene(walls, heading=heading, destination=(600.0, 200.0))
        assert mode == "avoidance"
        assert course + heading < 0, heading  # below the x axis: down through the gap, not over the wall


@pytest.mark.parametrize("seed", SEEDS)
def test_narrow_scenario_goes_around_both(seed):
    result = swarmnav.simulate("narrow", seed=seed)
    assert_clean(result.metrics)
    assert all(y < 225.5 or y > 274.5 for y in crossings(result, 350).values())


@pytest.mark.parametrize("seed", SEEDS)
def test_wall_scenario_passes_on_the_side_toward_the_destination(seed):
    result = swarmnav.simulate("wall", seed=seed)
    assert_clean(result.metrics)
    assert all(y > 380 for y in crossings(result, 402).values())  # destination at y = 330 > spawn


@pytest.mark.parametrize("seed", SEEDS)
def test_leader_loss_the_others_still_arrive(seed):
    result = swarmnav.simulate("leader-loss", seed=seed)
    m = result.metrics
    assert_clean(m)
    assert m["arrived"] == 4
    assert any(e["event"] == "fault" and e["kind"] == "lost" for e in result.events)
    assert any(
        e["event"] == "mode" and e["drone"] == 2 and e["to"] == "self_lead" and e["t"] >= 30 for e in result.events
    )


@pytest.mark.parametrize(("name", "least_kept"), [("paper", 0.9), ("forest", 0.9)])
def test_ten_seeds_clean_and_in_formation(name, least_kept):
    # measured over seeds 0-9: paper 0.97, forest 0.96 formation kept on average
    kept = []
    for seed in range(10):
        m = swarmnav.simulate(name, seed=seed).metrics
        assert_clean(m)
        assert m["formation_time_s"] is not None, seed
        kept.append(m["formation_kept_fraction"])
    assert np.mean(kept) > least_kept
    assert min(kept) > 0.5


def test_the_baseline_finishes_the_paper_and_collides_at_most_once_in_ten():
    """forcefield keeps off obstacles by a repulsion, not a constraint: on paper seed 1 its queue
    bunches in the concave polygon and one drone touches it (docs/paper.md)."""
    ms = [swarmnav.simulate("paper", controller="forcefield", seed=seed).metrics for seed in range(10)]
    assert all(m["status"] == "completed" and m["formation_time_s"] is not None for m in ms)
    assert sum(m["obstacle_collisions"] + m["drone_collisions"] > 0 for m in ms) <= 1
    assert sum(m["all_arrived"] for m in ms) >= 9


def test_the_literal_controller_is_coaware_with_every_extra_off():
    from swarmnav.controllers.coaware.decision import LITERAL, CoawareLiteral

    literal = CoawareLiteral()
    assert {name: getattr(literal.params, name) for name in LITERAL} == LITERAL
    assert type(literal).ParamsTuple is Coaware.ParamsTuple  # the same compiled code
    coaware = Coaware(**LITERAL)
    obs = observation((100, 100), 0, DEST, leader=(130, 100), leader_velocity=(8, 0))
    assert np.array_equal(decide(literal, obs)[0], decide(coaware, obs)[0])


# --- calm modes: "obstacle probable" dwells -----------------------------------------------


def act_in_turn(controller, observations):
    """The modes of drone 0 over a sequence of observations (the controller's memory kept)."""
    controller.reset(1, observations[0].config)
    modes = []
    for obs in observations:
        commands = controller.act(obs)
        modes.append(MODES[int(commands.mode[0])])
    return modes


def test_collision_aware_lasts_aware_dwell_after_the_last_return():
    sensed = scan((100, 100), 0, obstacles_from(circles=[(130, 100, 3)]))
    nothing = np.full(31, np.inf)
    dwell = Coaware().params.aware_dwell
    times = [0.0, 0.05, 2.0, dwell - 0.1, dwell + 0.1]
    sequence = [observation((100, 100), 0, DEST, sensed if t == 0.0 else nothing, t=t) for t in times]
    assert act_in_turn(Coaware(), sequence) == ["collision_aware"] * 4 + ["self_lead"]
    assert act_in_turn(Coaware(aware_dwell=3.0), sequence) == ["collision_aware"] * 3 + ["self_lead"] * 2
    assert act_in_turn(Coaware(aware_dwell=0.0), sequence) == ["collision_aware"] + ["self_lead"] * 4


# --- turning within reach: the arc a turn flies ---------------------------------------------


def test_turn_clearance_follows_the_arc_then_the_stopping_distance():
    beams = beam_angles(31, 180.0)
    directions = beam_directions(beams)
    rate = math.radians(90.0)  # 8 m/s: an arc of radius 8 / (pi / 2) = 5.09 m
    radius = 8.0 / rate

    def one_return(x, y):
        r = np.full(31, np.inf)
        b = int(np.argmin(np.abs(beams - math.atan2(y, x))))
        r[b] = math.hypot(x, y) / math.cos(beams[b] - math.atan2(y, x))  # on beam b, as far ahead
        return r, r[b] * directions[0, b], r[b] * directions[1, b]

    # a return on the quarter circle a left turn of 90° flies: the path touches it
    r, px, py = one_return(radius * math.sin(math.radians(42)), radius * (1 - math.cos(math.radians(42))))
    expected = abs(math.hypot(px, py - radius) - radius)
    assert turn_clearance(r, directions, math.pi / 2, 8.0, rate, 8.0, np.inf) == pytest.approx(expected)
    assert expected < 0.5
    # flying straight on for the stopping distance passes it at its sideways offset
    assert turn_clearance(r, directions, 0.0, 8.0, rate, 8.0, np.inf) == pytest.approx(py)
    # turning the other way passes farther still
    assert turn_clearance(r, directions, -math.pi / 2, 8.0, rate, 8.0, np.inf) > py
    # a return 20 m dead ahead: straight on for 8 m ends 12 m short of it
    r, px, _ = one_return(20.0, 0.0)
    assert turn_clearance(r, directions, 0.0, 8.0, rate, 8.0, np.inf) == pytest.approx(px - 8.0)
    assert turn_clearance(np.full(31, np.inf), directions, 1.0, 8.0, rate, 8.0, np.inf) == np.inf
    # returns farther than `within` from the whole path are not measured
    assert turn_clearance(r, directions, 0.0, 8.0, rate, 8.0, 2.25) == np.inf


def front_crossing_scene(**params):
    """A drone at (100, 100) flying east at 8 m/s, its destination behind an obstacle 5.5 m away
    at 35° to its left whose cone ([-9°, 80°]) just covers its heading: the side of least
    deviation (its left) means turning 80° across the obstacle's front."""
    centre = (100 + 9 * math.cos(math.radians(35)), 100 + 9 * math.sin(math.radians(35)))
    ranges = scan((100, 100), 0, obstacles_from(circles=[(*centre, 3.5)]))
    destination = (100 + 300 * math.cos(math.radians(60)), 100 + 300 * math.sin(math.radians(60)))
    obs = observation((100, 100), 0, destination, ranges, velocity=(8, 0))
    v, mode, _ = decide(Coaware(**params), obs)
    assert mode == "avoidance"
    return course_of(v)


def test_no_turn_across_an_obstacle_s_front_at_speed():
    # the paper: the side of least deviation, 80° to the left, across the obstacle's front
    assert front_crossing_scene(turn_guard=False) > 75.0
    # every left turn's arc (radius 5.1 m at 8 m/s), or the 8 m of braking after it, runs into the
    # obstacle: the nearest clear turn of the fan is to the right
    assert front_crossing_scene() < 0.0


def test_a_drone_heard_alongside_does_not_stop_a_turn():
    # a drone 4.2 m away at 45° to the left, flying with this one; the destination lies due north.
    # A left turn at 8 m/s (radius 5.1 m) passes 1.4 m from where the other drone is now.
    mate = (103.0, 103.0)
    ranges = scan((100, 100), 0, obstacles_from(), others=[mate])

    def course(neighbours):
        obs = observation((100, 100), 0, (100, 400), ranges, velocity=(8, 0), neighbours=neighbours)
        v, mode, _ = decide(Coaware(reciprocal=False), obs)  # the drones heard are obstacles too
        assert mode == "avoidance"
        return course_of(v)

    # heard, it moves with the drone: its return now is not where the arc meets it
    assert course([(mate, (8.0, 0.0))]) == pytest.approx(90.0)
    # the same return unheard is a still body: the turn toward it is not taken
    assert course([]) == pytest.approx(0.0, abs=1e-9)


def test_a_turn_on_the_spot_goes_on_the_way_it_began():
    # a drone at rest facing east, aware of an obstacle 30 m to its north-east, its destination
    # almost straight behind it: first a little to the left of behind, then a little to the right
    ranges = scan((100, 100), 0, obstacles_from(circles=[(121, 121, 3)]))

    def turns(**params):
        controller = Coaware(**params)
        out = []
        for t, side in ((0.0, 1.0), (0.05, -1.0)):
            obs = observation((100, 100), 0, (-200, 100 + 10 * side), ranges, t=t)
            if t == 0.0:
                controller.reset(1, obs.config)
            commands = controller.act(obs)
            assert MODES[int(commands.mode[0])] == "collision_aware"
            out.append(course_of(commands.velocity[0]))
        return out

    first, second = turns()
    assert first > 90.0 and second > 90.0  # both left: the turn began that way
    first, second = turns(turn_one_way=False)  # the paper's rule: the turn flips with the command
    assert first > 90.0 and second < -90.0


# stress world 14506's pocket (noise 0.3, 2026-12-21): a concave polygon and two circles round a
# self-leading drone whose destination lies behind it, to the east
POCKET = dict(
    circles=[(254.47, 277.09, 4.34), (298.94, 246.01, 14.29)],
    polygons=[
        [(272.94, 251.59), (257.91, 254.93), (257.37, 263.49), (250.99, 253.16), (242.68, 256.68),
         (247.64, 245.30), (263.13, 230.17)],
        [(292.61, 292.82), (285.43, 289.79), (278.75, 304.85), (275.80, 297.56), (256.09, 297.13),
         (259.69, 285.80), (276.79, 263.39), (279.29, 272.37)],
    ],
)  # fmt: skip


def test_a_goal_that_goes_round_behind_the_drone_keeps_it_turning_the_same_way():
    # facing west at -165.65°, the destination 172° to the left, beyond the view's edge and past
    # the pocket's wall running out of view there: held blocked, so the drone turns right, away
    # from it, on the spot. Three steps on (-179.15°) the goal lies at -174°: beyond the other
    # edge, though it never came into view. Taken as a new goal hidden on the right, it turned
    # the drone back left, and the drone turned three steps each way for 560 s
    position, world = (261.53, 260.62), obstacles_from(**POCKET)
    controller = Coaware()
    turns = []
    for k, heading in enumerate((-165.65, -170.15, -174.65, -179.15, -183.65)):
        obs = observation(position, heading, (661.29, 307.02), scan(position, heading, world), t=0.05 * k)
        if k == 0:
            controller.reset(1, obs.config)
        commands = controller.act(obs)
        assert MODES[int(commands.mode[0])] == "avoidance"
        turns.append(math.remainder(course_of(commands.velocity[0], heading), 360.0))
    assert all(turn < -90.0 for turn in turns)  # on round to the right, the way it began


# --- the keep-offs together, and turns clear of the drones heard ------------------------------


def keep_off_scene():
    """A still body 5 m ahead and one 5 m away at 120° to the left closing at 3 m/s, for a drone
    at the origin asked for (8, 4) m/s: each cap alone (brake 2 m/s², gap 3 m)."""
    lines = new_lines(4)
    n = keep_off_line(lines, 0, 5.0, 0.0, 0.0, 0.0, 3.0, 2.0)
    n = keep_off_line(lines, n, -2.5, 4.33, 1.5, -2.6, 3.0, 2.0)
    bodies = [((5.0, 0.0), (0.0, 0.0)), ((-2.5, 4.33), (1.5, -2.6))]
    return lines, n, bodies


def excess_over_caps(v, bodies):
    """How far the velocity v exceeds the worst of cap_approach's caps for these bodies (m/s)."""
    worst = -np.inf
    for (rx, ry), (ox, oy) in bodies:
        d = math.hypot(rx, ry)
        closing = ((v[0] - ox) * rx + (v[1] - oy) * ry) / d
        worst = max(worst, closing - math.sqrt(2 * 2.0 * (d - 3.0)))
    return worst


def test_the_caps_together_hold_with_the_nearest_velocity():
    lines, n, bodies = keep_off_scene()
    together = np.array([[8.0, 4.0]])
    obey_together(lines, n, 0, 14.0, np.empty(2), 0, together)
    assert excess_over_caps(together[0], bodies) < 1e-9
    # and it is the nearest such velocity: no point of a fine grid within both caps is nearer
    grid = np.stack(np.meshgrid(np.linspace(-14, 14, 561), np.linspace(-14, 14, 561)), -1).reshape(-1, 2)
    inside = [p for p in grid if excess_over_caps(p, bodies) <= 0.0]
    nearest = min(math.hypot(p[0] - 8.0, p[1] - 4.0) for p in inside)
    assert math.hypot(together[0, 0] - 8.0, together[0, 1] - 4.0) <= nearest + 1e-9


def test_a_drone_heard_is_kept_off_by_the_keep_offs_together():
    # the same two bodies heard on the channel: coaware's command satisfies both caps only jointly
    position = np.array([100.0, 100.0])
    obs = observation(tuple(position), 0, (300, 200), velocity=(0.0, 0.0),
                      neighbours=[(tuple(position + r), v) for r, v in keep_off_scene()[2]])  # fmt: skip
    v, _, _ = decide(Coaware(), obs)
    assert excess_over_caps(v, keep_off_scene()[2]) < 1e-9


def test_heard_clearance_follows_the_drone_s_turn():
    # a drone at 8 m/s heading east turns at 90°/s along an arc of radius 5.1 m while braking;
    # a still drone at (5, -5) lies on the right turn's arc
    obs = observation((0, 0), 0, (0, -300), velocity=(8, 0), neighbours=[((5.0, -5.0), (0.0, 0.0))])
    assert heard_clearance(0, obs, -math.pi / 2, 8.0, 50) < 1.0
    assert heard_clearance(0, obs, math.pi / 2, 8.0, 50) > 6.0
    # braking straight on (8 m at 4 m/s²) passes it 5 m away
    assert heard_clearance(0, obs, 0.0, 0.0, 50) == pytest.approx(5.0, abs=0.05)
    # a heard drone moving with it stays where it is relative to it when it flies straight on
    obs = observation((0, 0), 0, (300, 0), velocity=(8, 0), neighbours=[((0.0, 4.0), (8.0, 0.0))])
    assert heard_clearance(0, obs, 0.0, 8.0, 50) == pytest.approx(4.0)


def test_by_default_a_turn_across_a_heard_drone_waits_too():
    """With the drones heard as agents (the default), the same turn across a still drone waits:
    the reciprocal line alone lets the drone swing round through it."""
    other = (104.0, 96.0)
    ranges = scan((100, 100), 0, obstacles_from(circles=[(110, 125, 2)]), others=[other])
    obs = observation((100, 100), 0, (100, -200), ranges, velocity=(8, 0), neighbours=[(other, (0.0, 0.0))])
    v, _, _ = decide(Coaware(heard_turn_guard=False), obs)
    assert abs(course_of(v)) > 90.0  # the turn back, its arc through the other drone
    v, _, _ = decide(Coaware(), obs)
    assert np.all(v == 0.0)  # braking straight on
