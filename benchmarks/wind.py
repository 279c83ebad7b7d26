"""The kinematic drone in wind: each controller on a scenario in a steady wind with gusts, seeds 0-4,
as benchmarks/RESULTS.md quotes it.

    python benchmarks/wind.py                 # paper; calm, 2 m/s light, 5 and 10 m/s moderate gusts
    python benchmarks/wind.py --scenario forest --controllers coaware,orca
"""

from __future__ import annotations

import argparse

import swarmnav

WINDS = (
    "{velocity: [0, 0]}",
    "{velocity: [0, 2], gusts: {intensity: 1.5}}",
    "{velocity: [0, 5], gusts: {intensity: 2.9}}",
    "{velocity: [0, 10], gusts: {intensity: 2.9}}",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="paper")
    parser.add_argument("--controllers", default="coaware,orca,forcefield,direct")
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    print("| wind | controller | all arrived | crashed drones | contacts |\n| --- | --- | --- | --- | --- |")
    for wind in WINDS:
        scenario = swarmnav.load_scenario(args.scenario, [f"wind={wind}"])
        for controller in args.controllers.split(","):
            runs = [swarmnav.simulate(scenario, controller=controller, seed=s).metrics for s in range(args.seeds)]
            print(f"| `{wind}` | {controller} | {sum(m['all_arrived'] for m in runs)}/{len(runs)} | "
                  f"{sum(m['crashed_drones'] for m in runs)} | "
                  f"{sum(m['obstacle_collisions'] + m['drone_collisions'] for m in runs)} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
