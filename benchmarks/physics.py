"""The multirotor in wind: ``coaware`` (or any controller) on every built-in scenario with
``swarm.drone.dynamics: multirotor``, a steady wind and Dryden gusts, seeds 0-4, as
benchmarks/RESULTS.md quotes it.

    python benchmarks/physics.py                                  # 5 m/s across the way, moderate gusts
    python benchmarks/physics.py --wind 10 --set swarm.drone.multirotor.drag=0.3
"""

from __future__ import annotations

import argparse

import swarmnav
from swarmnav.scenarios.load import builtin_names


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--controller", default="coaware")
    parser.add_argument("--wind", type=float, default=5.0, help="m/s, across the way (north)")
    parser.add_argument("--gusts", type=float, default=2.9, help="Dryden intensity, m/s")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--set", action="append", default=[], help="a scenario override, as for swarmnav run")
    args = parser.parse_args()
    wind = f"wind={{velocity: [0, {args.wind}], gusts: {{intensity: {args.gusts}}}}}"
    print(f"{args.controller}, multirotor, {wind}, {' '.join(args.set)}\n")
    print("| scenario | all arrived | crashed drones | contacts |\n| --- | --- | --- | --- |")
    for name in builtin_names():
        scenario = swarmnav.load_scenario(name, ["swarm.drone.dynamics=multirotor", wind, *args.set])
        runs = [swarmnav.simulate(scenario, controller=args.controller, seed=s).metrics for s in range(args.seeds)]
        arrived, crashed = sum(m["all_arrived"] for m in runs), sum(m["crashed_drones"] for m in runs)
        contacts = sum(m["obstacle_collisions"] + m["drone_collisions"] for m in runs)
        print(f"| {name} | {arrived}/{len(runs)} | {crashed} | {contacts} |", flush=True)


if __name__ == "__main__":
    main()
