"""Validation: every bad-input kind of docs/scenario-format.md fails with a message naming its field."""

import subprocess
import sys

import pytest
import yaml

import swarmnav
from swarmnav.scenarios.load import ScenarioError, apply_overrides, read_raw, validate

BASE = {"name": "t", "destination": [650, 250]}


def problems(**changes):
    data = {**BASE, **changes}
    with pytest.raises(ScenarioError) as info:
        validate(data)
    return info.value.problems


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        (
            {"obstacles": [{"circle": {"center": [250, 250], "radius": -5}}]},
            "obstacles[0].circle.radius",
            "must be > 0, got -5",
        ),
        ({"arena": {"width": 0, "height": 500}}, "arena.width", "must be > 0"),
        (
            {"obstacles": [{"rectangle": {"center": [250, 250], "size": [0, 3]}}]},
            "obstacles[0].rectangle.size[0]",
            "must be > 0",
        ),
        ({"swarm": {"drone": {"width": -1}}}, "swarm.drone.width", "must be > 0"),
        ({"dt": 0}, "dt", "must be > 0"),
        (
            {"swarm": {"spawn": {"region": [[-20, 50], [180, 450]]}}},
            "swarm.spawn.region",
            "inside the arena",
        ),
        (
            {"swarm": {"spawn": {"region": [[100, 50], [20, 450]]}}},
            "swarm.spawn.region",
            "min < max",
        ),
        (
            {"obstacles": [{"circle": {"center": [690, 250], "radius": 30}}]},
            "obstacles[0].circle",
            "inside the arena",
        ),
        (
            {
                "destination": [250, 250],
                "obstacles": [{"circle": {"center": [250, 250], "radius": 10}}],
            },
            "destination",
            "inside an obstacle",
        ),
        ({"destination": [800, 250]}, "destination", "inside the arena"),
        (
            {"swarm": {"count": 1000, "spawn": {"region": [[20, 50], [100, 100]]}}},
            "swarm.count",
            "do not fit",
        ),
        ({"destination": [650, float("nan")]}, "destination[1]", "finite"),
        ({"duration": float("inf")}, "duration", "finite"),
        ({"faults": [{"time": 3, "drone": 9, "kind": "lost"}]}, "faults[0].drone", "no drone 9"),
        (
            {"faults": [{"time": 3, "drone": 1, "kind": "comm_loss"}]},
            "faults[0].duration",
            "required",
        ),
        (
            {"faults": [{"time": 3, "drone": 1, "kind": "explode"}]},
            "faults[0].kind",
            "must be one of",
        ),
        ({"swarm": {"count": 3, "colour": "red"}}, "swarm.colour", "unknown key"),
        (
            {"obstacles": [{"polygon": [[0, 0], [10, 10], [10, 0], [0, 10]]}]},
            "obstacles[0].polygon",
            "not a simple polygon",
        ),
        (
            {"obstacles": [{"circle": {"center": [1, 1], "radius": 1}, "polygon": [[0, 0], [1, 0], [0, 1]]}]},
            "obstacles[0]",
            "exactly one",
        ),
        ({"swarm": {"positions": [[10, 10]]}}, "swarm.positions", "1 positions given"),
        ({"controller": {"name": "nope"}}, "controller.name", "unknown controller"),
        (
            {"controller": {"name": "coaware", "params": {"formation_gain": -1}}},
            "controller.params.formation_gain",
            "> 0",
        ),
        (
            {"controller": {"name": "coaware", "params": {"gainz": 1}}},
            "controller.params.gainz",
            "unknown key",
        ),
    ],
)
def test_bad_field_is_named(changes, field, words):
    lines = problems(**changes)
    assert any(line.startswith(f"{field}:") and words in line for line in lines), lines


def test_every_problem_is_reported_at_once():
    lines = problems(arena={"width": -1, "height": -2}, dt=-1)
    assert {line.split(":")[0] for line in lines} == {"arena.width", "arena.height", "dt"}


def test_missing_name_and_destination():
    with pytest.raises(ScenarioError) as info:
        validate({"seed": 1})
    assert any(line.startswith("name: required") for line in info.value.problems)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "empty file"),
        ("name: [unclosed", "not valid YAML"),
        ("- a\n- b\n", "expected a mapping"),
        ("42", "expected a mapping"),
    ],
)
def test_unusable_files(tmp_path, text, words):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(ScenarioError) as info:
        read_raw(f)
    assert words in info.value.problems[0] and str(f) in info.value.problems[0]


def test_missing_file():
    with pytest.raises(ScenarioError, match="no such file"):
        read_raw("/nonexistent/s.yaml")


def test_overrides_are_yaml_and_dotted():
    data = apply_overrides(
        {"name": "x", "swarm": {"count": 5}, "obstacles": [{"circle": {"radius": 1}}]},
        [
            "swarm.count=12",
            "destination=[600, 100]",
            "obstacles.0.circle.radius=5",
            "sensors.obstacle.range=30",
        ],
    )
    assert data["swarm"]["count"] == 12
    assert data["destination"] == [600, 100]
    assert data["obstacles"][0]["circle"]["radius"] == 5
    assert data["sensors"]["obstacle"]["range"] == 30
    with pytest.raises(ScenarioError, match="out of range"):
        apply_overrides({"obstacles": []}, ["obstacles.3.circle.radius=5"])


@pytest.mark.parametrize("name", swarmnav.builtin_names())
def test_builtins_validate_and_load_back_from_the_file_a_run_writes(name, tmp_path):
    from swarmnav.core.result import scenario_text

    scn = swarmnav.load_scenario(name)
    assert scn.name == name and scn.description
    (tmp_path / "scenario.yaml").write_text(scenario_text(scn))
    assert swarmnav.load_scenario(tmp_path / "scenario.yaml") == scn


def test_resolved_scenario_round_trips(open_result):
    again = validate(yaml.safe_load(yaml.safe_dump(open_result.scenario.model_dump(mode="json"))))
    assert again == open_result.scenario


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "swarmnav", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_bad_input_exits_2_without_traceback(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump({**BASE, "obstacles": [{"circle": {"center": [250, 250], "radius": -5}}]}))
    for args in (
        ("validate", str(f)),
        ("run", str(f)),
        ("run", "no-such-scenario"),
        ("validate", str(tmp_path / "missing.yaml")),
        ("run", "open", "--set", "swarm.count=-3"),
        ("run", "open", "--controller", "nope"),
    ):
        done = cli(*args, cwd=tmp_path)
        assert done.returncode == 2, (args, done.stderr)
        assert "Traceback" not in done.stderr and "error:" in done.stderr
    assert "obstacles[0].circle.radius: must be > 0, got -5" in cli("validate", str(f)).stderr
    assert not (tmp_path / "runs").exists()  # nothing written for bad input


def test_cli_refuses_an_output_folder_it_cannot_make_before_running(tmp_path):
    taken = tmp_path / "a-file"
    taken.write_text("mine")
    for args in (
        ("run", "open", "--out", str(taken)),
        ("run", "open", "--jit", "never", "--out", str(taken / "sub")),
        ("compare", "open", "--seeds", "2", "--out", str(taken)),
        ("paper", "--out", str(taken)),
        ("stress", "--trials", "2", "--out", str(taken)),
    ):
        done = cli(*args, cwd=tmp_path)
        assert done.returncode == 2, (args, done.stderr)
        assert "Traceback" not in done.stderr and "--out" in done.stderr, args
    assert taken.read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # no run folder, no hidden folder


def test_destination_points_one_per_squad_in_order():
    base = {"swarm": {"count": 4, "squad_size": 2}, "destination": None}
    data = {**BASE, **base, "destinations": {"points": [[600, 100], [600, 400], [600, 250]]}}
    data.pop("destination")
    with pytest.raises(ScenarioError) as info:
        validate(data)
    assert any(p.startswith("destinations.points: 3 points given for 2 squads") for p in info.value.problems)
    data["destinations"] = {"points": [[600, 100], [600, 400]]}
    world_dest = swarmnav.simulate(validate(data), controller="direct", seed=0).world.destination
    assert world_dest.tolist() == [[600, 100], [600, 100], [600, 400], [600, 400]]
    data["destinations"] = {"points": [[600, 100], [600, 400]], "region": [[500, 0], [700, 500]]}
    with pytest.raises(ScenarioError) as info:
        validate(data)
    assert any("points or region, not both" in p for p in info.value.problems)
