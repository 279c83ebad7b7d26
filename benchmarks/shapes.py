"""Formation shapes, measured: each controller on the built-in shape scenarios and on every shape in
open air, with seeds, as benchmarks/RESULTS.md quotes them.

    python benchmarks/shapes.py                       # the built-in shape scenarios, seeds 0-9
    python benchmarks/shapes.py --open                # every shape in open air, 7 drones, seeds 0-4
    python benchmarks/shapes.py --set formation.reshape.enabled=false --scenarios line-gap

A row: runs in which every live drone arrived, contacts, runs whose shape formed within 60 s, the
kept fraction of the shape (min / median over the runs, a run that never formed counting 0), the
longest restore after a reshape and the mean time spent reshaping.
"""

from __future__ import annotations

import argparse

import numpy as np

import swarmnav

SCENARIOS = ("line-gap", "ring-corridor", "wedge-forest", "hexagon-forest")
OPEN_SHAPES = ("line", "wedge", "echelon", "diamond", "grid", "ring", "hexagon")
CONTROLLERS = ("coaware", "orca", "forcefield", "cbf", "vasarhelyi", "olfati", "direct", "coaware-literal")


def row(scenario: swarmnav.Scenario, controller: str, seeds: range) -> str:
    runs = [swarmnav.simulate(scenario, controller=controller, seed=s).metrics for s in seeds]
    kept = [m["shape_kept_fraction"] or 0.0 for m in runs]
    restore = [m["shape_restore_max_s"] for m in runs if m["shape_restore_max_s"] is not None]
    return (f"| {controller} | {sum(m['all_arrived'] for m in runs)}/{len(runs)} | "
            f"{sum(m['obstacle_collisions'] + m['drone_collisions'] for m in runs)} | "
            f"{sum((m['shape_formation_time_s'] or np.inf) <= 60.0 for m in runs)}/{len(runs)} | "
            f"{min(kept):.2f} / {np.median(kept):.2f} | {max(restore) if restore else 0.0:.1f} | "
            f"{np.mean([m['shape_reshaping_s'] for m in runs]):.1f} |")  # fmt: skip


HEAD = ("| controller | all arrived | contacts | formed ≤ 60 s | kept min / median | longest restore (s) | "
        "reshaping (s) |\n| --- | --- | --- | --- | --- | --- | --- |")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--open", action="store_true", help="every shape in open air instead of the built-ins")
    parser.add_argument("--scenarios", default=",".join(SCENARIOS))
    parser.add_argument("--controllers", default=",".join(CONTROLLERS))
    parser.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (10; 5 with --open)")
    parser.add_argument("--set", action="append", default=[], help="a scenario override, as for swarmnav run")
    args = parser.parse_args()
    seeds = range(args.seeds or (5 if args.open else 10))
    compact = ["swarm.count=7", "swarm.spawn.region=[[20, 190], [100, 310]]"]
    if args.open:
        worlds = [(f"open, {shape}", ["formation.shape=" + shape, *compact]) for shape in OPEN_SHAPES]
    else:
        worlds = [(name, []) for name in args.scenarios.split(",")]
    for title, overrides in worlds:
        source = "open" if args.open else title
        scenario = swarmnav.load_scenario(source, overrides + args.set)
        print(f"\n`{title}`{' with ' + ', '.join(args.set) if args.set else ''}, seeds 0–{len(seeds) - 1}:\n\n{HEAD}")
        for controller in args.controllers.split(","):
            print(row(scenario, controller, seeds), flush=True)


if __name__ == "__main__":
    main()
