"""Test helpers shipped with the library (as PettingZoo does), for swarmnav's own tests and for
users who test their controllers: build one drone's observation from shapes with the real
sensor kernels, ask a controller for its decision, and score a constructed trajectory with
the real metric kernels.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from swarmnav.controllers.base import MODES, Commands, Controller, DroneConfig, Observations
from swarmnav.core.collisions import SLOTS, check_contacts, new_contact_memory
from swarmnav.core.events import new_event_buffer
from swarmnav.core.geometry import bin_points
from swarmnav.core.records import FormationParams, Obstacles, Scene, SwarmState
from swarmnav.core.reshape import new_formation_state
from swarmnav.core.world import build_obstacles, drone_grid, rectangle_corners
from swarmnav.metrics.fold import accumulate, finalize, new_accumulators, squad_metrics
from swarmnav.metrics.table import MACHINE, PER_DRONE, RUN
from swarmnav.scenarios.model import Scenario
from swarmnav.sensors.exact import sense_exact
from swarmnav.sensors.range import SensorParams, beam_angles, cast_beams, new_sensed, new_sensor_scratch

if TYPE_CHECKING:
    from swarmnav.core.result import Result

Circle = tuple[float, float, float]
PolygonPoints = Sequence[tuple[float, float]]


def obstacles_from(
    circles: Sequence[Circle] = (),
    polygons: Sequence[PolygonPoints] = (),
    rectangles: Sequence[tuple[tuple[float, float], tuple[float, float], float]] = (),
    extent: float = 1000.0,
    cell: float = 40.0,
) -> Obstacles:
    """Kernel-ready obstacles: circles ``(cx, cy, r)``, polygons (vertex lists) and rectangles
    ``((cx, cy), (w, h), angle_deg)``, in a square world of side ``extent`` around the origin."""
    polys = [list(map(tuple, p)) for p in polygons]
    polys += [rectangle_corners(c, s, a) for c, s, a in rectangles]
    return build_obstacles(list(circles), polys, (-extent, -extent, extent, extent), cell)


def scan(
    position: tuple[float, float],
    heading_deg: float,
    obstacles: Obstacles,
    beams: int = 31,
    fov: float = 180.0,
    sensor_range: float = 40.0,
    others: Sequence[tuple[float, float]] = (),
    body_width: float = 0.5,
) -> np.ndarray:
    """Noise-free beam returns of a drone at ``position`` facing ``heading_deg`` (inf = none);
    ``others`` are other drones' positions."""
    pos = np.array([position, *others], dtype=np.float64).reshape(-1, 2)
    present = np.ones(pos.shape[0], np.bool_)
    angles = beam_angles(beams, fov)
    grid = drone_grid(obstacles, pos.shape[0])
    bin_points(pos, present, grid, np.empty(pos.shape[0], np.int64), np.empty(grid.nx * grid.ny, np.int64))
    out = np.full(beams, np.inf)
    sensor = SensorParams(angles, float(sensor_range), 0.0, 150.0, body_width / 2.0, 0, False, 0, 0)
    scratch = new_sensor_scratch(angles, obstacles.count)
    cast_beams(0, 0, math.radians(heading_deg), Scene(obstacles, grid, pos, present), sensor, scratch, out)
    return out


def sense_exactly(
    position: tuple[float, float],
    obstacles: Obstacles,
    sensor_range: float = 40.0,
    max_edges: int = 32,
    max_discs: int = 16,
) -> tuple[np.ndarray, np.ndarray]:
    """What the exact obstacle model tells a drone at ``position``: its edges ``(e, 8)`` and
    discs ``(c, 3)``, nearest first, in absolute coordinates (the layout of
    :class:`~swarmnav.core.records.Sensed`), from the real kernel."""
    pos = np.array([position], dtype=np.float64)
    present = np.ones(1, np.bool_)
    grid = drone_grid(obstacles, 1)
    bin_points(pos, present, grid, np.empty(1, np.int64), np.empty(grid.nx * grid.ny, np.int64))
    sensed = new_sensed(1, 0, 0, max_edges, max_discs)
    seen = np.full(obstacles.count, -1, np.int64)
    sense_exact(0, 0, Scene(obstacles, grid, pos, present), float(sensor_range), seen, sensed)
    edges = sensed.edges[0, : sensed.edge_count[0]] + np.tile(pos[0], 4)
    discs = sensed.discs[0, : sensed.disc_count[0]] + np.array([*pos[0], 0.0])
    return edges, discs


def observation(
    position: tuple[float, float],
    heading_deg: float,
    destination: tuple[float, float],
    ranges: np.ndarray | None = None,
    *,
    leader: tuple[float, float] | None = None,
    leader_heading_deg: float = 0.0,
    leader_velocity: tuple[float, float] = (0.0, 0.0),
    velocity: tuple[float, float] | None = None,
    config: DroneConfig | None = None,
    fov: float = 180.0,
    t: float = 0.0,
    neighbours: Sequence[tuple[tuple[float, float], tuple[float, float]]] = (),
    slot_offset: tuple[float, float] | None = None,
    edges: Sequence[Sequence[float]] = (),
    discs: Sequence[tuple[float, float, float]] = (),
) -> Observations:
    """A one-drone :class:`Observations`; ``leader`` is the followed drone's absolute position
    (None: not visible) and ``leader_velocity`` its absolute velocity; ``neighbours`` the
    (absolute position, absolute velocity) of each drone it hears, nearest first (ids 2, 3, ...);
    ``slot_offset`` its slot (forward, left) from its leader (None: a queue's, ``spacing`` behind);
    ``edges`` and ``discs`` the exact model's obstacles, in absolute coordinates, as
    :class:`~swarmnav.core.records.Sensed` lays them out."""
    config = config or DroneConfig.from_scenario(Scenario(name="test", destination=destination))
    if ranges is None:
        ranges = np.full(31, np.inf)
    h = math.radians(heading_deg)
    vel = np.array([velocity if velocity is not None else (0.0, 0.0)], dtype=np.float64)
    pos = np.array([position], dtype=np.float64)
    visible = leader is not None
    rel_pos = np.array([np.subtract(leader, position) if visible else (0.0, 0.0)], dtype=np.float64)
    rel_vel = np.array([np.subtract(leader_velocity, vel[0]) if visible else (0.0, 0.0)], dtype=np.float64)
    return Observations(
        t=t,
        position=pos,
        velocity=vel,
        heading=np.array([h]),
        destination=np.array([destination], dtype=np.float64),
        leader_visible=np.array([visible]),
        leader_position=rel_pos,
        leader_velocity=rel_vel,
        leader_heading=np.array([math.radians(leader_heading_deg)]),
        ranges=np.asarray(ranges, dtype=np.float64).reshape(1, -1),
        beam_angles=beam_angles(len(ranges), fov),
        active=np.array([True]),
        config=config,
        neighbour_count=np.array([len(neighbours)], np.int64),
        neighbour_id=np.arange(2, len(neighbours) + 2, dtype=np.int64).reshape(1, -1),
        neighbour_position=np.array([[np.subtract(p, position) for p, _ in neighbours]], np.float64).reshape(1, -1, 2),
        neighbour_velocity=np.array([[np.subtract(v, vel[0]) for _, v in neighbours]], np.float64).reshape(1, -1, 2),
        slot_offset=np.array([slot_offset if slot_offset is not None else (-config.spacing, 0.0)], np.float64),
        edge_count=np.array([len(edges)], np.int64),
        edges=np.array(edges, np.float64).reshape(1, -1, 8) - np.tile(position, 4),
        disc_count=np.array([len(discs)], np.int64),
        discs=np.array(discs, np.float64).reshape(1, -1, 3) - np.array([*position, 0.0]),
    )


def decide(controller: Controller, obs: Observations, steps: int = 1) -> tuple[np.ndarray, str, bool]:
    """The controller's command for drone 0: (velocity, mode name, following). With ``steps``
    > 1 the same observation is fed repeatedly (for controllers with memory)."""
    controller.reset(obs.position.shape[0], obs.config)
    commands: Commands | None = None
    for _ in range(steps):
        commands = controller.act(obs)
    assert commands is not None
    return commands.velocity[0].copy(), MODES[int(commands.mode[0])], bool(commands.following[0])


def score_trajectory(
    positions: np.ndarray,
    dt: float,
    spacing: float,
    tolerance: float,
    leaders: Sequence[int],
    obstacles: Obstacles | None = None,
    width: float = 0.5,
    squads: Sequence[int] | None = None,
) -> dict:
    """Metrics of a constructed trajectory ``positions`` (T, N, 2), sample ``k`` being the
    state after step ``k`` (time ``k·dt``), with the engine's own kernels; ``leaders[i]`` is
    drone ``i``'s leader index (-1 for none), ``squads[i]`` its squad (None: one squad; with
    more than one, the result has ``squads`` and ``squad_summary``, no drone arriving)."""
    steps, n, _ = positions.shape
    obstacles = obstacles or obstacles_from()
    squad = np.zeros(n, np.int64) if squads is None else np.asarray(squads, dtype=np.int64)
    places = np.stack([-spacing * (np.arange(n) - np.searchsorted(squad, squad)), np.zeros(n)], axis=1)
    acc = new_accumulators(n, squad, places, places, tolerance)
    leader = np.asarray(leaders, dtype=np.int64)
    shape = new_formation_state(n)
    shape.metric_offset[:, 0] = np.where(leader >= 0, -float(spacing), 0.0)  # a queue: spacing behind
    present = np.ones(n, np.bool_)
    grid = drone_grid(obstacles, n)
    memory = new_contact_memory(n, obstacles.count)
    events = new_event_buffer(4096)
    path = np.zeros(n)
    formation = FormationParams(float(spacing), float(tolerance), False, 12.0, True, np.nan)
    cells, fill, error = np.empty(n, np.int64), np.empty(grid.nx * grid.ny, np.int64), np.empty(n)
    for k in range(1, steps):
        pos = np.ascontiguousarray(positions[k], dtype=np.float64)
        path += np.hypot(*(positions[k] - positions[k - 1]).T)
        bin_points(pos, present, grid, cells, fill)
        summary = check_contacts(k, Scene(obstacles, grid, pos, present), present, float(width), memory, events,
                                 np.empty(SLOTS, np.int64))  # fmt: skip
        swarm = _positions_only(pos, leader, (pos - positions[k - 1]) / dt)  # the velocity over the step
        accumulate(k, dt, swarm, present, formation, shape, acc, summary, memory.clearance, error)
    metrics = finalize(acc, dt, spacing, path, np.zeros(n))
    metrics.update(squad_metrics(acc, dt, metrics["per_drone"], present, np.zeros(n, np.int64), ~present))
    return metrics


# What run_digests covers: the trajectory columns and metrics of docs/outputs.md as they were when the golden
# digests were first recorded (tests/test_golden.py). Keys added later do not enter the digests, so
# adding a metric or a column never invalidates them; changing one of these values does.
DIGEST_COLUMNS = ("t", "drone", "x", "y", "vx", "vy", "heading", "mode", "leader", "speed")
# every measure of metrics.json (swarmnav.metrics.table) but the machine's; per_drone apart
DIGEST_METRICS = tuple(m.key for m in RUN if m.key not in (*MACHINE, "per_drone"))
DIGEST_PER_DRONE = tuple(m.key for m in PER_DRONE)


def run_digests(result: Result) -> dict[str, str]:
    """SHA-256 digests of a run's trajectory, events and metrics (wall times aside), to check that a
    change of code leaves a run bit for bit as it was."""
    trajectory = hashlib.sha256()
    table = result.trajectory
    for name in DIGEST_COLUMNS:
        column = table.column(name).combine_chunks()
        if name == "mode":  # the names, not the dictionary's codes
            values = np.asarray(column.dictionary.to_pylist(), dtype=object)[column.indices.to_numpy()]
            trajectory.update("\n".join(values).encode())
        else:
            trajectory.update(name.encode() + np.ascontiguousarray(column.to_numpy()).tobytes())
    events = io.StringIO()
    result.event_log.write_jsonl(events)
    m = result.metrics
    metrics = {k: m.get(k) for k in DIGEST_METRICS}
    metrics["per_drone"] = {d: {k: v.get(k) for k in DIGEST_PER_DRONE} for d, v in m["per_drone"].items()}
    return {
        "trajectory": trajectory.hexdigest(),
        "events": hashlib.sha256(events.getvalue().encode()).hexdigest(),
        "metrics": hashlib.sha256(json.dumps(metrics, sort_keys=True).encode()).hexdigest(),
    }


def _positions_only(pos: np.ndarray, leader: np.ndarray, velocity: np.ndarray) -> SwarmState:
    """A swarm state holding only what the metrics read: positions, velocities and whom each drone is
    measured against."""
    n = pos.shape[0]
    zeros, flags, codes = np.zeros(n), np.zeros(n, np.bool_), np.zeros(n, np.int64)
    return SwarmState(pos, velocity, zeros, zeros, codes, zeros, zeros, flags, codes, codes, flags, leader,
                      leader, flags, flags, zeros, np.zeros((n, 2)))  # fmt: skip


def console_script() -> str:
    """The installed ``swarmnav`` console script beside this Python (else the one on ``PATH``), so
    that a test runs the command line as a user does, with the dependencies the package declares."""
    import shutil
    import sys
    from pathlib import Path

    beside = Path(sys.executable).with_name("swarmnav")
    found = str(beside) if beside.exists() else shutil.which("swarmnav")
    if not found:
        raise RuntimeError("the swarmnav console script is not installed (pip install -e .)")
    return found


def run_cli(*args: str, cwd=None, env: dict | None = None, timeout: float = 300):
    """``swarmnav ARGS...`` in a subprocess; its ``subprocess.CompletedProcess`` (text output)."""
    import subprocess

    return subprocess.run([console_script(), *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=timeout)  # fmt: skip
