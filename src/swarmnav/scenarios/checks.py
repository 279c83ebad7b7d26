"""Checks that relate one scenario field to another (docs/scenario-format.md, "Invalid input"), each problem
reported with the field it concerns. Geometry is checked with shapely."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import box

from swarmnav.core.shapes import nearest_pair, places
from swarmnav.core.world import obstacle_shape
from swarmnav.scenarios.model import Region, Scenario


def check_scenario(scn: Scenario) -> list[str]:
    """Every cross-field problem of ``scn``, one line each; empty when it is usable."""
    problems: list[str] = []
    arena = box(0.0, 0.0, scn.arena.width, scn.arena.height)
    inside = f"inside the arena [0, {scn.arena.width:g}] x [0, {scn.arena.height:g}]"

    shapes = []
    for i, obstacle in enumerate(scn.obstacles):
        kind = next(k for k in ("circle", "rectangle", "polygon") if getattr(obstacle, k))
        field = f"obstacles[{i}].{kind}"
        shape = obstacle_shape(obstacle)
        if not shape.is_valid:
            problems.append(f"{field}: not a simple polygon ({shapely.is_valid_reason(shape)})")
            continue
        if shape.area <= 0:
            problems.append(f"{field}: has no area")
            continue
        if not arena.covers(shape):
            problems.append(f"{field}: must lie {inside}")
        shapes.append(shape)
    blocked = shapely.union_all(shapes) if shapes else None

    problems += _check_region("swarm.spawn.region", scn.spawn_region(), arena, inside)
    if scn.destination is not None:
        problems += _check_point("destination", scn.destination, arena, blocked, inside)
    elif scn.destinations.points is not None:
        if len(scn.destinations.points) != scn.squad_count:
            problems.append(f"destinations.points: {len(scn.destinations.points)} points given for "
                            f"{scn.squad_count} squads (one per squad, in squad order)")  # fmt: skip
        for i, p in enumerate(scn.destinations.points):
            problems += _check_point(f"destinations.points[{i}]", p, arena, blocked, inside)
    else:
        problems += _check_region("destinations.region", scn.destination_region(), arena, inside)
    if scn.obstacle_field is not None and scn.obstacle_field.region is not None:
        problems += _check_region("obstacle_field.region", scn.obstacle_field.region, arena, inside)

    problems += _check_shape(scn)
    swarm = scn.swarm
    if swarm.positions is not None:
        if len(swarm.positions) != swarm.count:
            problems.append(f"swarm.positions: {len(swarm.positions)} positions given for swarm.count = {swarm.count}")
        for i, p in enumerate(swarm.positions):
            problems += _check_point(f"swarm.positions[{i}]", p, arena, blocked, inside)
        problems += _touching_at_start(swarm.positions, swarm.drone.width)
    else:
        (x0, y0), (x1, y1) = scn.spawn_region()
        capacity = spawn_capacity(x1 - x0, y1 - y0, swarm.spawn.min_separation)
        if x1 > x0 and y1 > y0 and swarm.count > capacity:
            problems.append(
                f"swarm.count: {swarm.count} drones do not fit in swarm.spawn.region "
                f"({x1 - x0:g} x {y1 - y0:g} m) at swarm.spawn.min_separation = "
                f"{swarm.spawn.min_separation:g} (at most about {capacity})"
            )

    if scn.swarm.drone.cruise_speed > scn.swarm.drone.max_speed:
        problems.append(
            f"swarm.drone.cruise_speed: must be <= swarm.drone.max_speed "
            f"({scn.swarm.drone.max_speed:g}), got {scn.swarm.drone.cruise_speed:g}"
        )
    if scn.dt > scn.duration:
        problems.append(f"dt: must be <= duration ({scn.duration:g}), got {scn.dt:g}")

    for i, fault in enumerate(scn.faults):
        if fault.drone > swarm.count:
            problems.append(f"faults[{i}].drone: no drone {fault.drone} (the swarm has drones 1..{swarm.count})")
        if fault.time > scn.duration:
            problems.append(f"faults[{i}].time: {fault.time:g} is after the end of the run (duration {scn.duration:g})")

    for i, drone in enumerate(scn.record_beams):
        if drone > swarm.count:
            problems.append(f"record_beams[{i}]: no drone {drone} (the swarm has drones 1..{swarm.count})")
    if len(set(scn.record_beams)) != len(scn.record_beams):
        problems.append("record_beams: a drone is named twice")

    from swarmnav.controllers import controller_problems

    problems += controller_problems(scn.controller.name, scn.controller.params)
    if scn.controller.safety_filter is not None:
        found = controller_problems(scn.controller.safety_filter, scn.controller.safety_params)
        problems += [p.replace("controller.params.", "controller.safety_params.", 1) for p in found]
    elif scn.controller.safety_params:
        problems.append("controller.safety_params: given without a controller.safety_filter")
    return problems


def spawn_capacity(width: float, height: float, separation: float) -> int:
    """An upper bound on how many points with pairwise distance >= ``separation`` fit in a
    ``width`` x ``height`` rectangle: the expanded area over the hexagonal-packing cell."""
    cell = math.sqrt(3.0) / 2.0 * separation**2
    return int((width + separation) * (height + separation) / cell)


def _check_region(field: str, region: Region | None, arena, inside: str) -> list[str]:
    if region is None:
        return []
    (x0, y0), (x1, y1) = region
    if x1 <= x0 or y1 <= y0:
        return [f"{field}: must be [[xmin, ymin], [xmax, ymax]] with min < max, got {list(map(list, region))}"]
    if not arena.covers(box(x0, y0, x1, y1)):
        return [f"{field}: must lie {inside}, got {list(map(list, region))}"]
    return []


def _check_point(field: str, p, arena, blocked, inside: str) -> list[str]:
    point = ShapelyPoint(p)
    if not arena.covers(point):
        return [f"{field}: must lie {inside}, got {list(p)}"]
    if blocked is not None and blocked.covers(point):
        return [f"{field}: {list(p)} lies inside an obstacle"]
    return []


def _touching_at_start(positions, width: float) -> list[str]:
    """Two drones placed closer than a drone's width would be a contact at the first step (a sweep
    along x: the positions are checked once, at load)."""

    points = np.asarray(positions, float)
    order = np.argsort(points[:, 0], kind="stable")
    problems = []
    for a in range(len(order)):
        for b in range(a + 1, len(order)):
            i, j = order[a], order[b]
            if points[j, 0] - points[i, 0] >= width:
                break  # sorted by x: every later drone is farther than a width along x alone
            if np.hypot(*(points[j] - points[i])) < width:
                i, j = sorted((int(i), int(j)))
                problems.append(f"swarm.positions[{j}]: {np.hypot(*(points[j] - points[i])):g} m from "
                                f"swarm.positions[{i}], closer than swarm.drone.width ({width:g} m): "
                                "they would touch at the start")  # fmt: skip
                if len(problems) == 5:
                    return problems
    return problems


def _check_shape(scn: Scenario) -> list[str]:
    """The formation's shape has a place for every drone of a squad, and no two places coincide."""
    f = scn.formation
    n = scn.squad_size
    if f.offsets is not None and len(f.offsets) < n:
        return [f"formation.offsets: {len(f.offsets)} offsets for squads of {n} (one a drone, the leader's first)"]
    if f.shape == "grid" and f.rows is not None and f.columns is not None and f.rows * f.columns < n:
        return [f"formation.rows: {f.rows} rows of {f.columns} columns hold fewer than the {n} drones of a squad"]
    p = places(f.shape, n, f.spacing, angle=f.angle, side=f.side, columns=f.columns, rows=f.rows, offsets=f.offsets)
    if nearest_pair(p) < scn.swarm.drone.width:
        return [f"formation.{'offsets' if f.offsets is not None else 'spacing'}: two places are "
                f"{nearest_pair(p):.2f} m apart, closer than a drone's width"]  # fmt: skip
    return []
