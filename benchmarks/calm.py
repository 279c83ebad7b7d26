"""Mode switches per drone-second, counted from ``events.jsonl``, and the collisions beside them.

A mode switch is an ``event: mode`` line whose ``from`` is not null (a drone's first mode is not a
switch); a run's drone-seconds are its drones times its simulated time. Each run is saved as
``swarmnav run`` saves it and its ``events.jsonl`` read back, so the count is the one a user makes.
Usage::

    python benchmarks/calm.py                         # paper seeds 0-9, the 1,000-drone fleet seed 1
    python benchmarks/calm.py --fleet-seeds 1,2,3 --controller coaware
    python benchmarks/calm.py --set controller.params.aware_dwell=0   # what a switch changes

The fleet is issue 19's: 1,000 drones, 200 obstacles, a 2 km arena, 400 s.
"""

from __future__ import annotations

import argparse
import collections
import json
import tempfile
import time
from pathlib import Path

import swarmnav

FLEET = ["swarm.count=1000", "obstacle_field.count=200", "arena.width=2000", "arena.height=2000", "duration=400",
         "record_every=100"]  # fmt: skip


def count(scenario: str, overrides: list[str], seed: int, controller: str | None) -> dict:
    scn = swarmnav.load_scenario(scenario, overrides)
    result = swarmnav.simulate(scn, controller=controller, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        tick = time.perf_counter()
        result.save(tmp)
        saved = time.perf_counter() - tick
        switches, pairs = 0, collections.Counter()
        with (Path(tmp) / "events.jsonl").open() as f:
            for line in f:
                event = json.loads(line)
                if event["event"] == "mode" and event["from"] is not None:
                    switches += 1
                    pairs[(event["from"], event["to"])] += 1
    m = result.metrics
    drone_seconds = m["drones"] * m["sim_time_s"]
    return {"scenario": scenario, "seed": seed, "switches": switches, "per_drone_s": switches / drone_seconds,
            "obstacle": m["obstacle_collisions"], "drone": m["drone_collisions"], "arrived": m["arrived"],
            "drones": m["drones"], "events": len(result.event_log), "save_s": saved, "drone_seconds": drone_seconds,
            "pairs": pairs}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paper-seeds", type=int, default=10)
    parser.add_argument("--fleet-seeds", default="1")
    parser.add_argument("--controller", default=None)
    parser.add_argument("--set", action="append", default=[], help="a scenario override for every run")
    args = parser.parse_args()
    rows = [count("paper", args.set, seed, args.controller) for seed in range(args.paper_seeds)]
    rows += [count("fleet", FLEET + args.set, int(s), args.controller) for s in args.fleet_seeds.split(",") if s]
    print("| run | seed | switches | per drone-second | collisions (obstacle/drone) | arrived | events | "
          "save (s) | most frequent |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        top = ", ".join(f"{a}→{b} {n}" for (a, b), n in r["pairs"].most_common(2))
        print(
            f"| {r['scenario']} | {r['seed']} | {r['switches']:,} | {r['per_drone_s']:.3f} | {r['obstacle']}/"
            f"{r['drone']} | {r['arrived']}/{r['drones']} | {r['events']:,} | {r['save_s']:.1f} | {top} |"
        )
    paper = [r for r in rows if r["scenario"] == "paper"]
    if paper:
        total = sum(r["switches"] for r in paper)
        seconds = sum(r["drone_seconds"] for r in paper)
        print(f"\npaper, seeds 0-{len(paper) - 1}: {total / seconds:.3f} switches per drone-second, by switch:")
        for (a, b), n in sum((r["pairs"] for r in paper), collections.Counter()).most_common():
            print(f"  {a} → {b}: {n} ({n / seconds:.3f})")


if __name__ == "__main__":
    main()
