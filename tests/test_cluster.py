"""The executor, sweep and tune on real Dask clusters: a LocalCluster, and a scheduler with two
workers started here as separate processes on 127.0.0.1 (each test stops what it started)."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from swarmnav.experiments.executor import Executor
from swarmnav.experiments.sweep import TIMING_COLUMNS, parse_grid, plan, run_sweep

BIN = Path(sys.executable).parent
SCENARIO = "open"
NOWHERE = "tcp://127.0.0.1:1"  # no scheduler listens there
BASE = ["duration=15", "swarm.count=3"]


def cli(*args, **kw):
    return subprocess.run([str(BIN / "swarmnav"), *args], capture_output=True, text=True, **kw)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def comparable(path: Path) -> list[dict]:
    """A results.parquet's rows without what depends on the machine's speed, in run order."""
    rows = pq.read_table(path).to_pylist()
    return sorted(({k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows), key=lambda r: r["run_id"])


def small_plan(seeds=2):
    axes = parse_grid(["formation.spacing=10,14"])
    return axes, plan(SCENARIO, axes, ["coaware", "direct"], list(range(seeds)), BASE)


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    directory = tmp_path_factory.mktemp("local")
    axes, runs = small_plan()
    outcome = run_sweep(runs, directory, axes, Executor(workers=1))
    assert outcome.ran == len(runs) == 8 and outcome.failed == 0
    return directory / "results.parquet"


class DaskCluster:
    """``dask scheduler`` and ``dask worker`` processes on loopback."""

    def __init__(self, workers: int = 2):
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
        self.scheduler = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
                                           str(self.port), "--no-dashboard"], **quiet)  # fmt: skip
        self.workers = [
            subprocess.Popen(
                [
                    str(BIN / "dask"),
                    "worker",
                    self.address,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--no-nanny",
                ],
                **quiet,
            )  # fmt: skip
            for _ in range(workers)
        ]
        from dask.distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=60)

    def stop(self):
        for p in [*self.workers, self.scheduler]:
            if p.poll() is None:
                p.terminate()
        for p in [*self.workers, self.scheduler]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture
def dask_cluster():
    cluster = DaskCluster(2)
    try:
        yield cluster
    finally:
        cluster.stop()


def test_small_batches_skip_the_cluster_and_large_ones_use_it():
    assert Executor(workers=1).where(100) == "in-process"
    assert Executor(workers=2).where(8) == "process-pool"
    assert Executor(workers=2, cluster_from=8).where(9) == "local-cluster"
    assert Executor("tcp://127.0.0.1:1").where(1) == "scheduler"


def _fails_on_two(x):
    if x == 2:
        raise ValueError("two")
    return x * 10


@pytest.mark.parametrize("backend", [{"workers": 1}, {"workers": 2}, {"workers": 2, "cluster_from": 0}])
def test_a_failing_job_is_an_outcome_and_the_others_finish(backend):
    outcomes = sorted(Executor(**backend).run(_fails_on_two, [0, 1, 2, 3]), key=lambda o: o.index)
    assert [o.value for o in outcomes if o.ok] == [0, 10, 30]
    assert [str(o.error) for o in outcomes if not o.ok] == ["two"]


def test_a_local_cluster_gives_the_local_results_bit_for_bit(local_results, tmp_path):
    axes, runs = small_plan()
    executor = Executor(workers=2, cluster_from=0)
    assert executor.where(len(runs)) == "local-cluster"
    run_sweep(runs, tmp_path, axes, executor)
    assert comparable(tmp_path / "results.parquet") == comparable(local_results)


def test_a_sweep_on_a_scheduler_and_two_workers_gives_the_local_results(local_results, dask_cluster, tmp_path):
    done = cli("sweep", SCENARIO, "--grid", "formation.spacing=10,14", "--controllers", "coaware,direct",
               "--seeds", "2", *[a for s in BASE for a in ("--set", s)], "--out", str(tmp_path),
               "--scheduler", dask_cluster.address)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "on the Dask cluster at" in done.stderr
    assert comparable(tmp_path / "results.parquet") == comparable(local_results)
    summary = (tmp_path / "summary.md").read_text()
    assert "| coaware | 10 | 2 | 0 |" in summary
    assert (tmp_path / "sweep-collisions.png").stat().st_size > 0


def test_a_worker_killed_mid_sweep_loses_nothing(dask_cluster, tmp_path):
    axes = parse_grid(["formation.spacing=10,12,14"])
    runs = plan(SCENARIO, axes, ["coaware", "direct"], [0, 1, 2], ["duration=120", "swarm.count=8"])
    journal = tmp_path / "runs.jsonl"
    finished_at_kill = []

    def kill_one_worker_after_the_first_result():
        deadline = time.time() + 120
        while time.time() < deadline and not (journal.exists() and journal.read_text().count("\n") >= 1):
            time.sleep(0.01)
        dask_cluster.workers[0].kill()
        finished_at_kill.append(journal.read_text().count("\n"))

    killer = threading.Thread(target=kill_one_worker_after_the_first_result)
    killer.start()
    outcome = run_sweep(runs, tmp_path, axes, Executor(dask_cluster.address))
    killer.join()
    assert finished_at_kill[0] < len(runs) - 2, "the worker was not killed during the sweep"
    assert outcome.failed == 0 and len(outcome.rows) == len(runs) == 18
    # every run finished once: the killed worker's run ran again elsewhere
    lines = [json.loads(line) for line in journal.read_text().splitlines()]
    assert sorted(r["run_id"] for r in lines) == sorted(r.run_id for r in runs)
    local = tmp_path / "local"
    run_sweep(runs[:4], local, axes, Executor(workers=1))
    by_id = {r["run_id"]: r for r in comparable(tmp_path / "results.parquet")}
    assert all(by_id[r["run_id"]] == r for r in comparable(local / "results.parquet"))


def test_ctrl_c_keeps_what_finished_and_a_second_start_resumes(tmp_path):
    # 40 short runs: the press, sent at the second finished run, must find most of them still to
    # run even when this process is slow to see that (each run takes some 40 ms here)
    seeds = 10
    axes = parse_grid(["formation.spacing=10,14"])
    runs = plan(SCENARIO, axes, ["coaware", "direct"], list(range(seeds)), BASE)
    reference = tmp_path / "reference"
    run_sweep(runs, reference, axes, Executor(workers=1))
    out = tmp_path / "sweep"
    command = [str(BIN / "swarmnav"), "sweep", SCENARIO, "--grid", "formation.spacing=10,14", "--controllers",
               "coaware,direct", "--seeds", str(seeds), *[a for s in BASE for a in ("--set", s)], "--out", str(out),
               "--workers", "1"]  # fmt: skip
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    journal = out / "runs.jsonl"
    # the loop ends at the second finished run; the bound only covers a cold compile on a busy machine
    # (120 s was once too little, with a 10,000-drone run beside the suite)
    deadline = time.time() + 600
    while time.time() < deadline and not (journal.exists() and journal.read_text().count("\n") >= 2):
        time.sleep(0.02)
    os.killpg(run.pid, signal.SIGINT)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    assert "run the same command again to resume" in err and "Traceback" not in err
    kept = pq.read_table(out / "results.parquet").num_rows
    assert 2 <= kept < len(runs)
    assert (out / "summary.md").is_file() and (out / "sweep-collisions.png").stat().st_size > 0
    again = subprocess.run(command, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert f"{len(runs) - kept} runs ran, {kept} were already in" in " ".join(again.stdout.split())
    assert comparable(out / "results.parquet") == comparable(reference / "results.parquet")


def test_ctrl_c_while_a_sweep_writes_its_results_lets_it_finish(tmp_path):
    # the press lands as the last run is reported: nothing is left to stop, and the figures are
    # drawn whole (once, a Ctrl-C inside matplotlib's import made the process abort at exit)
    axes, runs = small_plan()

    def press_at_the_end(done, total):
        if done == total:
            os.kill(os.getpid(), signal.SIGINT)

    handler_before = signal.getsignal(signal.SIGINT)
    outcome = run_sweep(runs, tmp_path, axes, Executor(workers=1), press_at_the_end)
    assert not outcome.interrupted and outcome.ran == len(runs)
    assert pq.read_table(tmp_path / "results.parquet").num_rows == len(runs)
    assert (tmp_path / "sweep-collisions.png").stat().st_size > 0
    assert signal.getsignal(signal.SIGINT) is handler_before


def test_ctrl_c_between_runs_stops_the_sweep_there(tmp_path):
    axes, runs = small_plan()

    def press_at_the_third(done, total):
        if done == 3:
            os.kill(os.getpid(), signal.SIGINT)

    outcome = run_sweep(runs, tmp_path, axes, Executor(workers=1), press_at_the_third)
    assert outcome.interrupted and outcome.ran == 3
    assert pq.read_table(tmp_path / "results.parquet").num_rows == 3


def test_tune_with_sqlite_continues_the_same_study(tmp_path):
    import optuna

    args = ["tune", SCENARIO, "--controller", "forcefield", "--param", "k_attract=0.3:2", "--param",
            "k_tangent=0.5:5:log", "--trials", "2", "--seeds", "1", "--out", str(tmp_path),
            "--workers", "1"]  # fmt: skip
    first = cli(*args)
    assert first.returncode == 0, first.stderr
    second = cli(*args)
    assert second.returncode == 0, second.stderr
    study = optuna.load_study(study_name="open-forcefield", storage=f"sqlite:///{tmp_path / 'study.db'}")
    assert len(study.trials) == 4
    assert len({tuple(sorted(t.params.items())) for t in study.trials}) == 4  # the second start did not replay
    best = (tmp_path / "best.yaml").read_text()
    assert "best of 4 trials" in best and "name: forcefield" in best
    assert {p.name for p in tmp_path.iterdir()} >= {"best.yaml", "history.png", "importance.png", "study.db"}


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("sweep", SCENARIO, "--grid", "formation.spacing"), "--grid formation.spacing: expected KEY=V1,V2"),
        (("sweep", SCENARIO, "--grid", "formation.spacing=-1,2", "--seeds", "1"), "formation.spacing"),
        (("sweep", SCENARIO, "--seeds", "1", "--scheduler", NOWHERE), "--scheduler: cannot reach"),
        (("tune", SCENARIO, "--param", "formation_gain=1:2", "--scheduler", NOWHERE), "--scheduler: cannot reach"),
        (("compare", SCENARIO, "--seeds", "2", "--scheduler", NOWHERE), "--scheduler: cannot reach"),
        (("tune", SCENARIO, "--param", "no_such=1:2"), "has no parameter 'no_such'"),
        (("tune", SCENARIO, "--param", "formation_gain=2:1"), "LOW must be below HIGH"),
        (("tune", SCENARIO, "--param", "formation_gain=1:2", "--objective", "speed"), "--objective"),
    ],
)
def test_bad_sweep_and_tune_input_exits_2(tmp_path, args, says):
    done = cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert says in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists(), "bad input left a folder behind"
