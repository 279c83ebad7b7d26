"""The command line as a newcomer meets it, through the installed console script (so that a
dependency the package does not declare shows up as a failure here)."""

import io
import os
import subprocess
from pathlib import Path

import pytest
import yaml

import swarmnav
from swarmnav.cli import console
from swarmnav.controllers import BUILTINS
from swarmnav.scenarios.load import ScenarioError, validate
from swarmnav.testing import console_script


def swarmnav_cli(*args, cwd=None, umask=None, timeout=300):
    preexec = (lambda: os.umask(umask)) if umask is not None else None
    return subprocess.run([console_script(), *args], capture_output=True, text=True, cwd=cwd, timeout=timeout,
                          preexec_fn=preexec)  # fmt: skip


@pytest.mark.parametrize(
    ("args", "says"),
    [
        ((), "Usage"),
        (("run", "paper", "--seed", "abc"), "--seed"),
        (("stress", "--trials", "0"), "--trials"),
        (("stress", "--trials", "2", "--set", "swarm.cnt=3", "--out", "st"), "swarm.cnt"),
        (("stress", "--trials", "2", "--set", "controller.params.no_such_rule=true", "--out", "st"), "no_such_rule"),
        (("run", "paper", "--no-such-flag"), "--no-such-flag"),
        (("no-such-command",), "no-such-command"),
        (("run", "paper", "--out", "/proc/x"), "--out"),
        (("compare", "paper", "--controllers", "coaware,nope", "--seeds", "2"), "nope"),
    ],
)
def test_usage_errors_exit_2_with_a_message_and_no_traceback(tmp_path, args, says):
    done = swarmnav_cli(*args, cwd=tmp_path)
    assert done.returncode == 2, (args, done.stdout, done.stderr)
    text = done.stdout + done.stderr
    assert says in text and "Traceback" not in text, text
    assert not list(tmp_path.iterdir()), "bad input wrote something"


def test_version():
    done = swarmnav_cli("--version")
    assert done.returncode == 0 and done.stdout.strip() == f"swarmnav {swarmnav.__version__}"


def test_help_lists_the_controllers_and_says_set_repeats():
    done = swarmnav_cli("run", "--help")
    text = " ".join(done.stdout.split())
    assert done.returncode == 0
    for name in BUILTINS:
        assert name in text
    assert "KEY=VALUE" in text and "repeat" in text


@pytest.fixture(scope="module")
def written_runs(tmp_path_factory):
    """One small run written under umask 022 and one under 077 (interpreted: no compile wait)."""
    base = tmp_path_factory.mktemp("runs")
    common = ["run", "gap", "--set", "swarm.count=3", "--set", "duration=5", "--seed", "3", "--jit", "never"]
    for umask, name in ((0o022, "open"), (0o077, "private")):
        done = swarmnav_cli(*common, "--out", str(base / name), umask=umask)
        assert done.returncode == 0, done.stderr
        assert f"outputs: {base / name}" in " ".join(done.stdout.split())
    return base


@pytest.mark.parametrize(("name", "mode"), [("open", 0o644), ("private", 0o600)])
def test_outputs_honour_the_umask(written_runs, name, mode):
    files = sorted((written_runs / name).iterdir())
    assert {p.name for p in files} >= {"metrics.json", "trajectory.parquet", "scenario.yaml", "events.jsonl"}
    assert {p.name: oct(p.stat().st_mode & 0o777) for p in files} == {p.name: oct(mode) for p in files}


def test_resolved_scenario_holds_only_what_is_set_and_replays_bit_for_bit(written_runs, tmp_path):
    import pyarrow.parquet as pq

    first = written_runs / "open"
    text = (first / "scenario.yaml").read_text()
    assert "null" not in text
    assert yaml.safe_load(text)["swarm"]["count"] == 3
    again = swarmnav_cli("run", str(first / "scenario.yaml"), "--seed", "3", "--jit", "never",
                         "--out", str(tmp_path / "again"))  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert pq.read_table(first / "trajectory.parquet").equals(pq.read_table(tmp_path / "again" / "trajectory.parquet"))
    assert (first / "events.jsonl").read_bytes() == (tmp_path / "again" / "events.jsonl").read_bytes()


def test_a_different_run_is_not_replaced_without_overwrite(written_runs):
    folder = written_runs / "open"
    before = (folder / "scenario.yaml").read_text()
    other = ["run", "gap", "--set", "swarm.count=4", "--set", "duration=5", "--jit", "never", "--out", str(folder)]
    refused = swarmnav_cli(*other)
    assert refused.returncode == 2 and "--overwrite" in refused.stderr and "Traceback" not in refused.stderr
    assert (folder / "scenario.yaml").read_text() == before


def test_default_folders_tell_runs_with_different_settings_apart():
    from swarmnav.cli.app import default_run_folder

    small = default_run_folder("fleet", "coaware", 1, ["swarm.count=300"])
    large = default_run_folder("fleet", "coaware", 1, ["swarm.count=1000"])
    plain = default_run_folder("fleet", "coaware", 1, None)
    assert len({small, large, plain}) == 3 and plain == Path("runs/fleet-coaware-1")


@pytest.mark.parametrize(
    ("data", "where", "guess"),
    [
        ({"arrival_radus": 10}, "arrival_radus", "arrival_radius"),
        ({"swarm": {"spawn": {"min_seperation": 5}}}, "swarm.spawn.min_seperation", "min_separation"),
    ],
)
def test_a_near_miss_key_gets_a_suggestion(data, where, guess):
    with pytest.raises(ScenarioError) as info:
        validate({"name": "t", "destination": [650, 250], **data})
    lines = [line for line in info.value.problems if line.startswith(where)]
    assert lines and f"did you mean {guess!r}" in lines[0], info.value.problems


def test_validate_counts_the_obstacle_field():
    done = swarmnav_cli("validate", "forest")
    assert done.returncode == 0
    assert "field of 40 random circles" in " ".join(done.stdout.split())


def test_progress_off_a_terminal_prints_plain_lines_and_a_finished_one(monkeypatch):
    buffer = io.StringIO()
    monkeypatch.setattr(console, "err", console.Console(file=buffer, force_terminal=False, width=200))
    with console.Progress("paper", 10, "runs", delay=0.0, every=0.0) as progress:
        for done in (3, 7):
            progress.update(done)
    lines = buffer.getvalue().splitlines()
    # the rate, and with it the time left, is measured from the first units done on
    assert lines[0] == "paper: 3/10 runs (30 %)"
    assert lines[1].startswith("paper: 7/10 runs (70 %)") and "left" in lines[1]
    assert lines[-1].startswith("paper: finished, 7 runs in")


def test_a_long_command_off_a_terminal_is_never_silent(tmp_path):
    done = swarmnav_cli("compare", "open", "--seeds", "2", "--out", str(tmp_path / "c"))
    assert done.returncode == 0, done.stderr
    # the stage line comes first, whatever the speed; plain progress lines follow every 5 s
    # (the test above) on runs long enough to need them
    assert done.stderr.splitlines()[0].startswith("compare open: 2 controllers × 2 seeds, 4 runs")
    assert (tmp_path / "c" / "compare.md").exists()
