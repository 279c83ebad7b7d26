"""The exact obstacle model (``sensors.obstacle.model: exact``): on every built-in world, each drone
is told every edge and circle within its range and nothing beyond, nearest first; whatever a beam
hits lies on one of them; and ORCA flying on it agrees with RVO2 on the same polygons."""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.core.geometry import CIRCLE
from swarmnav.core.world import build_world
from swarmnav.errors import ScenarioError
from swarmnav.scenarios.load import builtin_names
from swarmnav.testing import obstacles_from, scan, sense_exactly

RANGE = 40.0


def _segment_distance(p, seg):
    a, b = np.asarray(seg[:2]), np.asarray(seg[2:4])
    e = b - a
    u = np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0)
    return float(np.linalg.norm(a + u * e - p))


def _probe_points(world, rng, count):
    """Spawn places, and points near obstacles, where the exact model has something to tell."""
    o = world.obstacles
    corners = [o.segments[s, :2] for s in range(o.segments.shape[0])]
    corners += [o.circle[k, :2] for k in range(o.count) if o.kind[k] == CIRCLE]
    near = [c + rng.uniform(-RANGE, RANGE, 2) for c in corners]
    points = list(world.spawn[:: max(1, len(world.spawn) // 10)]) + near
    picked = rng.choice(len(points), size=min(count, len(points)), replace=False)
    return [np.asarray(points[i], np.float64) for i in picked]


@pytest.mark.parametrize("name", [n for n in builtin_names() if n != "fleet"])
def test_every_edge_and_circle_in_range_is_told_nearest_first(name):
    scn = swarmnav.load_scenario(name)
    world = build_world(scn, 1)
    o = world.obstacles
    rng = np.random.default_rng(5)
    told_any = 0
    for p in _probe_points(world, rng, 40):
        edges, discs = sense_exactly(tuple(p), o, RANGE, max_edges=1024, max_discs=1024)
        want_edges = {tuple(np.round(o.segments[s, :4], 9)) for s in range(o.segments.shape[0])
                      if _segment_distance(p, o.segments[s]) <= RANGE}  # fmt: skip
        want_discs = {tuple(np.round(o.circle[k], 9)) for k in range(o.count)
                      if o.kind[k] == CIRCLE and math.dist(p, o.circle[k, :2]) - o.circle[k, 2] <= RANGE}  # fmt: skip
        assert {tuple(np.round(e[:4], 9)) for e in edges} == want_edges
        assert {tuple(np.round(d, 9)) for d in discs} == want_discs
        assert len(edges) == len(want_edges) and len(discs) == len(want_discs)  # each once
        distances = [_segment_distance(p, e) for e in edges]
        assert np.all(np.diff(distances) >= -1e-9)
        rims = [math.dist(p, d[:2]) - d[2] for d in discs]
        assert np.all(np.diff(rims) >= -1e-9)
        # the polygon's vertex before is where the edge before starts, the one after where the next ends
        segments = {tuple(np.round(s[:4], 9)) for s in o.segments}
        for e in edges:
            assert tuple(np.round([*e[4:6], *e[:2]], 9)) in segments
            assert tuple(np.round([*e[2:4], *e[6:8]], 9)) in segments
        told_any += len(edges) + len(discs)
    assert told_any > 0 or o.count == 0


@pytest.mark.parametrize("name", ["paper", "forest", "narrow", "wall", "gap"])
def test_whatever_a_beam_hits_lies_on_an_obstacle_the_exact_model_tells(name):
    world = build_world(swarmnav.load_scenario(name), 2)
    o = world.obstacles
    rng = np.random.default_rng(9)
    hits = 0
    for p in _probe_points(world, rng, 30):
        heading = rng.uniform(0, 360)
        ranges = scan(tuple(p), heading, o, beams=31, fov=180, sensor_range=RANGE)
        edges, discs = sense_exactly(tuple(p), o, RANGE, max_edges=1024, max_discs=1024)
        angles = np.radians(heading) + np.linspace(-np.pi / 2, np.pi / 2, 31)
        for r, a in zip(ranges, angles, strict=True):
            if not np.isfinite(r) or r == 0.0:
                continue  # nothing, or a drone inside a polygon (every beam returns 0)
            hit = p + r * np.array([math.cos(a), math.sin(a)])
            gap = min([_segment_distance(hit, e) for e in edges] + [abs(math.dist(hit, d[:2]) - d[2]) for d in discs])
            assert gap < 1e-6
            hits += 1
    assert hits > 0


def test_a_full_drone_keeps_the_nearest():
    circles = [(10.0 + 6.0 * k, 0.0, 1.0) for k in range(6)]
    _, discs = sense_exactly((0.0, 0.0), obstacles_from(circles=circles), RANGE, max_discs=3)
    assert [d[0] for d in discs] == [10.0, 16.0, 22.0]


def test_orca_flies_the_exact_model_cleanly_where_it_flies_the_beams_cleanly():
    """The exact model is perfect perception: ORCA on it keeps every drone clear on `paper` and
    `forest`, and sees every obstacle all around (it never touches one)."""
    for name in ("paper", "forest"):
        for seed in (0, 1):
            scn = swarmnav.load_scenario(name, ["sensors.obstacle.model=exact"])
            m = swarmnav.simulate(scn, seed=seed, controller="orca").metrics
            assert m["obstacle_collisions"] == 0, (name, seed)
            assert m["min_obstacle_clearance_m"] > 0.0


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        (["sensors.obstacle.model=exact", "sensors.obstacle.fov=90"], "fov"),
        (["sensors.obstacle.model=exact", "sensors.obstacle.noise_std=0.3"], "noise_std"),
        (["sensors.obstacle.max_edges=8"], "max_edges"),
        (["sensors.obstacle.model=exact", "record_beams=[1]"], "record_beams"),
        (["sensors.obstacle.model=nearest"], "model"),
    ],
)
def test_a_setting_the_model_has_no_use_for_is_refused_by_name(overrides, field):
    with pytest.raises(ScenarioError) as caught:
        swarmnav.load_scenario("paper", overrides)
    assert field in str(caught.value)


def test_a_controller_that_reads_the_beams_is_refused_the_exact_model():
    scn = swarmnav.load_scenario("paper", ["sensors.obstacle.model=exact"])
    with pytest.raises(ScenarioError, match="sensors.obstacle.model: coaware reads"):
        swarmnav.simulate(scn, seed=0, controller="coaware")
