"""Formation suite: how controllers form and keep a queue, and what it costs in safety.

Usage::

    python benchmarks/formation.py                                   # coaware, coaware-literal
    python benchmarks/formation.py --variant "lit+cruise=coaware-literal:cruise=true"
    python benchmarks/formation.py --scenarios queue-10,queue-20,paper --seeds 0-9

A variant is ``label=controller[:name=value,...]``. Per scenario and variant, over the seeds:
runs where every drone arrived, contacts (obstacle / drone), runs formed and formed within 60 s,
the formation kept after forming (mean, least over the runs that formed), followers jammed for
more than 3 s, and σ2 < σ1 over every follower.

``--ideal`` prints instead when an ideal queue forms from each seed's spawn: point masses flying
eqs. 1-3 (each follower at ``v_L + 0.8 (d - spacing)`` along the bearing to its leader, at most
``max_speed``, the head at ``cruise_speed`` to the destination), with ``max_accel`` and nothing
else: no obstacle, no other drone, no turn limit, every leader heard. It is the forming time the
paper's chain of pursuits allows, whatever the controller.
"""

from __future__ import annotations

import argparse
import json

import yaml
from ring_swaps import seed_range

import swarmnav
from swarmnav.experiments.batches import Variant, followers, run_variants


def parse_variant(text: str) -> Variant:
    label, _, spec = text.partition("=")
    controller, _, settings = spec.partition(":")
    params = []
    for item in filter(None, settings.split(",")):
        name, _, value = item.partition("=")
        params.append((name, yaml.safe_load(value)))
    return Variant(label, controller, tuple(params))


def row(runs: list, within: float) -> dict:
    ms = [r.metrics for r in runs]
    formed = [m for m in ms if m["formation_time_s"] is not None]
    kept = [m["formation_kept_fraction"] for m in formed]
    pairs = [(f["sigma_after"], f["sigma_before"]) for m in ms for f in followers(m)]
    return {
        "arrived": sum(bool(m["all_arrived"]) for m in ms),
        "contacts": f"{sum(m['obstacle_collisions'] for m in ms)} / {sum(m['drone_collisions'] for m in ms)}",
        "formed": len(formed),
        "formed_60": sum(m["formation_time_s"] <= within for m in formed),
        "kept": f"{sum(kept) / len(kept):.2f}, {min(kept):.2f}" if kept else "—",
        "jammed": sum(m["jammed_drones"] for m in ms),
        "sigma2<sigma1": f"{sum(a is not None and a < b for a, b in pairs)}/{len(pairs)}",
        "runs": len(ms),
    }


def ideal_forming(scenario, seed: int, gain: float = 0.8, limit: float = 300.0) -> float | None:
    """When the ideal queue of ``scenario`` (the module's docstring) first holds every follower
    within ``spacing ± tolerance`` for a second, s (None: not within ``limit``)."""
    import numpy as np

    from swarmnav.core.world import build_world

    world = build_world(scenario, seed)
    drone, f, dt = scenario.swarm.drone, scenario.formation, scenario.dt
    p = world.spawn.copy()
    v = np.zeros_like(p)
    leader = world.designated_leader
    held = 0
    for step in range(int(limit / dt)):
        want = np.zeros_like(v)
        to_go = world.destination[0] - p[0]
        want[0] = drone.cruise_speed * to_go / np.linalg.norm(to_go)
        for k in range(1, len(p)):
            r = p[leader[k]] - p[k]
            d = np.linalg.norm(r)
            speed = np.clip(np.linalg.norm(v[leader[k]]) + gain * (d - f.spacing), 0.0, drone.max_speed)
            want[k] = speed * r / max(d, 1e-9)
        dv = want - v
        size = np.linalg.norm(dv, axis=1, keepdims=True)
        v += np.where(size > drone.max_accel * dt, dv / np.maximum(size, 1e-12) * drone.max_accel * dt, dv)
        p += v * dt
        d = np.linalg.norm(p[1:] - p[leader[1:]], axis=1)
        held = held + 1 if np.all(np.abs(d - f.spacing) <= f.tolerance) else 0
        if held * dt >= 1.0:
            return round((step + 1) * dt - 1.0, 2)
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenarios", default="paper,queue-10,queue-20")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--variant", action="append", help="label=controller[:name=value,...]")
    parser.add_argument("--set", action="append", default=[], help="a scenario override for every run")
    parser.add_argument("--within", type=float, default=60.0, help="formed within this long counts, s")
    parser.add_argument("--json", help="write the rows here too")
    parser.add_argument("--ideal", action="store_true", help="the ideal queue's forming times instead")
    args = parser.parse_args()
    if args.ideal:
        for name in args.scenarios.split(","):
            scenario = swarmnav.load_scenario(name, args.set)
            times = [ideal_forming(scenario, s) for s in seed_range(args.seeds)]
            print(f"{name}: ideal queue formed at {times} s; within {args.within:g} s: "
                  f"{sum(t is not None and t <= args.within for t in times)} of {len(times)}")
        return
    variants = [parse_variant(v) for v in (args.variant or ["coaware=coaware", "coaware-literal=coaware-literal"])]
    seeds = seed_range(args.seeds)
    table = []
    print("| scenario | variant | arrived | contacts (obstacle / drone) | formed | within 60 s | kept (mean, least) "
          "| jammed | σ2 < σ1 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in args.scenarios.split(","):
        scenario = swarmnav.load_scenario(name, args.set)
        runs = run_variants(scenario, variants, seeds, keep_results=False)
        for v in variants:
            r = row(runs[v.label], args.within)
            table.append({"scenario": name, "variant": v.label, **r})
            print(f"| {name} | {v.label} | {r['arrived']}/{r['runs']} | {r['contacts']} | {r['formed']} | "
                  f"{r['formed_60']} | {r['kept']} | {r['jammed']} | {r['sigma2<sigma1']} |", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(table, f, indent=1)


if __name__ == "__main__":
    main()
