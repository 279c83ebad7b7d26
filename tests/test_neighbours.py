"""The neighbour channel (what a drone hears of the others by radio) and the orca controller that
uses it, in real runs."""

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.codes import MODES
from swarmnav.controllers.orca import Orca
from swarmnav.core.records import Commands
from swarmnav.testing import decide, observation


class Listener(swarmnav.Controller):
    """Flies every drone east at 3 m/s and keeps what each one heard, step by step."""

    name = "listener"

    def reset(self, n_drones, config):
        self.heard = []

    @property
    def wanted_neighbours(self):
        return 0  # the scenario says how many

    def act(self, obs):
        self.heard.append((obs.t, obs.neighbour_count.copy(), obs.neighbour_id.copy(), obs.neighbour_position.copy(),
                           obs.position.copy()))  # fmt: skip
        out = Commands.empty(obs.position.shape[0])
        out.velocity[:, 0] = 3.0 + 0.1 * np.arange(obs.position.shape[0])  # they drift apart
        out.mode[:] = MODES.index("self_lead")
        return out


def listen(overrides):
    """What every drone heard at every step of a run of ``open`` with the channel's ``overrides``."""
    scn = swarmnav.load_scenario("open", ["swarm.count=8", "duration=6", "swarm.spawn.region=[[20, 150], [180, 350]]",
                                          *overrides])  # fmt: skip
    listener = Listener()
    result = swarmnav.simulate(scn, controller=listener, seed=3)
    assert result.metrics["status"] == "completed", result.metrics.get("error")
    return listener.heard, result


def test_each_drone_hears_its_k_nearest_within_range_nearest_first_with_the_delay():
    k, delay, reach = 3, 4, 120.0
    heard, _ = listen([f"sensors.neighbour.max_neighbours={k}", f"sensors.neighbour.delay={delay}",
                       f"sensors.neighbour.range={reach}"])  # fmt: skip
    positions = [h[4] for h in heard]  # where every drone was at each step
    checked = 0
    for step, (_, count, ids, rel, pos) in enumerate(heard):
        sent = positions[max(0, step - delay)]
        for i in range(pos.shape[0]):
            d = np.hypot(*(sent - pos[i]).T)
            d[i] = np.inf
            expected = [j + 1 for j in np.argsort(d, kind="stable") if d[j] < reach][:k]
            assert ids[i, : count[i]].tolist() == expected, (step, i)
            for m, j in enumerate(expected):
                assert rel[i, m] == pytest.approx(sent[j - 1] - pos[i])  # where it was, relative to me now
            checked += count[i]
    assert checked > 100


def test_a_crowd_hears_its_k_nearest_when_drones_leave_the_grid():
    """120 drones over a few cells of the drone grid, flying east out of the arena and out of the
    grid (whose edge cells then hold drones beyond them): each still hears exactly its 8 nearest,
    though the search skips cells whose nearest point lies beyond the 8th."""
    k, delay = 8, 2
    crowd = ["swarm.count=120", "duration=30", "arena.width=300", "arena.height=300", "destination=[290, 150]",
             "swarm.spawn.region=[[150, 20], [295, 280]]", "swarm.spawn.min_separation=6"]  # fmt: skip
    channel = [f"sensors.neighbour.max_neighbours={k}", f"sensors.neighbour.delay={delay}"]
    scn = swarmnav.load_scenario("open", crowd + channel)
    listener = Listener()
    result = swarmnav.simulate(scn, controller=listener, seed=1)
    assert result.metrics["status"] == "completed", result.metrics.get("error")
    positions = [h[4] for h in listener.heard]
    reach = scn.sensors.neighbour.range
    beyond = 0
    for step, (_, count, ids, _, pos) in enumerate(listener.heard):
        sent = positions[max(0, step - delay)]
        beyond += int((pos[:, 0] > scn.arena.width + 2 * scn.sensors.obstacle.range).sum())
        for i in range(pos.shape[0]):
            d = np.hypot(*(sent - pos[i]).T)
            d[i] = np.inf
            expected = [j + 1 for j in np.argsort(d, kind="stable") if d[j] < reach][:k]
            assert ids[i, : count[i]].tolist() == expected, (step, i)
    assert beyond > 1000  # drone-steps outside the grid, whose edge is within two cells of the arena's


def test_lost_messages_are_drawn_from_the_seed():
    full, _ = listen(["sensors.neighbour.max_neighbours=7", "sensors.neighbour.range=1000"])
    half, _ = listen(
        ["sensors.neighbour.max_neighbours=7", "sensors.neighbour.range=1000", "sensors.neighbour.loss=0.5"]
    )
    again, _ = listen(["sensors.neighbour.max_neighbours=7", "sensors.neighbour.range=1000",
                       "sensors.neighbour.loss=0.5"])  # fmt: skip
    none, _ = listen(["sensors.neighbour.max_neighbours=7", "sensors.neighbour.range=1000", "sensors.neighbour.loss=1"])
    total = sum(h[1].sum() for h in full)
    assert total == len(full) * 8 * 7  # everyone hears everyone
    share = sum(h[1].sum() for h in half) / total
    assert 0.4 < share < 0.6
    assert [h[2].tolist() for h in half] == [h[2].tolist() for h in again]  # the same seed, the same losses
    assert sum(h[1].sum() for h in none) == 0


def test_comm_loss_cuts_a_drone_off_both_ways():
    fault = "faults=[{drone: 2, kind: comm_loss, time: 0.0, duration: 100}]"
    heard, _ = listen(["sensors.neighbour.max_neighbours=7", "sensors.neighbour.range=1000", fault])
    for _, count, ids, _, _ in heard:
        assert count[1] == 0
        assert all(2 not in ids[i, : count[i]].tolist() for i in range(8))


def test_the_channel_is_off_unless_asked_for():
    heard, result = listen([])
    assert all(h[2].shape[1] == 0 for h in heard)
    assert result.metrics["status"] == "completed"


@pytest.mark.parametrize("seed", [0, 1])
def test_orca_crosses_the_antipodal_circle_without_a_collision(seed):
    m = swarmnav.simulate("crossing", controller="orca", seed=seed).metrics
    assert m["all_arrived"] and m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0
    # ORCA keeps its radius (half the width plus f_s) from the others: 2 × 2.25 − 0.5 m between bodies
    assert m["min_separation_m"] >= 2 * (0.25 + 2.0) - 0.5 - 0.05


def test_orca_does_not_head_into_a_wall_it_sees():
    # a wall 6 m ahead across every forward beam; the goal beyond it
    angles = np.radians(np.linspace(-90, 90, 31))
    ranges = np.where(np.abs(angles) < math.radians(60), 6.0 / np.cos(angles), np.inf)
    obs = observation((0.0, 0.0), 0.0, (100.0, 0.0), ranges, velocity=(8.0, 0.0))
    velocity, mode, _ = decide(Orca(), obs)
    radius, tau_obst = 0.25 + 2.0, 2.0
    # ORCA's obstacle half-plane: no faster toward the wall than closing the gap in tau_obst
    assert velocity[0] <= (6.0 - radius) / tau_obst + 1e-6
    assert mode == "avoidance"


def test_orca_yields_to_a_drone_it_hears_head_on():
    obs = observation((0.0, 0.0), 0.0, (100.0, 0.0), velocity=(6.0, 0.0), neighbours=[((20.0, 0.0), (-6.0, 0.0))])
    velocity, mode, _ = decide(Orca(), obs)
    assert abs(velocity[1]) > 0.5 and mode == "avoidance"  # it turns aside (each takes half)
    alone = observation((0.0, 0.0), 0.0, (100.0, 0.0), velocity=(6.0, 0.0))
    velocity, mode, _ = decide(Orca(), alone)
    assert velocity[1] == pytest.approx(0.0, abs=0.06) and mode == "self_lead"  # nothing heard: straight on


def _barrier_holds(obs, velocity, point, alpha, ds, gamma):
    """-Δpᵀ a ≤ b for the obstacle point (the certificate's own inequality)."""
    from swarmnav.controllers.cbf import _barrier_b

    p, v = obs.position[0], obs.velocity[0]
    a = (np.asarray(velocity) - v) / obs.config.dt
    dp = p - np.asarray(point)
    return -dp @ a <= _barrier_b(dp[0], dp[1], v[0], v[1], alpha, ds, gamma) + 1e-6


def test_cbf_passes_a_safe_command_and_brakes_for_a_wall_by_its_certificate():
    from swarmnav.controllers.cbf import Cbf

    free = observation((0.0, 0.0), 0.0, (100.0, 0.0), velocity=(8.0, 0.0))
    velocity, mode, _ = decide(Cbf(), free)
    assert velocity == pytest.approx((8.0, 0.0), abs=1e-9) and mode == "self_lead"  # nothing in the way
    angles = np.radians(np.linspace(-90, 90, 31))
    # 5 m/s at a wall 9 m ahead: still safe (it can stop f_s short at half its max_accel), but
    # only if it brakes now at 1.9 m/s² or more
    ranges = np.where(np.abs(angles) < math.radians(60), 9.0 / np.cos(angles), np.inf)
    walled = observation((0.0, 0.0), 0.0, (100.0, 0.0), ranges, velocity=(5.0, 0.0))
    velocity, mode, _ = decide(Cbf(), walled)
    assert (5.0 - velocity[0]) / walled.config.dt > 1.9 and mode == "avoidance"  # it brakes
    config = walled.config
    alpha, ds, gamma = 0.5 * config.max_accel, config.width / 2 + config.safe_distance, 0.01
    for b in np.flatnonzero(np.isfinite(ranges)):
        point = (ranges[b] * math.cos(angles[b]), ranges[b] * math.sin(angles[b]))
        assert _barrier_holds(walled, velocity, point, alpha, ds, gamma), b


@pytest.mark.parametrize("scenario", ["crossing", "gap", "forest"])
def test_cbf_keeps_every_drone_clear(scenario):
    m = swarmnav.simulate(scenario, controller="cbf", seed=0).metrics
    assert m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0
    # the drones keep D_s = width + f_s between centres, less what the unicycle's lag costs
    assert m["min_separation_m"] > 1.5


def test_cbf_with_conflicting_barriers_still_commands_a_finite_velocity():
    from swarmnav.controllers.cbf import Cbf

    # 8 m/s, 6 m from a wall: it can no longer stop f_s short (the QP is infeasible)
    angles = np.radians(np.linspace(-90, 90, 31))
    ranges = np.where(np.abs(angles) < math.radians(60), 6.0 / np.cos(angles), np.inf)
    obs = observation((0.0, 0.0), 0.0, (100.0, 0.0), ranges, velocity=(8.0, 0.0))
    velocity, mode, _ = decide(Cbf(), obs)
    assert np.isfinite(velocity).all() and velocity[0] < 8.0 and mode == "avoidance"


def test_the_safety_filter_makes_any_controller_keep_clear(tmp_path):
    plain = swarmnav.simulate("forest", controller="direct", seed=0)
    filtered_scenario = swarmnav.load_scenario("forest", ["controller.safety_filter=cbf"])
    filtered = swarmnav.simulate(filtered_scenario, controller="direct", seed=0)
    assert plain.metrics["obstacle_collisions"] > 0  # direct has no avoidance of its own
    assert filtered.metrics["obstacle_collisions"] == 0 and filtered.metrics["drone_collisions"] == 0
    assert filtered.metrics["all_arrived"]
    assert "avoidance" in set(filtered.trajectory.column("mode").to_pylist())  # the filter marks what it changed
    filtered.save(tmp_path)
    again = swarmnav.load_scenario(tmp_path / "scenario.yaml")
    assert again.controller.safety_filter == "cbf"  # the resolved scenario replays with its filter
    assert swarmnav.simulate(again, seed=0).trajectory.equals(filtered.trajectory)


def test_bad_safety_filter_input_is_named():
    with pytest.raises(swarmnav.ScenarioError) as info:
        swarmnav.load_scenario("open", ["controller.safety_filter=cbf", "controller.safety_params={gamma: -1}"])
    assert any(p.startswith("controller.safety_params.gamma") for p in info.value.problems)
    with pytest.raises(swarmnav.ScenarioError) as info:
        swarmnav.load_scenario("open", ["controller.safety_filter=orca"])
    assert any("controller.safety_filter" in p for p in info.value.problems)


def test_vasarhelyi_braking_curve_is_robotsims():
    from swarmnav.controllers.vasarhelyi import braking_curve

    a, p = 2.5, 0.4
    assert braking_curve(-1.0, a, p, 99.0) == 0.0
    assert braking_curve(5.0, a, p, 99.0) == pytest.approx(5.0 * p)  # linear while r p < a / p
    assert braking_curve(30.0, a, p, 99.0) == pytest.approx(math.sqrt(2 * a * 30.0 - a * a / p / p))
    assert braking_curve(30.0, a, p, 3.0) == 3.0  # never more than the difference itself
    # continuous where the two parts meet (r p = a / p)
    r = a / p / p
    assert braking_curve(r - 1e-9, a, p, 99.0) == pytest.approx(braking_curve(r + 1e-9, a, p, 99.0), abs=1e-6)


def test_vasarhelyi_repels_a_close_drone_and_turns_from_a_wall_in_view():
    from swarmnav.controllers.vasarhelyi import Vasarhelyi

    alone = observation((0.0, 0.0), 0.0, (100.0, 0.0), velocity=(8.0, 0.0))
    free, _, _ = decide(Vasarhelyi(), alone)
    close = observation((0.0, 0.0), 0.0, (100.0, 0.0), velocity=(8.0, 0.0), neighbours=[((0.0, 4.0), (8.0, 0.0))])
    pushed, _, _ = decide(Vasarhelyi(), close)
    assert pushed[1] < free[1] - 0.5  # away from the drone on its left
    angles = np.radians(np.linspace(-90, 90, 31))
    ranges = np.where(np.abs(angles) < math.radians(60), 10.0 / np.cos(angles), np.inf)
    walled = observation((0.0, 0.0), 0.0, (100.0, 0.0), ranges, velocity=(8.0, 0.0))
    turned, _, _ = decide(Vasarhelyi(), walled)
    assert turned[0] < 0.0  # the shill agent on the wall 10 m ahead sends it back


def test_vasarhelyi_flies_the_open_queue_and_the_crossing_clean():
    for scenario in ("open", "crossing"):
        m = swarmnav.simulate(scenario, controller="vasarhelyi", seed=0).metrics
        assert m["all_arrived"] and m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0, scenario
