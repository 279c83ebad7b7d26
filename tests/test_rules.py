"""The rules of coaware that the paper states or that docs/method.md documents, each on a constructed
scan with coaware's default parameters, so that a rule changed by mistake fails here and not only
in the golden digests."""

import math

import numpy as np
import pytest

from swarmnav.controllers.coaware.course import LEFT, RIGHT, least_deviation_side
from swarmnav.controllers.coaware.decision import Coaware, CoawareParams
from swarmnav.controllers.shared.edges import Groups, Scan, detect_edges, hit_points, merge_close_obstacles
from swarmnav.core.geometry import beam_directions
from swarmnav.sensors.range import beam_angles
from swarmnav.testing import decide, observation, obstacles_from, scan

DEFAULTS = CoawareParams()
PARAMS = Coaware.ParamsTuple(**{k: float(v) for k, v in DEFAULTS.model_dump().items()})
BEAMS, FOV = 31, 180.0
BEAM_STEP = math.radians(FOV / (BEAMS - 1))
GAP_NEEDED = 2 * 2.0 + 0.5  # 2 f_s + d_u of the built-ins


def two_posts(seen_gap: float) -> tuple[Scan, Groups, int]:
    """Two one-beam obstacles on beams 14 and 16, ``seen_gap`` apart where the sensor saw them end."""
    beta = beam_angles(BEAMS, FOV)
    r = np.full(BEAMS, np.inf)
    r[[14, 16]] = seen_gap / (2 * math.sin(BEAM_STEP))
    points = np.empty((2, BEAMS))
    hit_points(r, beam_directions(beta), points)
    scan = Scan(r, beta, points, np.isfinite(r))
    groups = Groups(np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_))
    return scan, groups, detect_edges(scan, 40.0, GAP_NEEDED, 0.5, groups)


def clusters(seen_gap: float) -> int:
    scan, groups, n = two_posts(seen_gap)
    out = Groups(np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.bool_), np.empty(64, np.bool_))
    return merge_close_obstacles(scan, groups, n, GAP_NEEDED, True, out)


def test_the_gap_rule_keeps_apart_obstacles_a_drone_can_pass_between():
    # Algorithm 4, lines 6-10, as docs/method.md reads them: fly through when D_fs >= 2 f_s + d_u
    assert clusters(5.0) == 2  # 5 m passes
    assert clusters(1.02 * GAP_NEEDED) == 2
    assert clusters(0.98 * GAP_NEEDED) == 1  # too narrow: one obstacle, bypassed by its outer edges


def test_a_side_taken_is_kept_until_the_other_deviates_the_hysteresis_less():
    # docs/method.md, remember_side: keep the side chosen before unless the other deviates
    # side_hysteresis less
    h = math.radians(DEFAULTS.side_hysteresis)
    goal, left = 0.0, 1.5  # rad: the left side deviates 1.5 rad from the goal
    # the right side deviates less, but by less than the hysteresis: the left side stays
    assert least_deviation_side(goal, left, -(left - 0.5 * h), LEFT, False, PARAMS) == LEFT
    # by more: the drone switches
    assert least_deviation_side(goal, left, -(left - 1.5 * h), LEFT, False, PARAMS) == RIGHT
    # the same, from the right
    assert least_deviation_side(goal, left - 0.5 * h, -left, RIGHT, False, PARAMS) == RIGHT
    assert least_deviation_side(goal, left - 1.5 * h, -left, RIGHT, False, PARAMS) == LEFT
    # committed (close to an obstacle not wholly in view), it does not switch at all
    assert least_deviation_side(goal, left, -(left - 1.5 * h), LEFT, True, PARAMS) == LEFT


@pytest.mark.parametrize(("left", "right", "side"), [(0.3, -0.6, LEFT), (0.6, -0.3, RIGHT)])
def test_with_no_side_yet_the_least_deviation_wins(left, right, side):
    # Algorithm 4, lines 11-13: "bypass the obstacle with minimal deviation from its original path"
    assert least_deviation_side(0.0, left, right, 0.0, False, PARAMS) == side


@pytest.mark.parametrize("distance", [14.0, 16.0, 17.0])
def test_formation_speed_is_the_leaders_plus_the_gain_times_the_distance_error(distance):
    # eq. 1: the speed follows the distance error to the leader, v_L + k (d - spacing)
    obs = observation((100, 100), 0, (600, 100), leader=(100 + distance, 100), leader_velocity=(8, 0),
                      velocity=(8, 0))  # fmt: skip
    v, mode, _ = decide(Coaware(), obs)
    assert mode == "formation"
    assert float(np.hypot(*v)) == pytest.approx(8.0 + DEFAULTS.formation_gain * (distance - 12.0))


def test_the_stopping_limit_keeps_the_speed_a_stop_short_of_the_first_return_ahead():
    # docs/method.md, stopping_limit: in the avoiding modes v <= sqrt(2 b (D - f_s - d_u/2)), b the
    # braking share of max_accel and D the free way ahead
    wall = obstacles_from(rectangles=[((110, 100), (4, 400), 0)])  # its face 8 m ahead, wider than the view
    obs = observation((100, 100), 0, (300, 300), scan((100, 100), 0, wall), velocity=(8, 0))
    v, mode, _ = decide(Coaware(), obs)
    assert mode == "avoidance"
    b = DEFAULTS.brake_share * obs.config.max_accel
    bound = math.sqrt(2 * b * (8.0 - obs.config.safe_distance - obs.config.width / 2))
    assert float(np.hypot(*v)) <= bound + 1e-6
    # the bound is what holds the drone here: without the rule it is commanded faster
    unlimited, _, _ = decide(Coaware(stopping_limit=False), obs)
    assert float(np.hypot(*unlimited)) > bound
