"""Wind (core/wind.py): a steady velocity the kinematic drone drifts with, and Dryden gusts with the
variance and correlation of their form, the same for the same seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.core.wind import WindParams, blow, new_wind


def gusts(sigma: float, length: float, airspeed: float, seed: int, steps: int, dt: float = 0.05) -> np.ndarray:
    params = WindParams(0.0, 0.0, sigma, length, airspeed, seed)
    wind = new_wind(params)
    out = np.empty((steps, 2))
    for k in range(steps):
        blow(k, dt, params, wind)
        out[k] = wind[:2]
    return out


def test_dryden_gusts_have_their_intensity_and_their_length_scale():
    # a first-order Dryden filter: variance sigma^2 and autocorrelation exp(-V tau / L)
    sigma, length, airspeed, dt = 2.9, 62.0, 8.0, 0.05
    g = gusts(sigma, length, airspeed, seed=3, steps=400_000, dt=dt)
    assert np.abs(g.mean(axis=0)).max() < 0.1 * sigma
    assert g.std(axis=0) == pytest.approx([sigma, sigma], rel=0.05)
    u = g[:, 0] - g[:, 0].mean()
    for tau in (0.5 * length / airspeed, length / airspeed, 2.0 * length / airspeed):
        lag = int(round(tau / dt))
        r = float(np.dot(u[:-lag], u[lag:]) / np.dot(u, u))
        assert r == pytest.approx(math.exp(-airspeed * tau / length), abs=0.05)
    assert abs(np.corrcoef(g[:, 0], g[:, 1])[0, 1]) < 0.05  # the two components are independent


def test_the_same_seed_blows_the_same_gusts():
    assert np.array_equal(gusts(1.5, 62.0, 8.0, 7, 500), gusts(1.5, 62.0, 8.0, 7, 500))
    assert not np.array_equal(gusts(1.5, 62.0, 8.0, 7, 500), gusts(1.5, 62.0, 8.0, 8, 500))
    assert not gusts(0.0, 62.0, 8.0, 7, 500).any()


class Hover(swarmnav.PerDroneController):
    name = "hover"

    def act_one(self, o):
        return swarmnav.Command((0.0, 0.0), "self_lead")


def test_a_hovering_drone_drifts_with_the_steady_wind_and_its_gps_sees_it():
    scn = swarmnav.load_scenario("open", ["swarm.count=1", "swarm.positions=[[300, 250]]", "duration=10",
                                          "wind={velocity: [3, -1.5]}"])  # fmt: skip
    result = swarmnav.simulate(scn, controller=Hover())
    t, x, y, vx, vy = (result.trajectory.column(c).to_numpy() for c in ("t", "x", "y", "vx", "vy"))
    assert (x[-1] - 300.0, y[-1] - 250.0) == pytest.approx((3.0 * t[-1], -1.5 * t[-1]), abs=1e-6)
    assert (vx[-1], vy[-1]) == pytest.approx((3.0, -1.5))
    # its energy is the air's: hovering in the air costs the hover power whatever the wind
    calm = swarmnav.simulate(swarmnav.load_scenario("open", ["swarm.count=1", "swarm.positions=[[300, 250]]",
                                                             "duration=10"]), controller=Hover())  # fmt: skip
    assert result.metrics["energy_J"] == pytest.approx(calm.metrics["energy_J"])


def test_wind_leaves_a_calm_run_as_it_was():
    calm = swarmnav.simulate("paper", seed=2)
    zero = swarmnav.simulate(swarmnav.load_scenario("paper", ["wind={velocity: [0, 0], gusts: {intensity: 0}}"]),
                             seed=2)  # fmt: skip
    assert np.array_equal(calm.trajectory.column("x").to_numpy(), zero.trajectory.column("x").to_numpy())
