"""Formation shapes (core/shapes.py), their similarity error (metrics/shape.py), reshaping
(core/reshape.py) and the built-in shape scenarios: each shape forms, passes with no contact and
comes back after its opening."""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.core.shapes import SHAPES, followed_in, places
from swarmnav.metrics.shape import laplacian, shape_tolerance, similarity_error
from swarmnav.scenarios.load import ScenarioError
from swarmnav.testing import obstacles_from, run_cli, scan

BUILT_IN = [s for s in SHAPES if s != "offsets"]


def distances(p: np.ndarray) -> np.ndarray:
    return np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))


@pytest.mark.parametrize("shape", BUILT_IN)
@pytest.mark.parametrize("n", [1, 2, 5, 7, 8, 12])
def test_every_shape_has_a_place_for_each_drone_the_leader_first_and_none_shared(shape, n):
    p = places(shape, n, 12.0)
    assert p.shape == (n, 2)
    assert tuple(p[0]) == (0.0, 0.0)
    if n > 1:
        d = distances(p) + np.eye(n) * 1e9
        assert d.min() >= 12.0 - 1e-9  # no two places nearer than the spacing
        assert p[1:, 0].max() <= 1e-9  # nothing ahead of the leader


@pytest.mark.parametrize(("shape", "neighbours"), [("line", 6), ("wedge", 6), ("ring", 8), ("hexagon", 12)])
def test_neighbouring_places_are_the_spacing_apart(shape, neighbours):
    # the spacing is the distance between neighbours: along a line, each arm of a wedge, round a
    # ring, and the edges of a hexagon's lattice
    n = 8 if shape == "ring" else 7
    d = distances(places(shape, n, 12.0))
    pairs = np.isclose(d, 12.0)[np.triu_indices(n, 1)].sum()
    assert pairs == neighbours


def test_a_hexagon_of_seven_is_a_regular_hexagon_round_its_centre():
    p = places("hexagon", 7, 10.0)
    centre = p[np.argmin(distances(p).sum(axis=1))]
    assert np.allclose(sorted(np.hypot(*(p - centre).T))[1:], 10.0)


@pytest.mark.parametrize("shape", BUILT_IN)
def test_the_list_runs_front_to_back_so_a_tree_follows_someone_ahead(shape):
    p = places(shape, 9, 12.0)
    ahead = followed_in(p, "tree")
    assert ahead[0] == -1 and (ahead[1:] < np.arange(1, 9)).all()
    assert (p[ahead[1:], 0] >= p[1:, 0] - 1e-9).all()
    assert followed_in(p, "chain").tolist() == [-1, *range(8)]
    assert followed_in(p, "leader").tolist() == [-1] + [0] * 8


def test_the_queue_is_todays_queue():
    assert np.array_equal(places("queue", 5, 12.0), [[0, 0], [-12, 0], [-24, 0], [-36, 0], [-48, 0]])


# --- the similarity error ---------------------------------------------------------------------


def swarm_graph_error(p: np.ndarray, q: np.ndarray) -> float:
    """Swarm-Formation's swarm_graph.cpp, in numpy: ||Lhat(p) - Lhat(q)||_F^2."""

    def lhat(x):
        a = distances(x) ** 2
        deg = a.sum(axis=1)
        out = -a / np.sqrt(np.outer(deg, deg))
        np.fill_diagonal(out, 1.0)
        return out

    return float(((lhat(p) - lhat(q)) ** 2).sum())


def error_of(p: np.ndarray, q: np.ndarray) -> float:
    want, got = np.empty((len(q), len(q))), np.empty((len(q), len(q)))
    laplacian(q, want)
    return similarity_error(p, want, got)


@pytest.mark.parametrize("shape", ["wedge", "hexagon", "ring", "grid"])
def test_the_similarity_error_ignores_place_turn_and_size_but_not_a_change_of_shape(shape):
    q = places(shape, 7, 12.0)
    rng = np.random.default_rng(1)
    a = 0.7
    turned = 2.5 * q @ np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]]) + [300.0, -40.0]
    assert error_of(turned, q) == pytest.approx(0.0, abs=1e-12)
    moved = q + rng.normal(0, 3.0, q.shape)
    assert error_of(moved, q) > 1e-3
    assert error_of(moved, q) == pytest.approx(swarm_graph_error(moved, q), rel=1e-9)
    swapped = q[[0, 1, 5, 3, 4, 2, 6]]
    assert error_of(swapped, q) > 1e-3


@pytest.mark.parametrize("shape", ["line", "wedge", "hexagon", "ring"])
def test_the_band_is_the_error_of_every_drone_a_tolerance_off(shape):
    q = places(shape, 7, 12.0)
    band = shape_tolerance(q, 1.5)
    rng = np.random.default_rng(0)
    nudged = [error_of(q + 0.5 * rng.normal(0, 0.5, q.shape), q) for _ in range(50)]
    far = [error_of(q + 4.0 * np.stack([np.cos(t), np.sin(t)], 1), q) for t in rng.uniform(0, 6.3, (50, 7))]
    assert max(nudged) < band < min(far)
    assert shape_tolerance(2.0 * q, 3.0) == pytest.approx(band)  # scale-free: twice the shape, twice the tolerance


# --- the scenario format ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        (["formation.shape=pentagram"], "formation.shape"),
        (["formation.shape=line", "formation.angle=40"], "angle"),
        (["formation.shape=offsets"], "offsets"),
        (["formation.shape=offsets", "formation.offsets=[[0, 0], [-10, 0]]"], "formation.offsets"),
        (["formation.shape=grid", "formation.rows=2", "formation.columns=2"], "formation.rows"),
        (["formation.shape=offsets", "formation.offsets=[[0,0],[-9,0],[-9,0.1],[-20,0],[-30,0]]"], "formation.offsets"),
        (["formation.topology=star"], "formation.topology"),
        (["formation.reshape.min_spacing=0"], "formation.reshape.min_spacing"),
    ],
)
def test_a_bad_formation_names_its_field(overrides, field):
    with pytest.raises(ScenarioError) as info:
        swarmnav.load_scenario("open", overrides)
    assert any(field in p for p in info.value.problems), info.value.problems


def test_the_cli_refuses_a_bad_shape_with_exit_2(tmp_path):
    (tmp_path / "star.yaml").write_text("name: star\ndestination: [600, 250]\nformation: {shape: star}\n")
    done = run_cli("validate", "star.yaml", cwd=tmp_path)
    assert done.returncode == 2 and "formation.shape" in done.stderr and "Traceback" not in done.stderr


# --- flying them --------------------------------------------------------------------------------


def compact(shape: str, *extra: str) -> swarmnav.Scenario:
    return swarmnav.load_scenario("open", [f"formation.shape={shape}", "swarm.count=7",
                                           "swarm.spawn.region=[[20, 190], [100, 310]]", *extra])  # fmt: skip


# the controllers that steer to the slot tracker's place and avoid one another (olfati's lattice
# pulls every neighbour to one distance, the literal reading pursues its leader, and direct avoids
# nothing: docs/method.md, Shapes). forcefield and vasarhelyi keep drones apart by a repulsion that
# ends at a speed, not by a constraint, and two drones crossing fast can still touch: over seeds
# 0-19 of the seven shapes they failed 1 and 3 runs of 140 (2026-12-25)
CONTROLLERS = ["coaware", "orca", "forcefield", "cbf", "vasarhelyi"]
REPULSION_ONLY = {"forcefield", "vasarhelyi"}


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("shape", ["line", "wedge", "hexagon", "ring", "diamond", "grid", "echelon"])
def test_every_controller_forms_every_shape_in_open_air(controller, shape):
    failed = []
    for seed in range(10):
        m = swarmnav.simulate(compact(shape), controller=controller, seed=seed).metrics
        formed = m["shape_formation_time_s"] is not None and m["shape_formation_time_s"] <= 60.0
        clean = m["all_arrived"] and (m["obstacle_collisions"], m["drone_collisions"]) == (0, 0)
        if not (clean and formed and m["shape_kept_fraction"] >= 0.8):
            failed.append(seed)
    assert len(failed) <= (1 if controller in REPULSION_ONLY else 0), failed


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("world", ["wedge-forest", "line-gap", "hexagon-forest", "ring-corridor"])
def test_a_built_in_shape_forms_passes_without_contact_and_comes_back(world, seed):
    result = swarmnav.simulate(world, controller="coaware", seed=seed)
    m = result.metrics
    assert m["all_arrived"] and (m["obstacle_collisions"], m["drone_collisions"]) == (0, 0)
    assert m["shape_formation_time_s"] is not None and m["shape_formation_time_s"] <= 60.0
    reshapes = [e for e in result.events if e["event"] == "reshape"]
    hold = 6 * 12.0 / 8.0  # the column of 7 (8 in the ring: more) passing at cruise speed
    for e, after in zip(reshapes, [*reshapes[1:], None][: len(reshapes)], strict=True):
        if e["shape"] != "restored" and after is None:  # narrowed to the end: only if it ended before the hold
            assert m["time_to_destination_s"] - e["t"] < hold + 2.0
    if reshapes and reshapes[-1]["shape"] == "restored" and m["time_to_destination_s"] - reshapes[-1]["t"] > 25.0:
        assert m["shape_restores"] >= 1 and m["shape_restore_max_s"] <= 25.0  # back in shape once past


@pytest.mark.parametrize("seed", range(3))
def test_the_line_folds_into_a_column_for_the_gap_and_opens_out_within_20_s_of_the_wall(seed):
    result = swarmnav.simulate("line-gap", controller="coaware", seed=seed)
    taken = [e["shape"] for e in result.events if e["event"] == "reshape"]
    assert taken[0] == "column" and taken[-1] == "restored"
    t, x, error = (result.trajectory.column(c).to_numpy() for c in ("t", "x", "shape_error"))
    past = t[(x > 355.0)].min()  # the first drone past the wall (x 345-355)
    last_past = max(t[(x > 355.0) & (result.trajectory.column("drone").to_numpy() == d)].min() for d in range(1, 8))
    band = result.metrics["shape_band"]
    back = t[(t > last_past) & (error <= band)]
    assert past < last_past and back.size and back.min() - last_past <= 20.0


def head_sees(obstacles, heard=(), reach_left=36.0, reach_right=36.0, nearest=12.0):
    """What a head at (100, 250) facing east wants of its shape among ``obstacles``, hearing
    drones at ``heard`` (absolute positions)."""
    from swarmnav.core.records import ReshapeParams
    from swarmnav.core.reshape import wanted_shape
    from swarmnav.sensors.range import beam_angles, new_sensed

    sensed = new_sensed(1, 31, 8)
    others = [tuple(h) for h in heard]
    sensed.ranges[0] = scan((100.0, 250.0), 0.0, obstacles, others=others)
    sensed.neighbour_count[0] = len(others)
    for k, (x, y) in enumerate(others):
        sensed.neighbour_position[0, k] = (x - 100.0, y - 250.0)
    params = ReshapeParams(True, 40.0, 6.0, 9.0, 0.5, 0.05, reach_left, reach_right, nearest, 2.25, 0.25)
    return wanted_shape(0, 0.0, sensed, beam_angles(31, 180.0), params, 0.75)


def wall_with_opening(width: float, at: float = 125.0):
    half = width / 2.0
    return obstacles_from(rectangles=[((at, 250 + half + 100), (10, 200), 0), ((at, 250 - half - 100), (10, 200), 0)])


def test_an_opening_narrower_than_the_shape_folds_it_and_a_wide_one_scales_it():
    # core/reshape.py: room bounded on both sides; sigma = (W - m) / E; below min_spacing: the column
    assert head_sees(wall_with_opening(20.0)) == (1.0, 1.0)  # 20 m for 72 m of line: the column
    fold, scale = head_sees(wall_with_opening(60.0))
    assert fold == 0.0 and scale == pytest.approx(math.floor((30.0 - 2.25) / 36.0 * 20) / 20)
    assert head_sees(wall_with_opening(100.0)) == (0.0, 1.0)  # it fits


def test_an_obstacle_on_one_side_only_is_no_opening():
    one_side = obstacles_from(rectangles=[((125, 250 + 10 + 100), (10, 200), 0)])
    assert head_sees(one_side) == (0.0, 1.0)


def test_the_squad_mates_a_head_hears_are_not_an_opening():
    mates = [(100.0, 262.0), (100.0, 238.0), (95.0, 274.0), (95.0, 226.0)]
    beside = obstacles_from(circles=[(x, y, 0.25) for x, y in mates[:0]])
    assert head_sees(beside, heard=mates) == (0.0, 1.0)
    posts = obstacles_from(circles=[(110.0, 263.0, 2.0), (110.0, 237.0, 2.0)])  # two posts where mates might be
    assert head_sees(posts) == (1.0, 1.0)


def test_squads_each_fly_the_shape_round_their_own_head():
    # every squad takes the shape; the run's shape measures are over squads (metrics/shape.py)
    groups = [[60 + 15 * (k % 3), 130 + 15 * (k // 3)] for k in range(5)]
    groups += [[x, y + 200] for x, y in groups]
    scn = swarmnav.load_scenario("open", ["swarm.count=10", "swarm.squad_size=5", "formation.shape=wedge",
                                          f"swarm.positions={groups}", "destination=null",
                                          "destinations={points: [[650, 150], [650, 350]]}"])  # fmt: skip
    result = swarmnav.simulate(scn, controller="orca", seed=1)
    m = result.metrics
    assert m["all_arrived"] and (m["obstacle_collisions"], m["drone_collisions"]) == (0, 0)
    for squad in m["squads"].values():
        assert squad["shape_formation_time_s"] <= 60.0 and squad["shape_kept_fraction"] >= 0.8
    t, d, leader = (result.trajectory.column(c).to_numpy() for c in ("t", "drone", "leader"))
    late = t == t[t < 30].max()
    follows = dict(zip(d[late].tolist(), leader[late].tolist(), strict=True))
    assert {follows[k] for k in (2, 3)} == {1} and {follows[k] for k in (7, 8)} == {6}  # each squad its own head
