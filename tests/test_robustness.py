"""Fuzzed validation, faults, numerical guards, interruption and the stress command."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmnav
from swarmnav.experiments.stress import random_world, run_stress, stress_world, write_trials
from swarmnav.scenarios.load import ScenarioError, validate

finite = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def valid_scenarios(draw):
    width = draw(st.floats(300, 900))
    height = draw(st.floats(300, 700))
    count = draw(st.integers(1, 6))
    obstacles = []
    for _ in range(draw(st.integers(0, 4))):
        cx = draw(st.floats(0.35 * width, 0.65 * width))
        cy = draw(st.floats(40, height - 40))
        kind = draw(st.sampled_from(["circle", "rectangle", "polygon"]))
        if kind == "circle":
            obstacles.append({"circle": {"center": [cx, cy], "radius": draw(st.floats(1, 25))}})
        elif kind == "rectangle":
            size = [draw(st.floats(2, 40)), draw(st.floats(2, 40))]
            obstacles.append({"rectangle": {"center": [cx, cy], "size": size, "angle": draw(st.floats(0, 180))}})
        else:
            r = draw(st.floats(3, 20))
            obstacles.append(
                {"polygon": [[cx - r, cy - r], [cx + r, cy - r], [cx, cy], [cx + r, cy + r], [cx - r, cy + r]]}
            )
    faults = []
    if draw(st.booleans()):
        kind = draw(st.sampled_from(["lost", "stuck", "comm_loss", "sensor_dropout", "sensor_noise"]))
        fault = {"time": draw(st.floats(0, 8)), "drone": draw(st.integers(1, count)), "kind": kind}
        if kind in ("comm_loss", "sensor_dropout", "sensor_noise"):
            fault["duration"] = draw(st.floats(0.1, 5))
        if kind == "sensor_noise":
            fault["noise_std"] = draw(st.floats(0, 2))
        faults.append(fault)
    return {
        "name": "fuzz",
        "seed": draw(st.integers(0, 2**31 - 1)),
        "arena": {"width": width, "height": height},
        "duration": 10,
        "destination": [0.9 * width, height / 2],
        "swarm": {"count": count, "spawn": {"region": [[10, 10], [0.2 * width, height - 10]], "min_separation": 8}},
        "sensors": {
            "obstacle": {
                "noise_std": draw(st.floats(0, 1)),
                "beams": draw(st.integers(1, 41)),
                "fov": draw(st.floats(10, 360)),
                "dropout": draw(st.floats(0, 0.5)),
            }
        },
        "obstacles": obstacles,
        "faults": faults,
        "controller": {"name": draw(st.sampled_from(["coaware", "forcefield", "direct"]))},
    }


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenarios())
def test_fuzzed_valid_scenarios_run_and_stay_finite(data):
    try:
        scn = validate(data)
    except ScenarioError as exc:  # only geometry clashes (an obstacle on the destination) may refuse
        assert all("inside an obstacle" in p or "spawn" in p for p in exc.problems), exc.problems
        return
    try:
        result = swarmnav.simulate(scn)
    except swarmnav.core.world.WorldError:
        return  # a spawn too crowded around the obstacles: reported to the user as bad input
    m = result.metrics
    assert m["status"] == "completed"
    for column in ("x", "y", "vx", "vy", "heading"):
        assert np.isfinite(result.trajectory.column(column).to_numpy()).all()
    json.dumps(m, allow_nan=False)  # no NaN or inf anywhere in metrics.json


MUTATIONS = [
    (("arena", "width"), st.floats(max_value=0), "arena.width"),
    (("dt",), st.floats(max_value=0), "dt"),
    (("swarm", "count"), st.integers(max_value=0), "swarm.count"),
    (("formation", "spacing"), st.floats(max_value=0), "formation.spacing"),
    (("sensors", "obstacle", "range"), st.floats(max_value=0), "sensors.obstacle.range"),
    (("destination",), st.just([float("nan"), 3.0]), "destination[0]"),
    (("safety", "safe_distance"), st.sampled_from([float("inf"), -1.0, "far"]), "safety.safe_distance"),
    (("swarm", "drone", "max_speed"), st.floats(max_value=0), "swarm.drone.max_speed"),
    (("sensors", "obstacle", "dropout"), st.floats(min_value=1.01, max_value=1e9), "sensors.obstacle.dropout"),
    (("bogus_key",), finite, "bogus_key"),
]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(range(len(MUTATIONS))).flatmap(lambda k: st.tuples(st.just(k), MUTATIONS[k][1])))
def test_fuzzed_invalid_scenarios_name_the_field(case):
    k, value = case
    path, _, field = MUTATIONS[k]
    data = {
        "name": "fuzz",
        "destination": [650, 250],
        "swarm": {"drone": {}},
        "sensors": {"obstacle": {}},
        "arena": {"width": 700, "height": 500},
        "formation": {},
        "safety": {},
    }
    node = data
    for part in path[:-1]:
        node = node.setdefault(part, {})
    node[path[-1]] = value
    with pytest.raises(ScenarioError) as info:
        validate(data)
    assert any(p.startswith(field) for p in info.value.problems), info.value.problems


OPEN_YAML = (Path(swarmnav.__file__).parent / "scenarios" / "builtin" / "open.yaml").read_text()


@st.composite
def damaged_files(draw):
    """A built-in scenario file with characters deleted, replaced or inserted, or any text at all."""
    if draw(st.booleans()):
        return draw(st.text(max_size=200))
    text = list(OPEN_YAML)
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(text) - 1))
        edit = draw(st.sampled_from(["delete", "replace", "insert"]))
        char = draw(st.sampled_from(list(":{}[],-#'\"\n .0123456789abcxyz") + ["nan", "-1e9", "\t", "&a", "*a"]))
        if edit == "delete":
            del text[at]
        elif edit == "replace":
            text[at] = char
        else:
            text.insert(at, char)
    return "".join(text)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damaged_files())
def test_cli_validates_any_damaged_file_with_exit_0_or_2_and_no_traceback(tmp_path, monkeypatch, capsys, text):
    from swarmnav.cli.app import main

    f = tmp_path / "damaged.yaml"
    f.write_text(text)
    monkeypatch.setattr(sys, "argv", ["swarmnav", "validate", str(f)])
    monkeypatch.setattr("faulthandler.enable", lambda: None)  # the captured stderr has no file descriptor
    with pytest.raises(SystemExit) as done:
        main()
    out = capsys.readouterr()
    assert done.value.code in (0, 2), out
    assert "Traceback" not in out.err + out.out
    if done.value.code == 2:
        assert "error" in out.err


def test_cli_bad_files_exit_2_from_a_new_process(tmp_path):
    for k, text in enumerate(["name: x\ndt: -1\ndestination: [1, 1]\n", "{{{", "[]"]):
        f = tmp_path / f"b{k}.yaml"
        f.write_text(text)
        done = subprocess.run([sys.executable, "-m", "swarmnav", "validate", str(f)], capture_output=True, text=True)
        assert done.returncode == 2 and "Traceback" not in done.stderr and "error:" in done.stderr


# --- faults ------------------------------------------------------------------------------


def run_with(fault, **params):
    scn = swarmnav.load_scenario("forest", [f"faults=[{fault}]"])
    return swarmnav.simulate(scn, seed=3, **params)


@pytest.mark.parametrize(
    "fault",
    [
        "{time: 20, drone: 1, kind: lost}",
        "{time: 20, drone: 3, kind: stuck}",
        "{time: 20, drone: 2, kind: comm_loss, duration: 5}",
        "{time: 20, drone: 2, kind: sensor_dropout, duration: 5}",
        "{time: 20, drone: 2, kind: sensor_noise, duration: 10, noise_std: 0.5}",
    ],
)
def test_every_fault_kind_is_survived(fault):
    m = run_with(fault).metrics
    assert m["status"] == "completed"
    assert m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0
    assert m["all_arrived"]
    assert m["formation_recovered"] is not None


def test_comm_loss_makes_the_drone_lead_itself_for_the_duration():
    result = run_with("{time: 20, drone: 2, kind: comm_loss, duration: 5}")
    t = result.trajectory
    drone, time_, leader = (t.column(c).to_numpy() for c in ("drone", "t", "leader"))
    during = (drone == 2) & (time_ > 20.05) & (time_ < 24.9)
    assert (leader[during] == 2).all()  # leads itself while the link is down
    after = (drone == 2) & (time_ > 26)
    assert (leader[after] == 1).any()  # and rejoins


def test_sensor_faults_change_what_is_sensed():
    seen = {}

    class Spy(swarmnav.PerDroneController):
        name = "spy"

        def act_one(self, o):
            seen.setdefault(round(o.t, 2), []).append(o.ranges.copy())
            return swarmnav.Command((0.0, 0.0), "self_lead")

    scn = swarmnav.load_scenario(
        "open",
        [
            "swarm.count=1",
            "swarm.positions=[[100, 250]]",
            "obstacles=[{rectangle: {center: [125, 250], size: [10, 200]}}]",
            "faults=[{time: 1, drone: 1, kind: sensor_dropout, duration: 1},"
            " {time: 3, drone: 1, kind: sensor_noise, duration: 1, noise_std: 1.0}]",
            "duration=5",
        ],
    )
    swarmnav.simulate(scn, controller=Spy())
    assert np.isfinite(seen[0.5][0]).any()
    assert np.isinf(seen[1.5][0]).all()  # dropout: nothing returns
    clean, noisy = seen[2.5][0], seen[3.5][0]
    assert np.allclose(clean[np.isfinite(clean)], np.round(clean[np.isfinite(clean)], 6))
    assert np.nanstd(noisy[np.isfinite(noisy)] - clean[np.isfinite(noisy)]) > 0.3


@pytest.mark.parametrize("failsafe", ["hold", "none"])
def test_a_blind_drone_holds_its_position_unless_told_not_to(failsafe):
    # drone 1 flies at a wall; its sensor drops out 15 m short of it. Holding, it stops and goes on
    # once the sensor is back; flying the controller's command blind, it hits the wall
    scn = swarmnav.load_scenario(
        "open",
        [
            "swarm.count=1",
            "swarm.positions=[[100, 250]]",
            "destination=[300, 250]",
            "obstacles=[{rectangle: {center: [150, 250], size: [4, 60]}}]",
            f"swarm.drone.sensor_failsafe={failsafe}",
            "faults=[{time: 3.5, drone: 1, kind: sensor_dropout, duration: 6}]",
            "duration=60",
        ],
    )
    result = swarmnav.simulate(scn, seed=0)
    t = result.trajectory
    time_, mode, vx, vy = (t.column(c).to_numpy(zero_copy_only=False) for c in ("t", "mode", "vx", "vy"))
    during = (time_ > 3.55) & (time_ < 9.45)
    if failsafe == "hold":
        assert (mode[during] == "hold").all()
        assert np.hypot(vx, vy)[(time_ > 7) & (time_ < 9.45)].max() < 1e-9  # stopped
        assert "hold" not in set(mode[time_ > 9.6])
        assert result.metrics["obstacle_collisions"] == 0 and result.metrics["all_arrived"]
    else:
        assert "hold" not in set(mode)
        assert result.metrics["obstacle_collisions"] > 0


def test_reattach_option_recovers_the_queue_after_a_middle_drone_is_lost():
    fault = "{time: 30, drone: 3, kind: lost}"
    failsafe = swarmnav.simulate(swarmnav.load_scenario("open", [f"faults=[{fault}]"]), seed=1).metrics
    reattach = swarmnav.simulate(
        swarmnav.load_scenario("open", [f"faults=[{fault}]", "formation.reattach=true"]), seed=1
    ).metrics
    assert reattach["formation_recovered"]
    assert failsafe["all_arrived"] and reattach["all_arrived"]
    if failsafe["formation_recovered"]:
        assert reattach["formation_recovery_s"] <= failsafe["formation_recovery_s"]


# --- guards, interruption, stress ---------------------------------------------------------


class Absurd(swarmnav.PerDroneController):
    name = "absurd"

    def act_one(self, o):
        return swarmnav.Command((1e9, 0.0), "self_lead")


def test_absurd_command_is_an_error_naming_drone_step_and_value():
    m = swarmnav.simulate("open", controller=Absurd(), seed=1).metrics
    assert m["status"] == "error" and "drone 1" in m["error"] and "step 0" in m["error"] and "1000000000" in m["error"]


def test_ctrl_c_during_a_compiled_run_writes_what_it_has(tmp_path):
    """Ctrl-C lands between compiled chunks, where the progress callback runs: raise it there."""

    def interrupt_after_a_while(done, total):
        if done >= 100:
            raise KeyboardInterrupt

    scn = swarmnav.load_scenario("fleet", ["swarm.count=50"])
    result = swarmnav.core.engine.Simulation(scn, seed=1).run(progress=interrupt_after_a_while)
    assert result.metrics["status"] == "interrupted"
    assert 100 <= result.metrics["steps"] < scn.steps
    out = result.save(tmp_path / "r")
    assert json.loads((out / "metrics.json").read_text())["status"] == "interrupted"
    assert result.trajectory.column("t").to_numpy().max() == pytest.approx(result.metrics["steps"] * scn.dt)


@pytest.mark.parametrize("seed", range(20))
def test_random_worlds_keep_a_corridor_from_spawn_to_destination(seed):
    # experiments/stress.py: no obstacle within CORRIDOR of the straight line from the spawn box's
    # centre to the destination, so that a way always exists; every obstacle inside the arena
    from shapely.geometry import LineString, Point, Polygon, box

    from swarmnav.core.world import rectangle_corners
    from swarmnav.experiments.stress import CORRIDOR

    scn = random_world(seed)
    (x0, y0), (x1, y1) = scn.swarm.spawn.region
    line = LineString([((x0 + x1) / 2, (y0 + y1) / 2), tuple(scn.destination)])
    arena = box(0, 0, scn.arena.width, scn.arena.height)
    assert scn.obstacles
    for o in scn.obstacles:
        if o.circle is not None:
            shape = Point(*o.circle.center).buffer(o.circle.radius)
        elif o.rectangle is not None:
            shape = Polygon(rectangle_corners(o.rectangle.center, o.rectangle.size, o.rectangle.angle))
        else:
            shape = Polygon(o.polygon)
        assert shape.distance(line) >= CORRIDOR - 1e-6
        assert arena.contains(shape)


def test_stress_summary_and_failing_worlds(tmp_path):
    summary, trials = run_stress(4, controller="direct", workers=1, out=tmp_path)
    assert summary["trials"] == 4 and len(trials) == 4
    assert summary["runs_clean"] + len(summary["failing_seeds"]) == 4
    # the seeds named are those of the worlds that hold the extremes
    by_seed = {t.seed: t for t in trials}
    assert by_seed[summary["min_clearance_seed"]].min_clearance == summary["min_clearance_m"]
    assert summary["min_clearance_m"] == min(t.min_clearance for t in trials if t.min_clearance is not None)
    if summary["worst_formation_recovery_s"] is not None:
        assert by_seed[summary["worst_formation_recovery_seed"]].recovery == summary["worst_formation_recovery_s"]
    written = sorted(p.name for p in (tmp_path / "failing").glob("*.yaml")) if summary["failing_seeds"] else []
    assert len(written) == len(summary["failing_seeds"])
    for name in written:  # a failing world replays as a scenario file
        assert swarmnav.load_scenario(tmp_path / "failing" / name).name.startswith("stress-")


def test_stress_applies_overrides_to_every_world_and_writes_a_row_per_world(tmp_path):
    summary, trials = run_stress(3, controller="direct", first_seed=5, workers=1, overrides=["swarm.count=2"])
    assert summary["overrides"] == ["swarm.count=2"]
    assert [t.scenario["swarm"]["count"] for t in trials] == [2, 2, 2]
    assert stress_world(6, 0.3).model_dump() == random_world(6, 0.3).model_dump()  # no overrides: the world as drawn
    rows = list(csv.DictReader(write_trials(trials[::-1], tmp_path / "trials.csv").open()))
    assert [int(r["seed"]) for r in rows] == [5, 6, 7]  # in seed order, whatever order they came in
    for row, t in zip(rows, trials, strict=True):
        assert (row["clean"] == "True") == t.clean and int(row["collisions"]) == t.collisions
        assert float(row["min_clearance_m"]) == t.min_clearance  # written exactly, not rounded
        assert row["formation_recovery_s"] == ("" if t.recovery is None else repr(t.recovery))


WORLDS = Path(__file__).parent / "worlds"
# Each world below was kept because it once failed, and each test asserts the good outcome with
# today's defaults, and with the setting it is about where one still exists. What a rule changed
# is measured in benchmarks/RESULTS.md, not required to fail here.


def clean(m: dict) -> bool:
    return m["all_arrived"] and m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0


def test_replayed_stress_world_no_longer_deadlocks():
    # stress-1272 (written by `swarmnav stress`): the queue stopped in front of a wall and,
    # after its second drone got stuck, drone 3 turned back and forth on the spot for 550 s: a
    # post beside it and a far wall 150° away were merged into one obstacle because the far
    # wall's end was out of range (edges.merge_close_obstacles now keeps them apart)
    result = swarmnav.simulate(swarmnav.load_scenario(WORLDS / "stress-1272.yaml"))
    m = result.metrics
    assert m["arrived"] == 6 and m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0


def test_a_turn_on_the_spot_that_flips_with_the_view_goes_on_the_way_it_began():
    # stress-44571 (clean, seeds 40,000 on, 2026-12-21): follower 4 of 7 in a pocket between two
    # polygons, stopped, its destination east. Turning left toward a course back west, it chose
    # one round the southern polygon once it faced 67-76°; turning right toward that, it chose
    # west again once it faced 22-31°: it turned back and forth on the spot for 550 s, and the
    # three behind it waited. turn_one_way keeps a turn on the spot going the way it began, with
    # today's aware_dwell and with the 5 s that brought the drone there
    world = WORLDS / "stress-44571.yaml"
    for overrides in ([], ["controller.params.aware_dwell=5"]):
        m = swarmnav.simulate(swarmnav.load_scenario(world, overrides)).metrics
        assert clean(m), overrides
        assert m["longest_stall_s"] < 10.0


def pocket(radii: tuple[float, float], gap: float, clearance: float, goal_deg: float) -> dict:
    """Two circles ``gap`` apart (too narrow to fly: 2 f_s + d_u is 4.5 m) with their mouth to the
    east, a drone in the nook between them ``clearance`` from each, its destination 140 m away
    at ``goal_deg`` (0: straight through the mouth)."""
    r1, r2 = radii
    span = r1 + r2 + gap
    a, b = r1 + clearance, r2 + clearance
    along = (a * a - b * b + span * span) / (2.0 * span)
    x, y = 150.0 - math.sqrt(a * a - along * along), 150.0 + along
    goal = math.radians(goal_deg)
    return {
        "name": "pocket", "seed": 0, "duration": 90, "arena": {"width": 300, "height": 330},
        "destination": [x + 140.0 * math.cos(goal), y + 140.0 * math.sin(goal)],
        "swarm": {"count": 1, "positions": [[x, y]]},
        "obstacles": [{"circle": {"center": [150.0, 150.0], "radius": r1}},
                      {"circle": {"center": [150.0, 150.0 + span], "radius": r2}}],
    }  # fmt: skip


POCKETS = [
    (radii, gap, clearance, goal)
    for radii in ((7.5, 6.8), (5.0, 5.0), (10.0, 6.0))
    for gap in (3.0, 3.5, 4.0)
    for clearance in (2.4, 3.0, 4.0)
    for goal in range(-60, 61, 30)
]


def test_a_drone_in_a_pocket_turns_round_and_leaves_it():
    # the 10,000-drone fleet, seed 3 (2026-12-25): drone 2380, leading itself, stood 2.4 m from
    # two circles 3.3 m apart, its destination beyond them. Turning on the spot, it saw the gap's
    # far side come into view and go out of it, and least deviation switched its side each time:
    # it turned back and forth for good. On the spot (turn_one_way) the side is kept
    stalled = []
    for case in POCKETS:
        m = swarmnav.simulate(validate(pocket(*case))).metrics
        assert m["obstacle_collisions"] == 0, case
        if not m["all_arrived"]:
            stalled.append(case)
    assert stalled == []
    # the paper's rule, the side chosen afresh at every step, stalls in half of these pockets (68
    # of 135); the turn kept one way without the side kept, in 53
    rule_off = [c for c in POCKETS if not swarmnav.simulate(
        validate({**pocket(*c), "controller": {"name": "coaware", "params": {"turn_one_way": False}}})
    ).metrics["all_arrived"]]  # fmt: skip
    assert len(rule_off) > len(POCKETS) / 4


@pytest.mark.parametrize("world", ["stress-68374-noise.yaml", "stress-14660-noise.yaml"])
def test_a_drone_beside_an_obstacle_is_not_turned_back_through_it(world):
    # noisy stress worlds (noise 0.3, 2026-12-22) where a follower at 8 m/s, 2-3 m beside an
    # obstacle, was once sent back the short way, through the obstacle's side: the turn guard and
    # Algorithm 4's margin keep it f_s less a beam's noise clear (drone 2 of 14660 is stuck by a
    # fault)
    m = swarmnav.simulate(swarmnav.load_scenario(WORLDS / world)).metrics
    assert clean(m)  # every drone that can still fly arrives
    assert m["min_obstacle_clearance_m"] >= 1.5, m["min_obstacle_clearance_m"]


@pytest.mark.parametrize("world", ["ring-swap-12.yaml", "ring-swap-20.yaml"])
def test_drones_swapping_across_a_ring_meet_and_part(world):
    # ring swaps (2026-12-22): in ring-swap-12 two pairs ended up side by side, each drone's
    # destination behind it on the other's side, and flew off together; in ring-swap-20 drones 14
    # and 15, 3.7 m apart at 4-5 m/s, were sent back within a step of each other toward each other
    # and met. With the drones heard as agents (reciprocal) and the heard-turn guard, all arrive
    m = swarmnav.simulate(swarmnav.load_scenario(WORLDS / world)).metrics
    assert clean(m)


def test_a_drone_turning_on_the_spot_keeps_its_side():
    # stress-21006: five drones met near the spawn; drone 2, turning on the spot, brought a
    # drone into and out of its view's edge at every step, and the view-edge rule switched its
    # side at every step with it: it never turned far enough to move, and the four behind it
    # waited for 590 s (CoawareParams.side_dwell holds a side for 0.5 s). Since Algorithm 4's
    # gap priority (a gap on one side of the blocking cone is taken), the deadlock does not recur
    # even with side_dwell=0
    world = WORLDS / "stress-21006.yaml"
    for overrides in ([], ["controller.params.side_dwell=0"]):
        m = swarmnav.simulate(swarmnav.load_scenario(world, overrides)).metrics
        assert clean(m), overrides
