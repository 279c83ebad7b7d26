"""Ring swaps: N drones on a ring fly to the antipode, the classic ORCA test (the built-in
``crossing``) with its places jittered, so that each world is a different meeting in the middle.

Usage::

    python benchmarks/ring_swaps.py                                         # 400 worlds, coaware
    python benchmarks/ring_swaps.py --try controller.params.heard_turn_guard=false
    python benchmarks/ring_swaps.py --counts 16 --seeds 0-99 --noise 0.3

World (N, seed): drone k starts at angle 2πk/N plus a jitter drawn uniformly within ``--jitter``
rad (``random.Random(100 seed + N)``) on a ring of ``--radius`` m round (250, 250) and flies to
the point opposite. Every other field is ``crossing``'s (500 m arena, 0.5 m drones at 8 m/s, R_c
12 m), ``duration`` is ``--duration``, and the run's seed is the world's. Each world is run once
as it is (arm A) and, with ``--try``, once more with those overrides as well (arm B), so the two
arms meet the same worlds. A world *fails* when a drone did not arrive or touched another; a drone
not arrived that ends outside the arena *fled* (two drones flying off side by side, 2026-12-22).
A world takes 0.1-0.3 s once compiled.
"""

from __future__ import annotations

import argparse
import json
import math
import random

from fleet_safety import last_positions

import swarmnav

CENTRE = 250.0  # crossing's arena is 500 m a side


def ring(count: int, seed: int, radius: float, jitter: float) -> tuple[list[list[float]], list[list[float]]]:
    """Spawn points and destinations of ring world (count, seed)."""
    rng = random.Random(100 * seed + count)
    angles = [2.0 * math.pi * k / count + rng.uniform(-jitter, jitter) for k in range(count)]
    spawn = [[round(CENTRE + radius * math.cos(a), 2), round(CENTRE + radius * math.sin(a), 2)] for a in angles]
    return spawn, [[round(2 * CENTRE - x, 2), round(2 * CENTRE - y, 2)] for x, y in spawn]


def ring_overrides(count: int, seed: int, radius: float, jitter: float, noise: float, duration: float) -> list[str]:
    spawn, destinations = ring(count, seed, radius, jitter)
    return [f"swarm.count={count}", f"swarm.positions={json.dumps(spawn)}",
            f"destinations.points={json.dumps(destinations)}", f"sensors.obstacle.noise_std={noise:g}",
            f"duration={duration:g}", f"seed={seed}"]  # fmt: skip


def outcome(overrides: list[str]) -> dict:
    """One world's arrivals, contacts and drones that fled the arena."""
    result = swarmnav.simulate(swarmnav.load_scenario("crossing", overrides))
    m = result.metrics
    fled = 0
    if not m["all_arrived"]:
        xy, _ = last_positions(result)
        late = [int(d) - 1 for d, v in m["per_drone"].items() if not v.get("arrived")]
        width, height = result.scenario.arena.width, result.scenario.arena.height
        fled = sum(1 for i in late if not (0 <= xy[i, 0] <= width and 0 <= xy[i, 1] <= height))
    contacts = m["obstacle_collisions"] + m["drone_collisions"]
    return {"not_arrived": m["drones"] - m["arrived"], "fled": fled, "contacts": contacts}


def failed(o: dict) -> bool:
    return o["not_arrived"] > 0 or o["contacts"] > 0


def empty_tally() -> dict:
    return {"worlds": 0, "failed": 0, "not_arrived": 0, "fled": 0, "contacts": 0}


def seed_range(text: str) -> range:
    first, _, last = text.partition("-")
    return range(int(first), int(last or first) + 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="8,12,16,20,24", help="drones on the ring, comma-separated")
    parser.add_argument("--seeds", default="0-39", help="FIRST-LAST")
    parser.add_argument("--noise", default="0,0.1", help="range-sensor noise_std values, m, comma-separated")
    parser.add_argument("--radius", type=float, default=150.0)
    parser.add_argument("--jitter", type=float, default=0.05, help="rad")
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--set", action="append", default=[], help="an override for both arms")
    parser.add_argument("--try", dest="trial", action="append", default=[], help="an override for arm B only")
    args = parser.parse_args()
    arms = {"A": args.set} | ({"B": args.set + args.trial} if args.trial else {})
    for name, extra in arms.items():
        print(f"arm {name}: crossing" + "".join(f" --set {o}" for o in extra))
    counts = [int(c) for c in args.counts.split(",")]
    totals = {name: empty_tally() for name in arms}
    rows, failing = [], []
    for count in counts:
        per = {name: empty_tally() for name in arms}
        for seed in seed_range(args.seeds):
            for noise in (float(v) for v in args.noise.split(",")):
                world = ring_overrides(count, seed, args.radius, args.jitter, noise, args.duration)
                seen = {name: outcome(world + extra) for name, extra in arms.items()}
                for name, o in seen.items():
                    for tally in (per[name], totals[name]):
                        tally["worlds"] += 1
                        tally["failed"] += failed(o)
                        for key in ("not_arrived", "fled", "contacts"):
                            tally[key] += o[key]
                if any(failed(o) for o in seen.values()):
                    failing.append(f"N={count} seed={seed} noise={noise:g}: " + "; ".join(
                        f"{name} {o['not_arrived']} not arrived ({o['fled']} fled), {o['contacts']} contacts"
                        for name, o in seen.items()))  # fmt: skip
        rows.append((str(count), per))
    rows.append(("all", totals))
    header = ["N"] + [f"{name}: {k}" for name in arms for k in ("failed", "not arrived", "fled", "contacts")]
    table = [[label] + [f"{per[name]['failed']} of {per[name]['worlds']}" if k == "failed" else str(per[name][k])
                        for name in arms for k in ("failed", "not_arrived", "fled", "contacts")]
             for label, per in rows]  # fmt: skip
    widths = [max(len(h), *(len(r[c]) for r in table)) for c, h in enumerate(header)]
    print("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
    for r in table:
        print("  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)))
    for line in failing:
        print("  failed: " + line)


if __name__ == "__main__":
    main()
