"""What a LocalCluster costs against a plain process pool, for batches of small runs, as one table
(this is how :data:`swarmnav.experiments.executor.CLUSTER_FROM` was chosen).

Each batch is N runs of ``open`` (3 drones, 15 s), timed whole (start, runs, stop) on each backend
in alternation, ``--rounds`` times; the table gives the medians. Usage::

    python benchmarks/executor.py                 # N = 4, 16, 64
    python benchmarks/executor.py --sizes 8,128 --rounds 5
"""

from __future__ import annotations

import argparse
import statistics
import time


def batch_seconds(size: int, backend: dict) -> float:
    from swarmnav.experiments.executor import Executor
    from swarmnav.experiments.sweep import execute, plan

    runs = plan("open", [], ["coaware"], list(range(size)), ["duration=15", "swarm.count=3"])
    start = time.perf_counter()
    outcomes = list(Executor(**backend).run(execute, runs))
    assert all(o.ok for o in outcomes)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="4,16,64")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    backends = {"process pool": {"workers": args.workers, "cluster_from": 10**9},
                "LocalCluster": {"workers": args.workers, "cluster_from": 0}}  # fmt: skip
    batch_seconds(2, backends["process pool"])  # numba's cache loaded once before timing
    print(f"| runs | process pool (s) | LocalCluster (s) | LocalCluster / pool | ({args.rounds} rounds, medians) |")
    print("| --- | --- | --- | --- | --- |")
    for size in (int(s) for s in args.sizes.split(",")):
        times: dict[str, list[float]] = {name: [] for name in backends}
        for k in range(args.rounds):
            for name in list(backends) if k % 2 == 0 else list(backends)[::-1]:
                times[name].append(batch_seconds(size, backends[name]))
        pool, cluster = (statistics.median(times[n]) for n in backends)
        print(f"| {size} | {pool:.2f} | {cluster:.2f} | {cluster / pool:.2f} | |")


if __name__ == "__main__":
    main()
