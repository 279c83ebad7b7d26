"""olfati: Olfati-Saber's Algorithm 3, its pieces and its law on constructed observations."""

import math

import numpy as np
import pytest

import swarmnav
from swarmnav.controllers.olfati import Olfati, bump, phi, phi_alpha, phi_beta, sigma_norm
from swarmnav.testing import decide, observation

DEST = (500.0, 0.0)


def test_sigma_norm_bump_and_action_functions_are_the_papers():
    eps = 0.1
    assert sigma_norm(0.0, eps) == 0.0
    assert sigma_norm(100.0, eps) == pytest.approx((math.sqrt(1 + eps * 100.0) - 1) / eps)
    h = 0.2
    assert bump(0.1, h) == 1.0 and bump(1.0, h) == 0.0 and bump(1.5, h) == 0.0
    assert bump(0.6, h) == pytest.approx(0.5 * (1 + math.cos(math.pi * 0.4 / 0.8)))
    assert phi(0.0, 5.0, 5.0) == 0.0  # a = b: c = 0, phi odd
    assert phi(10.0, 5.0, 5.0) > 0.0 > phi(-10.0, 5.0, 5.0)
    assert phi(1e6, 5.0, 5.0) == pytest.approx(5.0)  # bounded by a
    d, r = 12.0, 14.4
    d_a, r_a = sigma_norm(d * d, eps), sigma_norm(r * r, eps)
    assert phi_alpha(d_a, r_a, d_a, 0.2, 5.0, 5.0) == pytest.approx(0.0)  # the lattice distance: no force
    assert phi_alpha(sigma_norm(64.0, eps), r_a, d_a, 0.2, 5.0, 5.0) < 0.0  # closer: repelled
    assert phi_alpha(sigma_norm(13.5**2, eps), r_a, d_a, 0.2, 5.0, 5.0) > 0.0  # farther, within r: attracted
    assert phi_alpha(r_a * 1.01, r_a, d_a, 0.2, 5.0, 5.0) == 0.0  # beyond r: nothing
    d_b = sigma_norm(13.5**2, eps)
    assert -2.0 <= phi_beta(sigma_norm(4.0, eps), d_b, 0.9) < -1.0  # near an obstacle: pushed hard
    assert phi_beta(d_b * 1.01, d_b, 0.9) == 0.0  # beyond d': nothing


def command(**kwargs):
    obs = observation((0.0, 0.0), 0.0, DEST, velocity=(8.0, 0.0), **kwargs)
    velocity, mode, _ = decide(Olfati(), obs)
    return velocity, mode


def test_a_drone_nearer_than_the_lattice_distance_is_repelled_and_a_farther_one_attracted():
    free, _ = command()
    near, _ = command(neighbours=[((0.0, 6.0), (8.0, 0.0))])
    far, _ = command(neighbours=[((0.0, 13.8), (8.0, 0.0))])
    assert near[1] < free[1] - 1e-3  # pushed away from the drone on its left
    assert far[1] > free[1] + 1e-6  # pulled toward it
    beyond, _ = command(neighbours=[((0.0, 20.0), (8.0, 0.0))])
    assert beyond == pytest.approx(free)


def test_a_wall_within_d_prime_pushes_away_and_brakes_the_approach():
    angles = np.radians(np.linspace(-90, 90, 31))
    ranges = np.where(np.abs(angles) < math.radians(60), 8.0 / np.cos(angles), np.inf)
    walled, mode = command(ranges=ranges)
    free, _ = command()
    assert mode == "avoidance"
    assert walled[0] < free[0] - 0.1  # braking toward the wall 8 m ahead
    far = np.where(np.isfinite(ranges), ranges * 3.0, np.inf)  # 24 m: beyond d' = 13.5 m
    assert command(ranges=far)[0] == pytest.approx(free)


def test_gamma_agent_pulls_to_the_slot_and_the_acceleration_is_saturated():
    config_obs = observation((0.0, 0.0), 0.0, DEST, velocity=(0.0, 0.0))
    v, mode, following = decide(Olfati(), config_obs)
    assert mode == "self_lead" and not following and v[0] > 0.0  # toward the destination
    dt, a_max = config_obs.config.dt, config_obs.config.max_accel
    assert math.hypot(*v) == pytest.approx(a_max * dt)  # the pull saturated at max_accel
    # a follower 30 m behind its slot (leader 42 m ahead, flying east at 8 m/s) speeds up
    behind = observation((0.0, 0.0), 0.0, DEST, velocity=(8.0, 0.0), leader=(42.0, 0.0), leader_velocity=(8.0, 0.0))
    v, mode, following = decide(Olfati(), behind)
    assert following and mode == "formation" and v[0] > 8.0


def test_olfati_flies_the_open_queue_without_collisions():
    for seed in range(3):
        m = swarmnav.simulate("open", controller="olfati", seed=seed).metrics
        assert m["all_arrived"] and m["obstacle_collisions"] == 0 and m["drone_collisions"] == 0, seed
