"""The multirotor's cost beside the kinematic drone, measured A/B: a fleet of N drones, the two
models alternating in one process after a warm-up, the medians of ``wall_time_s`` (the simulation
only) quoted as agent-steps per second.

    python benchmarks/dynamics_ab.py --drones 10000 --rounds 5
"""

from __future__ import annotations

import argparse
import statistics

import swarmnav


def fleet(drones: int, steps: int, dynamics: str) -> swarmnav.Scenario:
    side = int((drones * 2000.0) ** 0.5)
    return swarmnav.load_scenario("fleet", [f"swarm.count={drones}", f"arena.width={side}", f"arena.height={side}",
                                            f"obstacle_field.count={drones // 10}", f"duration={steps * 0.05}",
                                            "record_every=50", f"swarm.drone.dynamics={dynamics}"])  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--drones", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--controller", default="coaware")
    args = parser.parse_args()
    models = ("kinematic", "multirotor")
    scenarios = {m: fleet(args.drones, args.steps, m) for m in models}
    for m in models:  # warm-up: compile both
        swarmnav.simulate(scenarios[m], controller=args.controller, seed=1)
    times: dict[str, list[float]] = {m: [] for m in models}
    for k in range(args.rounds):
        for m in models if k % 2 == 0 else models[::-1]:
            times[m].append(swarmnav.simulate(scenarios[m], controller=args.controller, seed=1).metrics["wall_time_s"])
    rate = {m: args.drones * args.steps / statistics.median(times[m]) for m in models}
    for m in models:
        print(f"{m:10s} median {statistics.median(times[m]):.3f} s  {rate[m]:,.0f} agent-steps/s  runs {times[m]}")
    print(f"multirotor / kinematic: {rate['multirotor'] / rate['kinematic']:.3f} of the speed")


if __name__ == "__main__":
    main()
