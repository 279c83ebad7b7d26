"""ORCA against RVO2 itself (pyrvo, a binding of RVO2 2.0.3): given the same agents, obstacles,
neighbours and preferred velocities, our new velocity is RVO2's, step after step, on RVO2's own
Blocks example and on an antipodal circle."""

import math

import numpy as np
import pyrvo  # RVO2 2.0.3 itself (a test dependency)
import pytest

from swarmnav.controllers.shared.orca_core import (
    agent_lines,
    agent_of,
    nearest_agents,
    nearest_obstacle_edges,
    neighbours_of,
    new_lines,
    new_velocity,
    obstacle_lines,
    obstacle_vertices,
    params_of,
    vertices_from,
)

# RVO2 computes in float32, we in float64: the same formulas agree to float32's precision
TOLERANCE = 2e-5

BLOCKS = [
    [(-10, 40), (-40, 40), (-40, 10), (-10, 10)],
    [(10, 40), (10, 10), (40, 10), (40, 40)],
    [(10, -40), (40, -40), (40, -10), (10, -10)],
    [(-10, -40), (-10, -10), (-40, -10), (-40, -40)],
]


def _v(p):
    return (p.x, p.y) if hasattr(p, "x") else (p[0], p[1])


def blocks_simulator():
    """examples/Blocks.cc: 100 agents in four 5 × 5 groups, each to the opposite corner."""
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(0.25)
    sim.set_agent_defaults(15.0, 10, 5.0, 5.0, 2.0, 2.0)
    goals = []
    for i in range(5):
        for j in range(5):
            for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
                sim.add_agent((sx * (55.0 + i * 10.0), sy * (55.0 + j * 10.0)))
                goals.append((-sx * 75.0, -sy * 75.0))
    for block in BLOCKS:
        sim.add_obstacle([tuple(map(float, p)) for p in block])
    sim.process_obstacles()
    return sim, goals, (0.25, 15.0, 10, 5.0, 5.0, 2.0, 2.0)


def circle_simulator(n=24, radius_m=40.0):
    """examples/Circle.cc's setting: agents on a circle, each to its antipode."""
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(0.25)
    sim.set_agent_defaults(15.0, 10, 10.0, 10.0, 1.5, 2.0)
    goals = []
    for k in range(n):
        a = 2 * math.pi * k / n
        sim.add_agent((radius_m * math.cos(a), radius_m * math.sin(a)))
        goals.append((-radius_m * math.cos(a), -radius_m * math.sin(a)))
    return sim, goals, (0.25, 15.0, 10, 10.0, 10.0, 1.5, 2.0)


def rvo_vertices(sim):
    """RVO2's obstacle vertices after processObstacles (with any split its kd-tree made)."""
    count = sim.get_num_obstacle_vertices()
    point = np.array([_v(sim.get_obstacle_vertex(v)) for v in range(count)], np.float64).reshape(-1, 2)
    nexts = np.array([sim.get_next_obstacle_vertex(v) for v in range(count)], np.int64)
    prev = np.array([sim.get_prev_obstacle_vertex(v) for v in range(count)], np.int64)
    convex = np.array([(point[prev[v], 0] - point[nexts[v], 0]) * (point[v, 1] - point[prev[v], 1])
                       - (point[prev[v], 1] - point[nexts[v], 1]) * (point[v, 0] - point[prev[v], 0]) >= 0
                       for v in range(count)], np.bool_)  # fmt: skip
    return vertices_from(point, nexts, prev, convex)


def preferred(sim, goals, rng):
    for i in range(sim.get_num_agents()):
        p = np.array(_v(sim.get_agent_position(i)))
        g = np.array(goals[i]) - p
        if g @ g > 1.0:
            g = g / np.linalg.norm(g)
        a, d = rng.uniform(0, 2 * math.pi), rng.uniform(0, 1e-4)  # Blocks.cc's symmetry breaking
        sim.set_agent_pref_velocity(i, (float(g[0] + d * math.cos(a)), float(g[1] + d * math.sin(a))))


def _spread(agent_args, params, vertices, edges, neighbours, n_agents, lines, rng, tries=40):
    """How far our own answer moves when the agent's position and velocity move by float32's
    rounding (6e-8 relative): the conditioning of the linear program there."""
    position, velocity, pref = agent_args
    base = new_velocity(agent_of(position, velocity, pref), params, vertices, edges, len(edges), neighbours, n_agents,
                        lines)  # fmt: skip
    worst = 0.0
    for _ in range(tries):
        p = position * (1 + rng.normal(0, 6e-8, 2))
        v = velocity * (1 + rng.normal(0, 6e-8, 2))
        o = new_velocity(agent_of(p, v, pref), params, vertices, edges, len(edges), neighbours, n_agents, lines)
        worst = max(worst, math.hypot(o[0] - base[0], o[1] - base[1]))
    return worst


def cross_check(sim, goals, setting, steps, rng):
    """Step RVO2; before each step, record every agent's state; after it, give our kernels the
    same state and RVO2's own neighbour lists, and compare the lines and the new velocity.
    Returns (velocity errors, ill-conditioned excess, decisions with obstacle lines)."""
    dt, _, _, tau, tau_obst, radius, max_speed = setting
    params = params_of(tau, tau_obst, radius, max_speed, dt)
    no_obstacles = obstacle_vertices([[(1e6, 1e6), (1e6 + 1, 1e6)]])
    vertices = rvo_vertices(sim) if sim.get_num_obstacle_vertices() else no_obstacles
    lines = new_lines(64)
    n = sim.get_num_agents()
    errors, excess, with_obstacles = [], [], 0
    line_errors = []
    for _ in range(steps):
        preferred(sim, goals, rng)
        pos = np.array([_v(sim.get_agent_position(i)) for i in range(n)])
        vel = np.array([_v(sim.get_agent_velocity(i)) for i in range(n)])
        pref = np.array([_v(sim.get_agent_pref_velocity(i)) for i in range(n)])
        sim.do_step()
        for i in range(n):
            agents = [sim.get_agent_agent_neighbor(i, k) for k in range(sim.get_agent_num_agent_neighbors(i))]
            edges = np.array([sim.get_agent_obstacle_neighbor(i, k)
                              for k in range(sim.get_agent_num_obstacle_neighbors(i))], np.int64)  # fmt: skip
            neighbours = neighbours_of(pos[agents], vel[agents], np.full(len(agents), radius))
            ours = new_velocity(agent_of(pos[i], vel[i], pref[i]), params, vertices, edges, len(edges), neighbours,
                                len(agents), lines)  # fmt: skip
            count = obstacle_lines(agent_of(pos[i], vel[i], pref[i]), params, vertices, edges, len(edges), lines)
            count = agent_lines(agent_of(pos[i], vel[i], pref[i]), params, neighbours, len(agents), lines, count)
            assert count == sim.get_agent_num_orca_lines(i)
            for k in range(count):
                direction, point = sim.get_agent_orca_line(i, k)
                off_point = np.abs(lines.point[k] - point).max() / max(1.0, np.abs(point).max())
                line_errors.append(max(np.abs(lines.direction[k] - direction).max(), off_point))
            theirs = _v(sim.get_agent_velocity(i))
            error = math.hypot(ours[0] - theirs[0], ours[1] - theirs[1])
            errors.append(error)
            if error > TOLERANCE:
                spread = _spread((pos[i], vel[i], pref[i]), params, vertices, edges, neighbours, len(agents), lines,
                                 np.random.default_rng(len(errors)))  # fmt: skip
                excess.append(error - 2.0 * spread)
            with_obstacles += len(edges) > 0
    line_errors = np.array(line_errors)
    # the half-planes: closed formulas, the same to float32's precision in all but a few per
    # thousand: legs at grazing incidence (sqrt(d² - r²), d ≈ r) and the branch tests at their
    # boundaries (cut-off circle or legs), where float32 and float64 take different, equally
    # valid sides (measured on Blocks: 99.9 % within 2.3e-6, the worst 0.03)
    assert np.quantile(line_errors, 0.999) < 1e-5, np.quantile(line_errors, 0.999)
    return np.array(errors), excess, with_obstacles


def test_blocks_new_velocities_are_rvo2s():
    sim, goals, setting = blocks_simulator()
    errors, excess, with_obstacles = cross_check(sim, goals, setting, 300, np.random.default_rng(0))
    assert len(errors) == 30_000 and with_obstacles > 1_000  # the obstacle lines are exercised
    # measured: 29,988 of 30,000 within 1e-5 (most within 1e-6). The rest are linear programs
    # whose answer moves as much as it differs when the input moves by float32's rounding, which
    # RVO2 computes in: there float32 and float64 are both right to their precision
    assert (errors <= TOLERANCE).mean() > 0.999
    assert max(excess, default=0.0) <= TOLERANCE, excess


def test_antipodal_circle_new_velocities_are_rvo2s():
    sim, goals, setting = circle_simulator()
    errors, excess, _ = cross_check(sim, goals, setting, 200, np.random.default_rng(1))
    assert len(errors) == 24 * 200
    assert errors.max() < 1e-6 and not excess  # measured: 2.5e-7 at most


def test_neighbour_selection_is_rvo2s():
    sim, goals, setting = blocks_simulator()
    rng = np.random.default_rng(2)
    n = sim.get_num_agents()
    vertices = rvo_vertices(sim)
    out_agents = np.empty(10, np.int64)
    out_edges = np.empty(vertices.point.shape[0], np.int64)
    range_obst = (5.0 * 2.0 + 2.0) ** 2  # RVO2: (timeHorizonObst * maxSpeed + radius)^2
    checked = 0
    for _ in range(120):
        preferred(sim, goals, rng)
        pos = np.array([_v(sim.get_agent_position(i)) for i in range(n)])
        sim.do_step()
        for i in range(n):
            k = nearest_agents(i, pos, np.ones(n, np.bool_), 15.0, 10, out_agents)
            theirs = [sim.get_agent_agent_neighbor(i, j) for j in range(sim.get_agent_num_agent_neighbors(i))]
            assert sorted(out_agents[:k].tolist()) == sorted(theirs)
            m = nearest_obstacle_edges(pos[i], vertices, range_obst, out_edges, np.empty(out_edges.shape[0]))
            theirs = [sim.get_agent_obstacle_neighbor(i, j) for j in range(sim.get_agent_num_obstacle_neighbors(i))]
            assert sorted(out_edges[:m].tolist()) == sorted(theirs)
            checked += m
    assert checked > 0


def test_a_head_on_pair_passes_and_keeps_apart():
    """The law itself, without RVO2: two agents flying at each other both turn, reciprocally."""
    params = params_of(5.0, 5.0, 1.0, 2.0, 0.1)
    lines = new_lines(8)
    none = obstacle_vertices([[(1e6, 1e6), (1e6 + 1, 1e6)]])
    a = agent_of((0.0, 0.0), (1.0, 0.0), (1.0, 0.0))
    b = neighbours_of([(6.0, 0.0)], [(-1.0, 0.0)], [1.0])
    vx, vy = new_velocity(a, params, none, np.empty(0, np.int64), 0, b, 1, lines)
    assert abs(vy) > 0.05 and math.hypot(vx, vy) <= 2.0 + 1e-9  # it turns, within max_speed
    # the other turns the same way round (each takes half): they pass on opposite sides
    a2 = agent_of((6.0, 0.0), (-1.0, 0.0), (-1.0, 0.0))
    b2 = neighbours_of([(0.0, 0.0)], [(1.0, 0.0)], [1.0])
    wx, wy = new_velocity(a2, params, none, np.empty(0, np.int64), 0, b2, 1, lines)
    assert vy * wy < 0
    free = new_velocity(agent_of((0.0, 0.0), (1.0, 0.0), (1.0, 0.0)), params, none, np.empty(0, np.int64), 0,
                        neighbours_of([(0.0, 50.0)], [(0.0, 0.0)], [1.0]), 1, lines)  # fmt: skip
    assert free == pytest.approx((1.0, 0.0))  # nothing in the way: the preferred velocity
