"""Issue 19's safety and arrival targets at scale, one table: a fleet run per seed, its contacts,
arrivals, closest approaches and stalls, and the squads that did not arrive.

Usage::

    python benchmarks/fleet_safety.py                                 # 10,000 drones, seeds 1-3
    python benchmarks/fleet_safety.py --set on_arrival=land           # squads that land
    python benchmarks/fleet_safety.py --drones 1000 --obstacles 200 --side 2000 --duration 700

Each run is ``swarmnav run fleet`` with the same overrides (the defaults: 10,000 drones, 1,000
obstacles, a 4 km arena, 800 s), recorded every 200 steps and not saved; a 10,000-drone run takes
7-11 min alone on the project's 2-core machine. Contacts are counted once per entry, separations
and clearances are edge to edge (docs/outputs.md). Each contact is listed with its time, its
drones (1-based, as ``events.jsonl`` and ``swarmnav.experiments.capture.capture`` name them) and their modes,
so that it can be captured without running the seed again to find it.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import swarmnav

LATE_LISTED = 20  # squads not arrived listed by name


def fleet_overrides(drones: int, obstacles: int, side: float, duration: float) -> list[str]:
    return [f"swarm.count={drones}", f"obstacle_field.count={obstacles}", f"arena.width={side:g}",
            f"arena.height={side:g}", f"duration={duration:g}", "record_every=200"]  # fmt: skip


def run_one(overrides: list[str], seed: int) -> tuple[dict, list[str], list[str]]:
    """One run's row, a line for each squad that did not arrive and a line for each contact."""
    tick = time.perf_counter()
    result = swarmnav.simulate(swarmnav.load_scenario("fleet", overrides), seed=seed)
    metrics = result.metrics
    squads = metrics.get("squads", {})
    kept_summary = metrics.get("squad_summary", {}).get("formation_kept_fraction", {})
    kept, worst = kept_summary.get("mean"), kept_summary.get("worst")
    last = metrics["time_to_destination_s"]
    row = {
        "seed": seed,
        "obstacle / drone contacts": f"{metrics['obstacle_collisions']} / {metrics['drone_collisions']}",
        "arrived": f"{metrics['arrived']:,} of {metrics['drones']:,}",
        "last arrival s": "-" if last is None else f"{last:.1f}",
        "least separation m": f"{metrics['min_separation_m']:.2f}",
        "least clearance m": f"{metrics['min_obstacle_clearance_m']:.2f}",
        "longest stall s": f"{metrics['longest_stall_s']:.1f}",
        "kept (mean over squads)": "-" if kept is None else f"{kept:.3f}",
        "kept (worst squad)": "-" if worst is None else f"{worst:.3f}",
        "squads never formed": sum(1 for squad in squads.values() if squad["formation_time_s"] is None),
        "wall s": f"{time.perf_counter() - tick:.0f}",
    }
    late = []
    short = {name: squad for name, squad in squads.items() if not squad["all_arrived"]}
    if short:  # after the wall time, and only for a run with drones to place: it reads every event
        ends, arrived = last_positions(result), arrived_drones(result)
    for name, squad in short.items():
        stalls = ", ".join(f"{metrics['per_drone'][str(d)]['longest_stall_s']:.0f}" for d in squad["drones"])
        drones = f"{squad['drones'][0]}-{squad['drones'][-1]}"
        late.append(f"seed {seed}, squad {name} (drones {drones}): {squad['arrived']} arrived, longest stalls "
                    f"{stalls} s; " + where_late(result, ends, arrived, squad["drones"]))  # fmt: skip
    return row, late, contacts(result, seed)


def contacts(result: swarmnav.Result, seed: int) -> list[str]:
    """A line for each contact of the run: when, which drones (1-based) and in which mode each was."""
    mode: dict[int, str] = {}
    lines = []
    for e in result.event_log:
        kind = e["event"]
        if kind == "mode":
            mode[e["drone"]] = e["to"]
        elif kind == "drone_collision":
            a, b = e["drone"], e["other"]
            lines.append(f"seed {seed}, drone contact at {e['t']:.2f} s: drones {a} ({mode.get(a)}) and {b} "
                         f"({mode.get(b)})")  # fmt: skip
        elif kind == "obstacle_collision":
            a = e["drone"]
            lines.append(f"seed {seed}, obstacle contact at {e['t']:.2f} s: drone {a} ({mode.get(a)}), obstacle "
                         f"{e['obstacle']}, clearance {e['clearance_m']:.2f} m at entry")  # fmt: skip
    return lines


def last_positions(result: swarmnav.Result) -> tuple[np.ndarray, np.ndarray]:
    """Each drone's position (N, 2) and mode (N,) at the last recorded step."""
    table = result.trajectory
    t = table.column("t").to_numpy()
    last = t == t.max()
    drone = table.column("drone").to_numpy()[last] - 1
    xy = np.empty((result.world.destination.shape[0], 2))
    xy[drone, 0] = table.column("x").to_numpy()[last]
    xy[drone, 1] = table.column("y").to_numpy()[last]
    modes = np.empty(xy.shape[0], dtype=object)
    modes[drone] = table.column("mode").to_numpy(zero_copy_only=False)[last]
    return xy, modes


def arrived_drones(result: swarmnav.Result) -> np.ndarray:
    """Whether each drone (N,) arrived: metrics.json counts arrivals, its events name them."""
    arrived = np.zeros(result.world.destination.shape[0], dtype=bool)
    arrived[[e["drone"] - 1 for e in result.event_log if e["event"] == "arrival"]] = True
    return arrived


CROWD_RADIUS = 20.0  # m: "the crowd" round a late drone, as 2026-12-22 counted squad 1844's


def where_late(result: swarmnav.Result, ends: tuple[np.ndarray, np.ndarray], arrived: np.ndarray,
               drones: list[int]) -> str:  # fmt: skip
    """Where a squad's drones that did not arrive were at the last recorded step: how far from
    their destination, in which mode, and how many drones (how many of them arrived) stood within
    CROWD_RADIUS of them: the parking lot of 2026-12-21 to 2026-12-22 is a crowd of arrived drones at the
    destinations."""
    xy, modes = ends
    parts = []
    for d in drones:
        i = d - 1
        if arrived[i]:
            continue
        to_goal = float(np.hypot(*(xy[i] - result.world.destination[i])))
        near = np.hypot(*(xy - xy[i]).T) < CROWD_RADIUS
        near[i] = False
        parts.append(f"{d} {to_goal:.0f} m from its destination, {modes[i]}, within {CROWD_RADIUS:g} m "
                     f"{int(near.sum())} drones ({int((near & arrived).sum())} arrived)")  # fmt: skip
    return "; ".join(parts) if parts else "every drone arrived"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drones", type=int, default=10_000)
    parser.add_argument("--obstacles", type=int, default=1_000)
    parser.add_argument("--side", type=float, default=4_000.0, help="the arena's width and height, m")
    parser.add_argument("--duration", type=float, default=800.0)
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--set", action="append", default=[], help="another scenario override, as for swarmnav run")
    args = parser.parse_args()
    overrides = fleet_overrides(args.drones, args.obstacles, args.side, args.duration) + args.set
    print("swarmnav run fleet " + " ".join(f"--set {o}" for o in overrides))
    rows, late, contact_lines = [], [], []
    for seed in (int(s) for s in args.seeds.split(",")):
        row, squads, seed_contacts = run_one(overrides, seed)
        # each seed as it ends: a 10,000-drone seed takes minutes, and a stopped run keeps these
        print(f"seed {seed}: " + ", ".join(f"{k} {v}" for k, v in row.items() if k != "seed"), flush=True)
        rows.append(row)
        late += squads
        contact_lines += seed_contacts
    columns = list(rows[0])
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).rjust(w) for c, w in zip(columns, widths, strict=True)))
    for line in contact_lines:
        print("  " + line)
    for line in late[:LATE_LISTED]:
        print("  not arrived: " + line)
    if len(late) > LATE_LISTED:
        print(f"  ... and {len(late) - LATE_LISTED} more squads not arrived")


if __name__ == "__main__":
    main()
