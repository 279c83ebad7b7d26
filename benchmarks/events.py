"""What writing ``events.jsonl`` costs: seconds per million events, as one table.

A fleet's events are nearly all mode switches, so the case is a million mode switches spread over
8,000 steps and 10,000 drones (as a 10,000-drone run would raise them), plus a million of a mix of
every kind; each is written through :class:`swarmnav.core.events.EventLog` to a file on disk, the
median of ``--repeat`` runs. Usage::

    python benchmarks/events.py
    python benchmarks/events.py --events 3000000 --repeat 5
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from swarmnav.codes import (
    EV_ARRIVAL,
    EV_DRONE_COLLISION,
    EV_FAULT,
    EV_FAULT_END,
    EV_LEADER,
    EV_MODE,
    EV_OBSTACLE_COLLISION,
    FAULT_KINDS,
    MODES,
)
from swarmnav.core.events import EventLog

CHUNK = 65_536  # events per drain of the engine's buffer (swarmnav.core.engine drains it in chunks too)


def events(count: int, kinds: list[int], seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    step = np.sort(rng.integers(0, 8000, count))
    kind = rng.choice(np.asarray(kinds, np.int64), count)
    drone = rng.integers(0, 10_000, count)
    other = rng.integers(0, len(MODES), count)
    value = rng.integers(0, len(MODES), count).astype(np.float64)
    faults = (kind == EV_FAULT) | (kind == EV_FAULT_END)
    other[faults] = rng.integers(0, len(FAULT_KINDS), int(faults.sum()))
    value[kind == EV_OBSTACLE_COLLISION] = -0.0123
    return step, kind, drone, other, value


def write_seconds(arrays: tuple[np.ndarray, ...], into: Path) -> float:
    log = EventLog(0.05)
    for start in range(0, arrays[0].shape[0], CHUNK):
        part = tuple(a[start : start + CHUNK] for a in arrays)
        log.append(part, part[0].shape[0])
    tick = time.perf_counter()
    with open(into, "w") as handle:
        log.write_jsonl(handle)
    return time.perf_counter() - tick


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    cases = {
        "mode switches": [EV_MODE],
        "every kind": [
            EV_MODE,
            EV_FAULT,
            EV_FAULT_END,
            EV_OBSTACLE_COLLISION,
            EV_DRONE_COLLISION,
            EV_ARRIVAL,
            EV_LEADER,
        ],  # fmt: skip
    }
    print(f"| case | events | file (MB) | s per million (median of {args.repeat}) |")
    print("| --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "events.jsonl"
        for name, kinds in cases.items():
            arrays = events(args.events, kinds)
            times = [write_seconds(arrays, path) for _ in range(args.repeat)]
            size = path.stat().st_size / 1e6
            per_million = statistics.median(times) * 1e6 / args.events
            print(f"| {name} | {args.events:,} | {size:.0f} | {per_million:.2f} |")


if __name__ == "__main__":
    main()
