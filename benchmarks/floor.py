"""Where a fleet's time goes between the controller and the rest of the step, printed as a table.

``fleet`` at N drones and M obstacles run with ``coaware`` and with ``direct`` (whose decision is
a few arithmetic operations, so its run is the cost of sensing, contact checks, motion, binning
and metrics), each on one thread and on all of them, in fresh processes (100 steps after a
warm-up run). CPU per agent-step is one thread's time per drone and step; 1,000,000
agent-steps/s on two threads that scale by ``s`` needs ``2 / s`` µs of it at most::

    python benchmarks/floor.py                  # N = 10,000, M = 1,000
    python benchmarks/floor.py --drones 1000 --obstacles 10
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run import FLEET_CHILD, ROOT  # noqa: E402


def rate(n: int, m: int, steps: int, controller: str, threads: int | None) -> float:
    env = dict(os.environ)
    if threads is not None:
        env["NUMBA_NUM_THREADS"] = str(threads)
    done = subprocess.run(
        [sys.executable, "-c", FLEET_CHILD, str(n), str(m), str(steps), "20", controller, "[]", "warm"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        check=True,
    )
    out = json.loads(done.stdout.strip().splitlines()[-1])
    return out["steps"] * n / out["wall"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drones", type=int, default=10000)
    parser.add_argument("--obstacles", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args()
    threads = os.cpu_count() or 1
    print(f"fleet N={args.drones} M={args.obstacles}, {args.steps} steps, {threads} threads")
    print(f"{'controller':12} {'threads':>8} {'agent-steps/s':>14} {'CPU µs/agent-step':>18} {'scaling':>8}")
    for controller in ("coaware", "direct"):
        one = rate(args.drones, args.obstacles, args.steps, controller, 1)
        every = rate(args.drones, args.obstacles, args.steps, controller, None)
        print(f"{controller:12} {1:>8} {one:>14,.0f} {1e6 / one:>18.2f}")
        print(f"{controller:12} {threads:>8} {every:>14,.0f} {'':>18} {every / one:>7.2f}x")


if __name__ == "__main__":
    main()
