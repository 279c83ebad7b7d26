"""Decision captures (swarmnav.experiments.capture): a compiled run's decisions, made again from the capture."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import swarmnav
from swarmnav.experiments.capture import DecisionCapture, capture, replay

SMALL_FLEET = ["swarm.count=100", "obstacle_field.count=50", "arena.width=400", "arena.height=400", "duration=60"]


@pytest.fixture(scope="module")
def captured(tmp_path_factory):
    scn = swarmnav.load_scenario("fleet", SMALL_FLEET)
    taken = capture(scn, 1, 20.0, 22.0, [8, 6, 7])
    path = tmp_path_factory.mktemp("capture") / "capture.pkl"
    taken.save(path)
    return taken, path


def test_a_capture_holds_the_chosen_drones_at_every_step_of_its_window(captured):
    taken, _ = captured
    assert taken.drones.tolist() == [5, 6, 7]  # 1-based ids in, 0-based rows, in order
    assert [s.step for s in taken.steps] == list(range(400, 440))
    assert taken.steps[0].sensed["ranges"].shape == (3, 31)
    assert taken.steps[0].swarm["active"].all()  # no fault in this world: every drone flies
    assert taken.surroundings["position"].shape == (100, 2)
    # the captured run is the engine's: where a drone is at the window's end is where simulate has it
    result = swarmnav.simulate(swarmnav.load_scenario("fleet", SMALL_FLEET + ["duration=22", "record_every=1"]), seed=1)
    table = result.trajectory.to_pydict()
    rows = [
        k for k, (t, d) in enumerate(zip(table["t"], table["drone"], strict=True)) if abs(t - 21.95) < 1e-9 and d == 6
    ]
    assert rows, "the trajectory has drone 6 at 21.95 s"
    last = taken.steps[-1].swarm["position"][0]
    assert (table["x"][rows[0]], table["y"][rows[0]]) == (last[0], last[1])


def test_replayed_decisions_are_the_run_s_and_an_override_changes_them(captured):
    taken, path = captured
    commands, differ = replay(DecisionCapture.load(path))
    assert differ == 0
    assert len(commands) == len(taken.steps)
    assert np.array_equal(commands[-1].velocity, taken.steps[-1].commands["velocity"])
    _, differ = replay(taken, formation_gain=0.4, cruise_gain=0.1)
    assert differ > 0


def test_decisions_replayed_in_python_are_the_compiled_run_s(captured):
    _, path = captured
    code = (
        "import sys; from swarmnav.experiments.capture import DecisionCapture, replay; "
        "print(replay(DecisionCapture.load(sys.argv[1]))[1])"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code, str(path)], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0"


def test_a_capture_names_what_is_wrong():
    scn = swarmnav.load_scenario("fleet", SMALL_FLEET)
    with pytest.raises(ValueError, match="drones"):
        capture(scn, 1, 1.0, 2.0, [101])
    with pytest.raises(ValueError, match="first_time"):
        capture(swarmnav.load_scenario("fleet", SMALL_FLEET + ["duration=1"]), 1, 5.0, 6.0, [1])
