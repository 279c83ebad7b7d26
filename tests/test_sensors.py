"""Range-sensor noise and dropout statistics, and neighbour sensing."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import swarmnav
from swarmnav.core.geometry import ray_circle
from swarmnav.sensors.range import beam_angles, beams_toward, fast_atan2, hash_normal, hash_uniform


def test_beam_fan():
    a = beam_angles(31, 180)
    assert a[0] == pytest.approx(-np.pi / 2) and a[-1] == pytest.approx(np.pi / 2)
    assert np.allclose(np.diff(a), np.radians(6))


def test_hash_noise_is_standard_normal_and_keyed():
    samples = np.array([hash_normal(7, s, d, b) for s in range(100) for d in range(10) for b in range(10)])
    assert abs(samples.mean()) < 0.05
    assert samples.std() == pytest.approx(1.0, abs=0.05)
    assert hash_uniform(1, 2, 3, 4) == hash_uniform(1, 2, 3, 4)
    assert hash_uniform(1, 2, 3, 4) != hash_uniform(2, 2, 3, 4)


def _sensed(noise_std=0.0, dropout=0.0, steps=200):
    """Returns of a hovering drone facing a wall 20 m ahead, over many steps."""
    scn = swarmnav.load_scenario(
        "open",
        [
            "swarm.count=1",
            "swarm.positions=[[100, 250]]",
            "destination=[600, 250]",
            "obstacles=[{rectangle: {center: [125, 250], size: [10, 200]}}]",
            f"sensors.obstacle.noise_std={noise_std}",
            f"sensors.obstacle.dropout={dropout}",
            "sensors.obstacle.beams=5",
            "sensors.obstacle.fov=20",
            f"duration={steps * 0.05}",
        ],
    )

    class Hover(swarmnav.PerDroneController):
        name = "hover"
        seen = []

        def act_one(self, o):
            Hover.seen.append(o.ranges.copy())
            return swarmnav.Command((0.0, 0.0), "self_lead")

    Hover.seen = []
    swarmnav.simulate(scn, controller=Hover())
    return np.array(Hover.seen)


def test_noise_has_the_configured_spread():
    clean = _sensed()
    assert np.allclose(clean[:, 2], 20.0)
    noisy = _sensed(noise_std=0.3)
    err = noisy[:, 2] - 20.0
    assert abs(err.mean()) < 0.06
    assert err.std() == pytest.approx(0.3, rel=0.15)


def test_dropout_fraction():
    dropped = np.isinf(_sensed(dropout=0.25)).mean()
    assert dropped == pytest.approx(0.25, abs=0.04)


@settings(max_examples=1000, deadline=None)
@given(
    dx=st.floats(-60, 60),
    dy=st.floats(-60, 60),
    radius=st.floats(0.05, 20),
    heading=st.floats(-10, 10),
    beams=st.sampled_from([1, 2, 3, 7, 31, 64, 360]),
    fov=st.sampled_from([90.0, 180.0, 200.0, 270.0, 300.0, 350.0, 360.0]),
)
def test_beam_window_holds_every_beam_that_meets_the_circle(dx, dy, radius, heading, beams, fov):
    # beams_toward's window comes from approximate bounds; the ray tests rely on it holding
    # every beam that can hit, or returns would be lost. Wide fans of few beams (2 over 270°)
    # are spaced wider than a full circle would be: beam nb is not beam 0 again
    angles = beam_angles(beams, fov)
    lo, hi = beams_toward(dx, dy, radius, heading, angles)
    window = {b % beams for b in range(lo, hi + 1)}
    for b in range(beams):
        a = heading + angles[b]
        if np.isfinite(ray_circle(0.0, 0.0, math.cos(a), math.sin(a), dx, dy, radius)):
            assert b in window


def test_fast_atan2_is_within_its_bound():
    rng = np.random.default_rng(0)
    for y, x in rng.normal(size=(20000, 2)) * 10.0 ** rng.uniform(-3, 3, size=(20000, 2)):
        assert abs(fast_atan2(y, x) - math.atan2(y, x)) < 1e-3
