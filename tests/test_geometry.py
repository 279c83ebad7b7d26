"""Rays and distances against hand-computed answers."""

import math

import numpy as np
import pytest

from swarmnav.core.geometry import inside_polygon, point_segment_distance, ray_circle, signed_distance, wrap_angle
from swarmnav.testing import obstacles_from, scan


def test_ray_circle_hits_front_surface():
    assert ray_circle(0, 0, 1, 0, 10, 0, 2) == pytest.approx(8.0)
    # off-centre by 1 m: distance 10 - sqrt(4 - 1)
    assert ray_circle(0, 1, 1, 0, 10, 0, 2) == pytest.approx(10 - math.sqrt(3))


def test_ray_circle_misses_behind_and_beside():
    assert ray_circle(0, 0, -1, 0, 10, 0, 2) == math.inf
    assert ray_circle(0, 3, 1, 0, 10, 0, 2) == math.inf
    assert ray_circle(10, 0, 1, 0, 10, 0, 2) == 0.0  # starting inside


def test_scan_rotated_rectangle():
    # a 10 x 4 box at (20, 0) rotated 90° stands with its long side across the beam: the
    # near face lies at x = 20 - 4/2 = 18
    obstacles = obstacles_from(rectangles=[((20.0, 0.0), (10.0, 4.0), 90.0)])
    ranges = scan((0.0, 0.0), 0.0, obstacles, beams=3, fov=90)
    assert ranges[1] == pytest.approx(18.0)
    # a 4 x 4 box rotated 45° points a corner at the drone: 20 - half its diagonal
    obstacles = obstacles_from(rectangles=[((20.0, 0.0), (4.0, 4.0), 45.0)])
    ranges = scan((0.0, 0.0), 0.0, obstacles, beams=3, fov=90)
    assert ranges[1] == pytest.approx(20.0 - 2.0 * math.sqrt(2.0))


def test_scan_concave_polygon_sees_into_the_notch():
    # a U open toward the drone: the beam straight ahead enters the notch and hits its bottom
    u_shape = [(10, -5), (20, -5), (20, 5), (10, 5), (10, 2), (16, 2), (16, -2), (10, -2)]
    obstacles = obstacles_from(polygons=[u_shape])
    ranges = scan((0.0, 0.0), 0.0, obstacles, beams=3, fov=90)
    assert ranges[1] == pytest.approx(16.0)
    # beams at ±45° reach x = 10 at |y| = 10 > 5: they pass beside the U
    assert np.isinf(ranges[0]) and np.isinf(ranges[2])
    up = scan((13.0, 0.0), 90.0, obstacles, beams=1, fov=1)
    assert up[0] == pytest.approx(2.0)  # from inside the notch to the arm at y = 2


def test_scan_range_limit_and_other_drones():
    obstacles = obstacles_from(circles=[(50.0, 0.0, 2.0)])
    assert np.isinf(scan((0.0, 0.0), 0.0, obstacles, beams=1, fov=1)[0])  # 48 m > range 40
    ranges = scan((0.0, 0.0), 0.0, obstacles, beams=1, fov=1, others=[(5.0, 0.0)], body_width=0.5)
    assert ranges[0] == pytest.approx(4.75)


def test_point_distances_and_inside():
    assert point_segment_distance(0, 3, -1, 0, 1, 0) == pytest.approx(3.0)
    assert point_segment_distance(4, 0, -1, 0, 1, 0) == pytest.approx(3.0)
    square = obstacles_from(polygons=[[(0, 0), (10, 0), (10, 10), (0, 10)]])
    assert signed_distance(5.0, 5.0, 0, square) == pytest.approx(-5.0)
    assert signed_distance(13.0, 14.0, 0, square) == pytest.approx(5.0)
    assert inside_polygon(5.0, 5.0, square.segments, 0, 4)
    assert not inside_polygon(15.0, 5.0, square.segments, 0, 4)


def test_wrap_angle_is_the_modulo_bit_for_bit():
    # its fast paths must give exactly (a + pi) % 2 pi - pi, compiled and interpreted, or
    # trajectories would change in the last bit
    rng = np.random.default_rng(0)
    edges = [k * math.pi + d * 1e-15 * max(1, abs(k)) for k in range(-9, 10) for d in range(-3, 4)]
    values = [*rng.uniform(-25, 25, 20000), *rng.normal(0, 1e-9, 2000), *edges, 0.0, -0.0, 1e300, -1e300]
    python = getattr(wrap_angle, "py_func", wrap_angle)
    for a in values:
        expected = (a + math.pi) % (2.0 * math.pi) - math.pi
        for f in (wrap_angle, python):
            got = f(a)
            assert got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected), a
    assert math.isnan(wrap_angle(math.nan)) and math.isnan(wrap_angle(math.inf))
