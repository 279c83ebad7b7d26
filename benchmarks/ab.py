"""Two versions of swarmnav, timed in alternation on this machine, as one table.

This machine is shared and noisy, so a speed claim is the median over rounds in which the two
versions take turns (A, B, A, B, ...), each round a fresh process per version running every case
a few times (the best of those runs is the round's number). Each version is a git revision checked
out into a temporary worktree, with its own numba cache (warmed before the first round, so
compilation is not timed). Usage::

    python benchmarks/ab.py 9559efd HEAD                 # the default cases, 5 rounds
    python benchmarks/ab.py 9559efd HEAD --rounds 9 --cases paper:coaware,fleet:1000
    python benchmarks/ab.py HEAD HEAD --b-set controller.params.aware_dwell=5  # one option's cost

A case is ``SCENARIO:CONTROLLER`` (a built-in scenario run to its end, steps/s) or
``fleet:N`` (N drones, N/10 obstacles, 400 steps, agent-steps/s). Two revisions whose behaviour
differs do different work on the same case; compare them on cases where their golden digests
agree. ``--a-set`` / ``--b-set`` add scenario overrides to every case of one side (as ``swarmnav
run --set``): the same revision twice with an option set on one side times that option.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CASES = "paper:coaware,paper:forcefield,forest:coaware,fleet:1000"

CHILD = """
import json, sys, swarmnav
cases, repeat, extra = sys.argv[1].split(","), int(sys.argv[2]), json.loads(sys.argv[3])
out = {}
for case in cases:
    name, what = case.split(":")
    if name == "fleet":
        n = int(what)
        side = max(1000, int((n * 1600) ** 0.5))
        scn = swarmnav.load_scenario("fleet", [f"swarm.count={n}", f"obstacle_field.count={n // 10}",
            f"arena.width={side}", f"arena.height={side}", "duration=20", "record_every=20", *extra])
        controller, scale = None, n
    else:
        scn, controller, scale = swarmnav.load_scenario(name, extra), what, 1
    best = 0.0
    for _ in range(repeat):
        m = swarmnav.simulate(scn, controller=controller, seed=1).metrics
        best = max(best, m["steps"] * scale / m["wall_time_s"])
    out[case] = best
print(json.dumps(out))
"""


def checkout(revision: str, into: Path, label: str) -> Path:
    tree = into / f"{label}-{revision.replace('/', '_')}"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tree), revision],
                   check=True, capture_output=True)  # fmt: skip
    return tree


def measure(tree: Path, cases: str, repeat: int, cache: Path, extra: list[str]) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=str(cache), SWARMNAV_JIT="always")
    command = [sys.executable, "-c", CHILD, cases, str(repeat), json.dumps(extra)]
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{tree.name}: {done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="revision A (the reference)")
    parser.add_argument("b", help="revision B")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--repeat", type=int, default=3, help="runs of each case per round (the best counts)")
    parser.add_argument("--cases", default=DEFAULT_CASES)
    parser.add_argument("--a-set", action="append", default=[], help="a scenario override of A's every case")
    parser.add_argument("--b-set", action="append", default=[], help="a scenario override of B's every case")
    args = parser.parse_args()
    extra = {"A": args.a_set, "B": args.b_set}
    with tempfile.TemporaryDirectory(prefix="swarmnav-ab-") as tmp:
        base = Path(tmp)
        trees = {label: checkout(rev, base, label) for label, rev in (("A", args.a), ("B", args.b))}
        caches = {label: base / f"cache-{label}" for label in trees}
        try:
            for label, tree in trees.items():  # compile once, untimed
                print(f"warming {label} ({tree.name}) ...", file=sys.stderr, flush=True)
                measure(tree, args.cases, 1, caches[label], extra[label])
            rounds: dict[str, list[dict[str, float]]] = {"A": [], "B": []}
            for k in range(args.rounds):
                order = ("A", "B") if k % 2 == 0 else ("B", "A")
                for label in order:
                    rounds[label].append(measure(trees[label], args.cases, args.repeat, caches[label], extra[label]))
                print(f"round {k + 1}/{args.rounds} done", file=sys.stderr, flush=True)
        finally:
            for tree in trees.values():
                remove = ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)]
                subprocess.run(remove, capture_output=True)
    sides = {label: rev + "".join(f" --set {o}" for o in extra[label]) for label, rev in (("A", args.a), ("B", args.b))}
    print(
        f"A = {sides['A']}, B = {sides['B']}: median over {args.rounds} alternating rounds (best of {args.repeat} each)"
    )
    print()
    print("| case | unit | A | B | B / A | B / A per round (min … max) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for case in args.cases.split(","):
        a = statistics.median(r[case] for r in rounds["A"])
        b = statistics.median(r[case] for r in rounds["B"])
        ratios = [rb[case] / ra[case] for ra, rb in zip(rounds["A"], rounds["B"], strict=True)]
        unit = "agent-steps/s" if case.startswith("fleet:") else "steps/s"
        print(f"| {case} | {unit} | {a:,.0f} | {b:,.0f} | {b / a:.3f} | {min(ratios):.3f} … {max(ratios):.3f} |")


if __name__ == "__main__":
    main()
