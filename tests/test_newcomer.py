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


def test_a_swept_key_that_changed_nothing_is_named():
    from swarmnav.experiments.sweep import GridAxis, keys_that_changed_nothing

    def row(controller, seed, value, kept):
        return {"run_id": f"{controller}{seed}{value}", "controller": controller, "seed": seed, "k": value,
                "formation_kept_fraction": kept, "wall_time_s": value * 0.1}  # fmt: skip

    rows = [row("a", s, v, 0.5) for s in (0, 1) for v in (1, 2)]  # the same flight whatever k
    rows += [row("b", s, v, 0.5 + (v == 2 and s == 1) * 0.1) for s in (0, 1) for v in (1, 2)]  # k moved one run
    assert keys_that_changed_nothing(rows, [GridAxis("k", (1, 2))]) == [("k", "a")]
    assert keys_that_changed_nothing(rows, [GridAxis("k", (1,))]) == []


def test_sweep_warns_of_a_key_no_run_read(tmp_path):
    done = run_cli("sweep", "open", "--grid", "controller.params.gain=0.4,0.8", "--grid",
                   "sensors.obstacle.fov=90,120", "--controllers", "direct", "--seeds", "1", "--out",
                   str(tmp_path / "s"))  # fmt: skip
    assert done.returncode == 0, done.stderr
    # direct reads its gain, and senses nothing it reacts to in an open field
    assert "warning: sensors.obstacle.fov: every value gave direct the same runs" in done.stderr, done.stderr
    assert "controller.params.gain: every value" not in done.stderr


def _drawn(monkeypatch):
    """The figures a plotting function saves, kept open to be looked at."""
    import matplotlib.figure

    figures = []
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda fig, *a, **k: figures.append(fig))
    return figures


def test_fig5_never_gives_two_pairs_one_colour(monkeypatch, tmp_path):
    from swarmnav.outputs.plots import figure5

    t = np.arange(5.0)
    for drones in (5, 6, 8):
        figures = _drawn(monkeypatch)
        per_drone = {d: {"t": t, "x": t * d, "y": t} for d in range(1, drones + 1)}
        figure5(per_drone, tmp_path / "fig5.png")
        lines = figures[0].axes[0].get_lines()
        named = [line.get_label() for line in lines if not line.get_label().startswith("_")]
        coloured = [line for line in lines if line.get_label() in named and "pair" not in line.get_label()]
        colours = [matplotlib_colour(line) for line in coloured]
        assert len(colours) == len(set(colours)), drones
        assert len(coloured) == (drones * (drones - 1) // 2 if drones <= 6 else 0)
        assert ("the closest pair" in named) == (drones > 6)


def matplotlib_colour(line):
    import matplotlib.colors

    return matplotlib.colors.to_hex(line.get_color())


def test_leaderboard_figure_keeps_intervals_where_the_measures_live_and_names_each_point(monkeypatch, tmp_path):
    from types import SimpleNamespace

    from swarmnav.experiments.leaderboard import leaderboard_figure

    def cell(kept, kept_hw, hits, hits_hw):
        return SimpleNamespace(kept=SimpleNamespace(mean=kept, half_width=kept_hw),
                               collisions=SimpleNamespace(mean=hits, half_width=hits_hw))  # fmt: skip

    cells = {("c", "gap"): cell(0.95, 0.2, 0.1, 0.5), ("c", "wall"): cell(0.05, 0.2, 3.0, 0.5)}
    figures = _drawn(monkeypatch)
    leaderboard_figure(cells, ["c"], ["gap", "wall"], tmp_path / "lb.png")
    ax = figures[0].axes[0]
    segments = np.concatenate([c.get_segments() for c in ax.collections])
    xs, ys = segments[..., 0], segments[..., 1]
    assert xs.min() >= 0.0 and xs.max() <= 1.0 and ys.min() >= 0.0
    assert {t.get_text() for t in ax.texts} == {"gap", "wall"}
