"""Collisions have consequences (Scenario.collisions, core/collisions.py): a drone that touches an
obstacle or another drone stops where it hit, for good, its body staying there; it never arrives,
and the drones that followed it take the fail-safe. ``pass`` keeps counting the contact only."""

from __future__ import annotations

import numpy as np
import pytest

import swarmnav

ONE_AT_THE_WALL = ["swarm.count=1", "swarm.positions=[[300, 250]]", "destination=[600, 250]", "duration=60"]


def last_rows(result) -> dict[int, dict]:
    t, d, x, y, mode = (result.trajectory.column(c).to_pylist() for c in ("t", "drone", "x", "y", "mode"))
    out: dict[int, dict] = {}
    for row in zip(t, d, x, y, mode, strict=True):
        out[row[1]] = {"t": row[0], "x": row[2], "y": row[3], "mode": row[4]}
    return out


def test_a_drone_that_flies_into_a_wall_stays_where_it_hit_and_never_arrives():
    result = swarmnav.simulate(swarmnav.load_scenario("wall", ONE_AT_THE_WALL), controller="direct", seed=0)
    m = result.metrics
    assert m["crashed_drones"] == 1 and m["arrived"] == 0 and not m["all_arrived"]
    (crash,) = m["crashes"]
    assert crash["drone"] == 1 and crash["obstacle"] == 0
    assert 394.0 <= crash["x"] <= 396.0  # its body touching the wall's face at x = 395
    end = last_rows(result)[1]
    assert end["mode"] == "crashed" and (end["x"], end["y"]) == pytest.approx((crash["x"], crash["y"]))
    assert end["t"] == pytest.approx(m["sim_time_s"])  # it stays there to the end of the run
    assert [e["event"] for e in result.events if e["drone"] == 1][-2:] == ["crash", "mode"]


def test_pass_keeps_the_contact_counted_and_the_drone_flying():
    scn = swarmnav.load_scenario("wall", [*ONE_AT_THE_WALL, "collisions.obstacle=pass"])
    m = swarmnav.simulate(scn, controller="direct", seed=0).metrics
    assert m["crashed_drones"] == 0 and m["obstacle_collisions"] == 1 and m["all_arrived"]


def test_two_drones_that_touch_both_crash_and_a_third_meets_their_bodies():
    # direct avoids nothing: drones 1 and 2 meet head-on at x = 400; drone 3 follows drone 1
    scn = swarmnav.load_scenario("open", ["swarm.count=3", "swarm.squad_size=1", "duration=60",
                                          "swarm.positions=[[300, 250], [500, 250], [280, 250]]", "destination=null",
                                          "destinations={points: [[600, 250], [200, 250], [600, 250]]}"])  # fmt: skip
    m = swarmnav.simulate(scn, controller="direct", seed=0).metrics
    first = sorted(m["crashes"], key=lambda c: c["t"])
    assert {first[0]["drone"], first[1]["drone"]} == {1, 2} and first[0]["t"] == first[1]["t"]
    assert {c.get("other") for c in first[:2]} == {1, 2}
    assert m["crashed_drones"] == 3  # drone 3 flies into the two bodies left in its way


def test_the_followers_of_a_crashed_drone_take_the_fail_safe():
    # the queue's head crashes into the wall; its followers no longer see it and lead themselves
    scn = swarmnav.load_scenario("wall", ["swarm.count=3", "swarm.positions=[[330, 250], [318, 250], [306, 250]]",
                                          "destination=[600, 250]", "duration=40"])  # fmt: skip
    result = swarmnav.simulate(scn, controller="direct", seed=0)
    crashed_at = {c["drone"]: c["t"] for c in result.metrics["crashes"]}
    assert 1 in crashed_at
    after = [e for e in result.events if e["event"] == "leader" and e["drone"] == 2 and e["t"] >= crashed_at[1]]
    assert after and after[0]["following"] is False


def test_a_body_left_in_the_way_is_an_obstacle_the_others_sense():
    # a crashed drone stays as a stuck one does (present, not flying): coaware passes such a body
    # in its way, its beams seeing it, and touches nothing
    scn = swarmnav.load_scenario("open", ["swarm.count=2", "swarm.squad_size=1", "duration=120",
                                          "swarm.positions=[[300, 250], [150, 252]]", "destination=[600, 250]",
                                          "faults=[{time: 0.05, drone: 1, kind: stuck}]"])  # fmt: skip
    m = swarmnav.simulate(scn, controller="coaware", seed=0).metrics
    assert m["all_arrived"] and m["drone_collisions"] == 0 and m["min_separation_m"] > 1.0


@pytest.mark.parametrize("controller", ["coaware", "orca"])
def test_the_paper_scene_does_not_change_for_the_controllers_that_touch_nothing(controller):
    crash = swarmnav.simulate("paper", controller=controller, seed=4)
    passing = swarmnav.simulate(swarmnav.load_scenario("paper", ["collisions.obstacle=pass", "collisions.drone=pass"]),
                                controller=controller, seed=4)  # fmt: skip
    assert crash.metrics["crashed_drones"] == 0
    assert np.array_equal(crash.trajectory.column("x").to_numpy(), passing.trajectory.column("x").to_numpy())
