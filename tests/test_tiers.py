"""``swarmnav run``'s execution tiers: the interpreted first run and the race with the compilation."""

import json
import os
import subprocess
import sys
import threading

import pyarrow.parquet as pq
import pytest
import yaml

import swarmnav
from swarmnav.cli import tiers
from swarmnav.core import jitcache

TIMING = ("wall_time_s", "decision_us_mean", "decision_us_p99", "execution")


def cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "swarmnav", *args], capture_output=True, text=True, env=env)


@pytest.fixture
def stamps(tmp_path, monkeypatch):
    """Stamps and locks in a folder of the test's own."""
    monkeypatch.setattr(jitcache, "_cache_dir", lambda: tmp_path)
    return tmp_path


def test_interpreted_run_writes_what_the_compiled_run_writes(tmp_path):
    common = ["run", "gap", "--set", "swarm.count=3", "--set", "duration=6", "--seed", "4"]
    interpreted = cli(*common, "--jit", "never", "--out", str(tmp_path / "a"))
    compiled = cli(*common, "--jit", "always", "--out", str(tmp_path / "b"))
    assert interpreted.returncode == 0, interpreted.stderr
    assert compiled.returncode == 0, compiled.stderr
    # the summary's own row says which tier ran (not the output path, which may hold any word)
    rows = [[line for line in done.stdout.splitlines() if "execution" in line] for done in (interpreted, compiled)]
    assert len(rows[0]) == 1 and "interpreted" in rows[0][0]
    assert len(rows[1]) == 1 and "compiled" in rows[1][0] and "interpreted" not in rows[1][0]
    a, b = tmp_path / "a", tmp_path / "b"
    assert pq.read_table(a / "trajectory.parquet").equals(pq.read_table(b / "trajectory.parquet"))
    assert (a / "events.jsonl").read_bytes() == (b / "events.jsonl").read_bytes()
    assert (a / "scenario.yaml").read_bytes() == (b / "scenario.yaml").read_bytes()
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert (ma["execution"], mb["execution"]) == ("interpreted", "compiled")
    assert {k: v for k, v in ma.items() if k not in TIMING} == {k: v for k, v in mb.items() if k not in TIMING}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "the hidden folder is left behind"


def test_auto_interprets_only_small_runs_not_compiled_yet(stamps):
    small, big = tiers.INTERPRET_UP_TO // 10, tiers.INTERPRET_UP_TO + 1
    assert tiers.wants_interpreted("auto", "coaware", 5, small)
    assert not tiers.wants_interpreted("auto", "coaware", 1, big)
    assert not tiers.wants_interpreted("always", "coaware", 5, small)
    assert tiers.wants_interpreted("never", "coaware", 5, small)
    assert not tiers.wants_interpreted("auto", "a-python-controller", 5, small)
    tiers.note_compiled("coaware", 5)
    assert not tiers.wants_interpreted("auto", "coaware", 5, small)
    assert tiers.wants_interpreted("auto", "forcefield", 5, small)
    # a swarm large enough for the all-threads loop needs its own compilation
    assert tiers.wants_interpreted("auto", "coaware", 5000, 10)


def test_race_stops_the_interpreted_run_when_the_compiled_code_arrives(stamps):
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    threading.Timer(0.5, tiers.note_compiled, ("direct", 3)).start()
    assert tiers.race(child, "direct", 3, poll_s=0.05) is None
    # stopped by a signal, not finished: a child left to itself would sleep on and exit 0
    assert child.returncode is not None and child.returncode < 0


def test_race_returns_the_interpreted_runs_exit_status(stamps):
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.exit(3)"])
    assert tiers.race(child, "direct", 3, poll_s=0.05) == 3
    never = subprocess.Popen([sys.executable, "-c", "pass"])
    tiers.note_compiled("direct", 3)
    assert tiers.race(never, None, 3) == 0  # --jit never: the compiled code does not stop it


def test_one_compilation_at_a_time(stamps):
    lock = stamps / "x.compiling"
    assert tiers._take_lock(lock)
    assert not tiers._take_lock(lock), "a live process's lock was taken"
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    lock.write_text(str(gone.pid))
    assert tiers._take_lock(lock), "a finished process's lock was kept"


def test_the_compile_helper_leaves_the_stamp_and_drops_its_lock(stamps):
    scn = swarmnav.load_scenario("open", ["swarm.count=3"])
    lock = tiers._lock_path("direct", 3)
    assert tiers._take_lock(lock)
    spec = stamps / "spec.json"
    text = yaml.safe_dump(scn.model_dump(mode="json"), sort_keys=False)
    spec.write_text(json.dumps({"scenario": text, "controller": "direct", "params": {}, "lock": str(lock)}))
    assert not tiers.is_compiled("direct", 3)
    assert tiers.main(["compile", str(spec)]) == 0
    assert tiers.is_compiled("direct", 3)
    assert not lock.exists() and not spec.exists()


def test_bad_jit_mode_is_bad_input(tmp_path):
    done = cli("run", "open", "--jit", "sometimes", "--out", str(tmp_path / "x"))
    assert done.returncode == 2 and "--jit" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "x").exists()


def test_interpreted_run_reports_bad_worlds_as_bad_input(tmp_path):
    env = dict(os.environ, SWARMNAV_JIT="never")
    done = cli("run", "open", "--set", "swarm.count=26", "--set", "swarm.spawn.region=[[10, 10], [50, 50]]",
               "--out", str(tmp_path / "x"), env=env)  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "error" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "x").exists() and not list(tmp_path.iterdir())


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT to a process group")
def test_ctrl_c_during_an_interpreted_run_keeps_what_ran(tmp_path):
    import signal

    command = [sys.executable, "-m", "swarmnav", "run", "paper", "--controller", "forcefield", "--jit", "never",
               "--set", "swarm.drone.cruise_speed=0.5", "--set", "swarm.drone.max_speed=0.6",
               "--out", str(tmp_path / "x")]  # fmt: skip
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    # the first progress line says steps are being taken (at 0.6 m/s nobody arrives: 12,000 steps)
    seen = []
    for line in run.stderr:
        seen.append(line)
        if "steps (" in line:
            break
    os.killpg(run.pid, signal.SIGINT)
    out, rest = run.communicate(timeout=120)
    err = "".join(seen) + rest
    assert run.returncode == 130, err
    # the progress says the run was interrupted, and never that it finished
    assert "finished" not in err and "interrupted" in err, err
    metrics = json.loads((tmp_path / "x" / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and 0 < metrics["steps"] < 12000
    assert pq.read_table(tmp_path / "x" / "trajectory.parquet").num_rows > 0
    assert [p.name for p in tmp_path.iterdir()] == ["x"], "the hidden folder is left behind"
