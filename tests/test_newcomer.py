"""What a newcomer meets on a fresh install: bad input answered with the field and exit status 2,
nothing of theirs lost, and output that says what it is doing."""

import os

import numpy as np
import pytest

import swarmnav
from swarmnav import Command, PerDroneController
from swarmnav.cli.console import Progress
from swarmnav.core.engine import memory_needed
from swarmnav.core.result import read_run
from swarmnav.testing import run_cli


def test_a_negative_seed_is_bad_input(tmp_path):
    done = run_cli("run", "paper", "--seed", "-1", cwd=tmp_path)
    assert done.returncode == 2 and "--seed" in done.stderr and "Traceback" not in done.stderr, done.stderr
    with pytest.raises(swarmnav.ScenarioError, match="seed"):
        swarmnav.load_scenario("paper", ["seed=-3"])


def test_two_drones_placed_at_one_point_do_not_validate():
    positions = [[100, 100], [300, 100], [100, 100.3], [500, 100], [700, 100]]
    with pytest.raises(swarmnav.ScenarioError) as error:
        swarmnav.load_scenario("paper", [f"swarm.positions={positions}"])
    assert error.value.problems == [
        "swarm.positions[2]: 0.3 m from swarm.positions[0], closer than swarm.drone.width (0.5 m): "
        "they would touch at the start"
    ]
    # a width apart is not touching
    swarmnav.load_scenario("paper", [f"swarm.positions={[[100 + 0.5 * k, 100] for k in range(5)]}"])


def test_a_run_too_large_for_this_machine_is_refused_before_anything_is_built(tmp_path):
    args = ["--set", "swarm.count=10000000", "--set", "arena.width=100000", "--set", "arena.height=100000"]
    scn = swarmnav.load_scenario("fleet", [a for a in args if a != "--set"])
    assert memory_needed(scn) > 100e9  # ten million drones' state and trajectory
    done = run_cli("run", "fleet", *args, "--jit", "never", cwd=tmp_path, timeout=60)
    assert done.returncode == 2, done.stderr
    assert "swarm.count: 10,000,000 drones" in done.stderr and "GB" in done.stderr and "Traceback" not in done.stderr
    assert not list(tmp_path.iterdir())


class _Dancer(PerDroneController):
    name = "dancer"

    def act_one(self, observation):
        return Command((1.0, 0.0), "dancing")


def test_a_controller_answering_an_unknown_mode_is_told_which_modes_there_are():
    result = swarmnav.simulate("open", _Dancer(), seed=1)
    assert result.status == "error"
    assert "mode 'dancing' is not one of cruise, formation, collision_aware, avoidance, self_lead" in (
        result.metrics["error"]
    )


def test_tune_takes_a_parameter_by_the_path_set_takes(tmp_path):
    from swarmnav.experiments.tune import parse_params

    short, long = parse_params(["formation_gain=0.5:2", "controller.params.formation_gain=0.5:2"], "coaware")
    assert short == long


def test_read_run_gives_back_the_result_simulate_gave(tmp_path):
    result = swarmnav.simulate("paper", "direct", seed=4)
    back = read_run(result.save(tmp_path / "run"))
    assert isinstance(back, swarmnav.Result)
    assert back.trajectory.equals(result.trajectory) and back.events == result.events
    assert back.scenario == result.scenario and back.controller == result.controller == "direct"
    assert np.array_equal(back.world.spawn, result.world.spawn)


def test_an_early_eta_does_not_count_the_time_before_the_first_unit(monkeypatch):
    clock = iter([0.0, 100.0, 100.0, 101.0, 101.0])  # 100 s compiling, then 10 units a second
    monkeypatch.setattr("swarmnav.cli.console.time.perf_counter", lambda: next(clock))
    progress = Progress("x", 1000, "steps", delay=1e9)
    progress.update(1)
    progress.update(11)
    assert progress._rate() == pytest.approx(10.0)


def test_a_piped_table_is_not_cut_to_80_columns(tmp_path):
    done = run_cli("compare", "open", "--controllers", "direct,coaware-literal", "--seeds", "1", "--out",
                   str(tmp_path / "c"), env={k: v for k, v in os.environ.items() if k != "COLUMNS"})  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "coaware-literal" in done.stdout and "…" not in done.stdout, done.stdout


def test_jit_never_says_interpreted_and_nothing_about_compiling(tmp_path):
    done = run_cli("run", "open", "--controller", "direct", "--jit", "never", "--out", str(tmp_path / "r"))
    assert done.returncode == 0, done.stderr
    line = next(line for line in done.stdout.splitlines() if "execution" in line)
    assert "interpreted" in line and "compiling" not in line, line
