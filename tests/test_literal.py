"""coaware-literal, the paper read as its text supports (docs/method.md, coaware-literal): each of
its three readings on a constructed observation, and what they add up to on the paper's own world."""

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.controllers.coaware import Coaware, CoawareLiteral
from swarmnav.testing import decide, observation

DEST = (600.0, 100.0)


def test_algorithm_2_pursues_the_leader_along_the_bearing_to_it():
    # eqs. 1-3: "the estimated distance and angle each drone has w.r.t. its neighbours": the bearing
    # is the leader's own, and the speed v_L + k (d - spacing)
    obs = observation((100, 100), 0, DEST, leader=(115, 105), leader_velocity=(8, 0), leader_heading_deg=0)
    v, mode, following = decide(CoawareLiteral(), obs)
    assert (mode, following) == ("formation", True)
    d = math.hypot(15, 5)
    assert math.atan2(v[1], v[0]) == pytest.approx(math.atan2(5, 15))
    assert np.hypot(*v) == pytest.approx(8.0 + 0.8 * (d - 12.0))
    # coaware pursues its leader in a queue too
    v_coaware, _, _ = decide(Coaware(), obs)
    assert math.atan2(v_coaware[1], v_coaware[0]) == pytest.approx(math.atan2(5, 15))


def test_the_old_slot_reading_is_an_option():
    obs = observation((100, 100), 0, DEST, leader=(115, 105), leader_velocity=(8, 0), leader_heading_deg=0)
    v, _, _ = decide(CoawareLiteral(slot_steering=True, lead_time=0.0), obs)
    # the slot 12 m behind the leader: (103, 105), straight from the drone
    assert math.atan2(v[1], v[0]) == pytest.approx(math.atan2(5, 3))
    # 1 s ahead (lead_time): where the slot will be at the leader's velocity
    v_slot, _, _ = decide(Coaware(slot_steering=True), obs)
    assert math.atan2(v_slot[1], v_slot[0]) == pytest.approx(math.atan2(5, 3 + 8 * 1.0), abs=0.05)


@pytest.fixture(scope="module")
def paper_runs():
    from swarmnav.experiments.batches import Variant, run_variants

    scn = swarmnav.load_scenario("paper")
    return run_variants(scn, [Variant("faithful", "coaware-literal")], list(range(10)), workers=1, keep_results=False)


def test_the_paper_read_faithfully_arrives_without_contact_and_keeps_its_formation(paper_runs):
    for run in paper_runs["faithful"]:
        m = run.metrics
        assert m["all_arrived"], run.seed
        assert m["obstacle_collisions"] == m["drone_collisions"] == 0, run.seed
        assert m["formation_time_s"] is not None and m["formation_time_s"] < 60.0, run.seed
        for drone, entry in m["per_drone"].items():
            if drone != "1":  # the paper's Table 2: sigma2 < sigma1 for every follower
                assert entry["sigma_after"] < entry["sigma_before"], (run.seed, drone)
