"""The run contract (docs/outputs.md), determinism, the built-ins, plug-in controllers, and how runs end."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

import swarmnav
from swarmnav.core.engine import Simulation

METRIC_KEYS = {
    "scenario",
    "controller",
    "seed",
    "steps",
    "sim_time_s",
    "wall_time_s",
    "arrived",
    "all_arrived",
    "time_to_destination_s",
    "obstacle_collisions",
    "drone_collisions",
    "min_obstacle_clearance_m",
    "min_separation_m",
    "formation_time_s",
    "formation_kept_fraction",
    "status",
    "per_drone",
    "energy_J",
    "decision_us_mean",
    "decision_us_p99",
}
PER_DRONE_KEYS = {
    "sigma_before",
    "sigma_after",
    "mean_leader_distance",
    "path_length_m",
    "energy_J",
}
COLUMNS = {"t", "drone", "x", "y", "vx", "vy", "heading", "mode", "leader"}


def test_outputs_have_every_key_and_column(open_result, tmp_path):
    out = open_result.save(tmp_path / "run")
    metrics = json.loads((out / "metrics.json").read_text())
    assert METRIC_KEYS <= metrics.keys()
    assert set(metrics["per_drone"]) == {"1", "2", "3", "4", "5"}
    for entry in metrics["per_drone"].values():
        assert PER_DRONE_KEYS <= entry.keys()
    assert metrics["status"] == "completed" and metrics["all_arrived"]
    table = pq.read_table(out / "trajectory.parquet")
    assert COLUMNS <= set(table.column_names)
    assert set(table.column("mode").to_pylist()) <= set(swarmnav.controllers.MODES)
    scenario = yaml.safe_load((out / "scenario.yaml").read_text())
    assert scenario["seed"] == 3 and scenario["swarm"]["drone"]["width"] == 0.5
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert {e["event"] for e in events} >= {"mode", "arrival"}
    assert sum(e["event"] == "arrival" for e in events) == 5


def test_same_seed_same_trajectory_other_seed_other_spawn(tmp_path):
    scn = swarmnav.load_scenario("forest")
    a = swarmnav.simulate(scn, seed=11).save(tmp_path / "a")
    b = swarmnav.simulate(scn, seed=11).save(tmp_path / "b")
    c = swarmnav.simulate(scn, seed=12)
    ta, tb = pq.read_table(a / "trajectory.parquet"), pq.read_table(b / "trajectory.parquet")
    assert ta.equals(tb)
    assert (a / "trajectory.parquet").read_bytes() == (b / "trajectory.parquet").read_bytes()
    assert (a / "events.jsonl").read_text() == (b / "events.jsonl").read_text()
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    for key in ("wall_time_s", "decision_us_mean", "decision_us_p99"):
        ma.pop(key), mb.pop(key)
    assert ma == mb
    first = lambda t: np.column_stack([t.column("x").to_numpy(), t.column("y").to_numpy()])[:5]  # noqa: E731
    assert not np.allclose(first(ta), first(c.trajectory))


@pytest.mark.parametrize("name", [n for n in swarmnav.builtin_names()])
def test_every_builtin_flies_within_the_drones_limits(name):
    # core/drones.py: the speed never exceeds max_speed and changes by at most max_accel per second,
    # and a drone moves no faster than max_speed between two frames (direct flies through
    # obstacles and drones, and a crash stops a drone at once: the contacts pass here)
    scn = swarmnav.load_scenario(name, ["collisions.obstacle=pass", "collisions.drone=pass"])
    result = swarmnav.simulate(scn, controller="direct")
    assert result.metrics["status"] == "completed" and result.metrics["steps"] > 0
    t = result.trajectory
    cols = {c: t.column(c).to_numpy() for c in ("t", "drone", "x", "y", "vx", "vy", "speed")}
    assert all(np.isfinite(v).all() for v in cols.values())
    drone = scn.swarm.drone
    assert cols["speed"].max() <= drone.max_speed + 1e-9
    assert np.allclose(np.hypot(cols["vx"], cols["vy"]), cols["speed"])
    ids, counts = np.unique(cols["drone"], return_counts=True)
    first = cols["drone"] == ids[np.argmax(counts)]  # the drone recorded longest (a lost one stops)
    x, y, v, times = cols["x"][first], cols["y"][first], cols["speed"][first], cols["t"][first]
    order = np.argsort(times)
    x, y, v, times = x[order], y[order], v[order], times[order]
    gaps = np.diff(times)
    assert (np.abs(np.diff(v)) <= drone.max_accel * gaps + 1e-6).all()
    assert (np.hypot(np.diff(x), np.diff(y)) <= drone.max_speed * gaps + 1e-6).all()


def test_recording_interval_thins_the_trajectory():
    full = swarmnav.simulate("open", controller="direct", seed=3)
    thin = swarmnav.simulate("open", controller="direct", seed=3, record_every=10)
    assert thin.trajectory.num_rows < full.trajectory.num_rows / 8
    assert thin.metrics["formation_time_s"] == full.metrics["formation_time_s"]  # metrics are per step


class StraightEast(swarmnav.PerDroneController):
    name = "east"

    def act_one(self, o):
        assert o.ranges.ndim == 1 and o.position.shape == (2,)  # one drone's view only
        return swarmnav.Command((5.0, 0.0), "self_lead")


def test_plain_python_controller_plugs_in():
    result = swarmnav.simulate("open", controller=StraightEast(), seed=1)
    t = result.trajectory
    vx = t.column("vx").to_numpy()
    assert vx.max() == pytest.approx(5.0)
    assert result.metrics["controller"] == "east"


class Broken(swarmnav.PerDroneController):
    name = "broken"

    def act_one(self, o):
        return swarmnav.Command((float("nan"), 0.0) if o.t >= 1.0 else (1.0, 0.0), "self_lead")


def test_non_finite_command_stops_the_run_and_keeps_what_ran(tmp_path):
    result = swarmnav.simulate("open", controller=Broken(), seed=1)
    m = result.metrics
    assert m["status"] == "error"
    assert "drone 1" in m["error"] and "step 20" in m["error"] and "nan" in m["error"]
    assert result.trajectory.num_rows > 0 and np.isfinite(result.trajectory.column("x").to_numpy()).all()
    result.save(tmp_path / "r")
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["status"] == "error"


class Interrupting(swarmnav.PerDroneController):
    name = "interrupting"

    def act_one(self, o):
        if o.t >= 2.0:
            raise KeyboardInterrupt
        return swarmnav.Command((1.0, 0.0), "self_lead")


def test_interruption_is_recorded():
    result = Simulation(swarmnav.load_scenario("open"), Interrupting(), seed=1).run()
    assert result.metrics["status"] == "interrupted"
    assert result.metrics["steps"] == 40
    assert result.trajectory.column("t").to_numpy().max() == pytest.approx(2.0)


def test_faults_lost_and_stuck():
    scn = swarmnav.load_scenario(
        "open", ["faults=[{time: 5, drone: 1, kind: lost}, {time: 10, drone: 3, kind: stuck}]"]
    )
    result = swarmnav.simulate(scn, controller="direct", seed=1)
    t = result.trajectory
    drone, time, mode = (
        t.column("drone").to_numpy(),
        t.column("t").to_numpy(),
        np.array(t.column("mode").to_pylist()),
    )
    assert time[drone == 1].max() < 5.0 + 1e-9  # the lost drone disappears
    stuck = (drone == 3) & (time > 10.1)
    assert set(mode[stuck]) == {"stuck"}
    assert np.ptp(t.column("x").to_numpy()[stuck]) == 0.0
    kinds = [e["kind"] for e in result.events if e["event"] == "fault"]
    assert kinds == ["lost", "stuck"]
