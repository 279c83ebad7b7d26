"""``swarmnav stress``: many random worlds, run in parallel, summarised; the failing ones are
written out as scenario files to replay.

A random world is a 700 × 500 m arena with a spawn box in the west, a destination in the east,
and an obstacle field of circles, rotated rectangles and concave star polygons that leaves an
open corridor (``CORRIDOR`` m either side of the straight line from spawn to destination) so
that a way always exists. Half the worlds also schedule one random fault.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from shapely.geometry import LineString, Point, Polygon, box

from swarmnav.core.world import rectangle_corners
from swarmnav.experiments.executor import Executor
from swarmnav.scenarios.load import load_scenario, validate
from swarmnav.scenarios.model import Scenario

CORRIDOR = 12.0
FAULT_CHOICES = ("lost", "stuck", "comm_loss", "sensor_dropout", "sensor_noise")


def random_world(seed: int, noise_std: float = 0.0, controller: str = "coaware") -> Scenario:
    """A random, valid world fixed by ``seed``."""
    rng = np.random.default_rng([seed, 77])
    w, h = 700.0, 500.0
    sx0 = rng.uniform(20, 60)
    sy0 = rng.uniform(60, h - 260)
    spawn = ((sx0, sy0), (sx0 + rng.uniform(100, 140), sy0 + rng.uniform(140, 200)))
    dest = (float(rng.uniform(600, 670)), float(rng.uniform(60, h - 60)))
    centre = ((spawn[0][0] + spawn[1][0]) / 2, (spawn[0][1] + spawn[1][1]) / 2)
    keep_out = (
        LineString([centre, dest])
        .buffer(CORRIDOR)
        .union(box(spawn[0][0], spawn[0][1], spawn[1][0], spawn[1][1]).buffer(15))
        .union(Point(dest).buffer(35))
    )
    arena = box(1, 1, w - 1, h - 1)
    obstacles: list[dict] = []
    shapes = []
    target = int(rng.integers(6, 26))
    for _ in range(400):
        if len(obstacles) >= target:
            break
        cx, cy = float(rng.uniform(spawn[1][0] + 25, dest[0] - 30)), float(rng.uniform(10, h - 10))
        kind = rng.choice(["circle", "rectangle", "polygon"])
        if kind == "circle":
            r = float(rng.uniform(3, 20))
            shape, spec = Point(cx, cy).buffer(r, quad_segs=16), {"circle": {"center": [cx, cy], "radius": r}}
        elif kind == "rectangle":
            size = [float(rng.uniform(5, 40)), float(rng.uniform(5, 40))]
            angle = float(rng.uniform(0, 180))
            shape = Polygon(rectangle_corners((cx, cy), size, angle))
            spec = {"rectangle": {"center": [cx, cy], "size": size, "angle": angle}}
        else:
            k = int(rng.integers(5, 9))
            outer = float(rng.uniform(8, 22))
            angles = np.sort(rng.uniform(0, 2 * math.pi, k))
            radii = np.where(np.arange(k) % 2 == 0, outer, outer * rng.uniform(0.35, 0.7))
            points = [
                [float(cx + r * math.cos(a)), float(cy + r * math.sin(a))] for a, r in zip(angles, radii, strict=True)
            ]
            shape = Polygon(points)
            spec = {"polygon": points}
        if not shape.is_valid or shape.area < 1 or not arena.contains(shape) or shape.intersects(keep_out):
            continue
        obstacles.append(spec)
        shapes.append(shape)
    data = {
        "name": f"stress-{seed}",
        "seed": int(seed),
        "arena": {"width": w, "height": h},
        "duration": 600,
        "destination": list(dest),
        "swarm": {
            "count": int(rng.integers(3, 8)),
            "spawn": {"region": [list(spawn[0]), list(spawn[1])], "min_separation": 8},
        },
        "sensors": {"obstacle": {"noise_std": float(noise_std)}},
        "obstacles": obstacles,
        "controller": {"name": controller},
    }
    if rng.random() < 0.5:
        kind = str(rng.choice(FAULT_CHOICES))
        fault = {
            "time": float(rng.uniform(10, 60)),
            "drone": int(rng.integers(1, data["swarm"]["count"] + 1)),
            "kind": kind,
        }
        if kind in ("comm_loss", "sensor_dropout", "sensor_noise"):
            fault["duration"] = float(rng.uniform(2, 10))
        if kind == "sensor_noise":
            fault["noise_std"] = 0.5
        data["faults"] = [fault]
    return validate(data)


@dataclass(frozen=True)
class Trial:
    seed: int
    clean: bool
    collisions: int
    not_arrived: int
    min_clearance: float | None
    recovery: float | None
    status: str
    scenario: dict


def stress_world(
    seed: int, noise_std: float = 0.0, controller: str = "coaware", overrides: Sequence[str] = ()
) -> Scenario:
    """:func:`random_world` with ``overrides`` applied (``--set`` paths, as for ``swarmnav run``:
    ``controller.params.turn_guard=false``). Raises ScenarioError for an override that does not
    fit the scenario format."""
    world = random_world(seed, noise_std, controller)
    return load_scenario(world, list(overrides)) if overrides else world


def _trial(job: tuple[int, float, str, tuple[str, ...]]) -> Trial:
    from swarmnav.core.engine import simulate

    seed, noise, controller, overrides = job
    scn = stress_world(seed, noise, controller, overrides)
    m = simulate(scn, seed=seed).metrics
    collisions = m["obstacle_collisions"] + m["drone_collisions"]
    not_arrived = 0 if m["all_arrived"] else _live(scn) - m["arrived"]
    clean = m["status"] == "completed" and collisions == 0 and not_arrived == 0
    return Trial(
        seed,
        clean,
        collisions,
        not_arrived,
        m["min_obstacle_clearance_m"],
        m.get("formation_recovery_s"),
        m["status"],
        scn.model_dump(mode="json", exclude_none=True),
    )


def _live(scn: Scenario) -> int:
    gone = {f.drone for f in scn.faults if f.kind in ("lost", "stuck")}
    return scn.swarm.count - len(gone)


def write_failing_replay(trial: Trial, directory: Path) -> Path:
    """Run a failing world again (the same seed gives the same run), save it into ``directory``
    and write its ``replay.html`` there, to watch what went wrong."""
    from swarmnav.core.engine import simulate
    from swarmnav.outputs.replay import write_replay
    from swarmnav.scenarios.load import validate

    simulate(validate(trial.scenario), seed=trial.seed).save(directory)
    return write_replay(directory)


def run_stress(
    trials: int,
    noise: float = 0.0,
    controller: str = "coaware",
    first_seed: int = 0,
    workers: int | None = None,
    out: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
    *,
    overrides: Sequence[str] = (),
) -> tuple[dict, list[Trial]]:
    """Run ``trials`` random worlds, each with ``overrides`` applied (:func:`stress_world`);
    returns the summary and every trial. Failing worlds are written to ``out/failing/`` as
    scenario files (the overrides in them); ``progress(done, total)`` is called as worlds
    finish."""
    stress_world(first_seed, noise, controller, overrides)  # a bad override fails here, not in a worker
    from swarmnav.controllers import portable_name

    jobs = [(first_seed + k, noise, portable_name(controller), tuple(overrides)) for k in range(trials)]
    results: list[Trial | None] = [None] * trials
    count = 0
    for outcome in Executor(scheduler, workers).run(_trial, jobs):
        if not outcome.ok:
            raise RuntimeError(f"stress world {jobs[outcome.index][0]}: {outcome.error}") from outcome.error
        results[outcome.index] = outcome.value
        count += 1
        if progress is not None:
            progress(count, trials)
    failing = [t for t in results if not t.clean]
    if out is not None and failing:
        folder = out / "failing"
        folder.mkdir(parents=True, exist_ok=True)
        for t in failing:
            (folder / f"{t.scenario['name']}.yaml").write_text(yaml.safe_dump(t.scenario, sort_keys=False))
            write_failing_replay(t, folder / t.scenario["name"])
    # the world of the least clearance and of the slowest recovery: the ones to replay first
    # (the lower seed of equals)
    closest = min((t for t in results if t.min_clearance is not None), key=lambda t: t.min_clearance, default=None)
    slowest = max((t for t in results if t.recovery is not None), key=lambda t: (t.recovery, -t.seed), default=None)
    summary = {
        "controller": controller,
        "noise_std": noise,
        "overrides": list(overrides),
        "trials": trials,
        "runs_clean": sum(t.clean for t in results),
        "collisions": sum(t.collisions for t in results),
        "drones_not_arrived": sum(t.not_arrived for t in results),
        "min_clearance_m": closest.min_clearance if closest else None,
        "min_clearance_seed": closest.seed if closest else None,
        "worst_formation_recovery_s": slowest.recovery if slowest else None,
        "worst_formation_recovery_seed": slowest.seed if slowest else None,
        "failing_seeds": [t.seed for t in failing],
    }
    return summary, results


TRIAL_COLUMNS = ("seed", "clean", "status", "collisions", "drones_not_arrived", "min_clearance_m",
                 "formation_recovery_s")  # fmt: skip


def write_trials(trials: Sequence[Trial], path: Path) -> Path:
    """``trials.csv``: one row per world, in seed order (:data:`TRIAL_COLUMNS`; empty where a
    measure has no value), so that a block's whole spread can be read, not only its extremes."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(TRIAL_COLUMNS)
        for t in sorted(trials, key=lambda t: t.seed):
            row = (t.seed, t.clean, t.status, t.collisions, t.not_arrived, t.min_clearance, t.recovery)
            writer.writerow("" if v is None else repr(v) if isinstance(v, float) else v for v in row)
    return path
