"""swarmnav leaderboard: every controller × scenario × seed, ranked safety first."""

import csv
import subprocess
import sys

import pyarrow.parquet as pq

from swarmnav.experiments.batches import estimate
from swarmnav.experiments.leaderboard import Standing


def one(controller, collisions, arrived, kept, time=50.0, energy=10.0):
    return Standing(controller, 4, 0, estimate(collisions), estimate(arrived), estimate(kept), estimate([time]),
                    estimate([energy]), estimate([0.0]))  # fmt: skip


def test_the_ranking_is_safety_first_then_arrival_then_formation():
    safe_but_loose = one("a", [0, 0], [1, 1], [0.2, 0.3])
    tight_but_colliding = one("b", [1, 0], [1, 1], [1.0, 1.0])
    safe_not_arriving = one("c", [0, 0], [0, 1], [1.0, 1.0])
    safe_and_tight = one("d", [0, 0], [1, 1], [0.9, 1.0], time=80.0)
    safe_tight_fast = one("e", [0, 0], [1, 1], [0.9, 1.0], time=60.0)
    ranked = sorted([tight_but_colliding, safe_not_arriving, safe_but_loose, safe_and_tight, safe_tight_fast],
                    key=Standing.key)  # fmt: skip
    assert [s.controller for s in ranked] == ["e", "d", "a", "c", "b"]
    stalling = Standing("f", 4, 0, estimate([0, 0]), estimate([1, 1]), estimate([0.9, 1.0]), estimate([60.0]),
                        estimate([10.0]), estimate([120.0]))  # fmt: skip
    assert Standing.key(stalling) == Standing.key(safe_tight_fast)  # stalls are shown, not ranked


def test_leaderboard_runs_every_controller_on_every_scenario_and_ranks_them(tmp_path):
    done = subprocess.run([sys.executable, "-m", "swarmnav", "leaderboard", "open", "crossing", "--controllers",
                           "direct,coaware", "--seeds", "1", "--out", str(tmp_path), "--workers", "1"],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    runs = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert sorted((r["controller"], r["scenario"]) for r in runs) == [
        ("coaware", "crossing"), ("coaware", "open"), ("direct", "crossing"), ("direct", "open")]  # fmt: skip
    with (tmp_path / "leaderboard.csv").open() as f:
        table = list(csv.DictReader(f))
    overall = {r["controller"]: r for r in table if r["scenario"] == "all"}
    # direct flies through the others on crossing: it collides, so coaware ranks first
    direct_collisions = sum(r["collisions"] for r in runs if r["controller"] == "direct") / 2
    assert float(overall["direct"]["collisions_mean"]) == direct_collisions > 0
    assert overall["coaware"]["rank"] == "1" and overall["direct"]["rank"] == "2"
    text = (tmp_path / "leaderboard.md").read_text()
    assert text.index("| 1 | coaware |") < text.index("| 2 | direct |")
    assert (tmp_path / "leaderboard.png").stat().st_size > 0


def test_the_leaderboard_runs_once_per_wind_speed_and_names_a_bad_one(tmp_path):
    from swarmnav.testing import run_cli

    done = run_cli("leaderboard", "open", "--controllers", "direct", "--seeds", "1", "--wind", "0,5", "--set",
                   "swarm.count=2", "--workers", "1", "--out", "lb", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    for speed in ("0", "5"):
        assert (tmp_path / "lb" / f"wind-{speed}" / "leaderboard.md").is_file()
    bad = run_cli("leaderboard", "open", "--wind", "calm", "--out", "lb2", cwd=tmp_path)
    assert bad.returncode == 2 and "--wind" in bad.stderr and "Traceback" not in bad.stderr
