"""Splitting the drones into chunks, one per thread, changes nothing: the parallel kernels
give, bit for bit, what a single chunk gives (on a fleet large enough to be split)."""

from __future__ import annotations

import copy

import numba
import numpy as np
import pytest

import swarmnav
from swarmnav import engine
from swarmnav.collisions import SLOTS, contacts
from swarmnav.controllers.coaware import coaware_kernel, coaware_kernel_parallel
from swarmnav.drones import ACTIVE, LOST
from swarmnav.geometry import Parallel, Serial, bin_points, drone_split
from swarmnav.sensors import new_sensor_scratch, sense_all

N = 400

pytestmark = pytest.mark.skipif(numba.get_num_threads() < 2, reason="one thread: the drones are never split")


@pytest.fixture(scope="module")
def fleet_state():
    """advance()'s arguments at the start of its second chunk of steps (the queues forming)."""
    captured = []
    real = engine.advance

    def spy(split, first, last, *args):
        if first > 0 and not captured:
            captured.append(copy.deepcopy(args))
        return real(split, first, last, *args)

    scn = swarmnav.load_scenario("fleet", [f"swarm.count={N}", "obstacle_field.count=300", "duration=20"])
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(engine, "advance", spy)
        swarmnav.simulate(scn, seed=3)
    assert captured, "the run ended within one chunk of steps"
    return captured[0]


def test_the_fleet_is_split(fleet_state):
    assert isinstance(drone_split(N), Parallel)
    assert drone_split(N).chunks == min(N, numba.get_num_threads())
    assert isinstance(drone_split(5), Serial)


def test_sensing_does_not_depend_on_the_split(fleet_state):
    params, memory, _, _, _, seed, dt, _, S, O, G, _, _, X, *_ = fleet_state
    designated, reattach, beam_angles, dropout, sensor_range, neighbour_range, half_width = fleet_state[17:24]
    pos, vel, heading, status = S[0], S[1], S[2], S[4]
    followed, link_up, sensor_up, noise_std = S[11], S[13], S[14], S[15]
    present = status != LOST
    active = status == ACTIVE
    D = (*G[:5], G[5].copy(), G[6].copy())
    bin_points(pos, present, *D, np.empty(pos.shape[0], np.int64), np.empty(G[3] * G[4], np.int64))
    args = (7, seed, pos, vel, heading, present, active, followed, link_up, sensor_up, noise_std, 0.1, beam_angles,
            sensor_range, neighbour_range, half_width, O, D)  # fmt: skip
    split = [np.full_like(a, -1) for a in X]
    whole = [np.full_like(a, -1) for a in X]
    sense_all(Parallel(numba.get_num_threads()), None, *args, *split)
    sense_all(Serial(), new_sensor_scratch(beam_angles, O[0].shape[0]), *args, *whole)
    assert np.isfinite(whole[0]).any()
    for a, b in zip(split, whole, strict=True):
        assert np.array_equal(a, b)


def test_sensing_scratch_can_be_kept_from_step_to_step(fleet_state):
    """The engine makes the sensing scratch once per run: what a step left in it must not
    change the next step's returns (an obstacle marked as cast against, above all)."""
    _, _, _, _, _, seed, _, _, S, O, G, _, _, X, *_ = fleet_state
    designated, reattach, beam_angles, dropout, sensor_range, neighbour_range, half_width = fleet_state[17:24]
    pos, vel, heading, status = S[0], S[1], S[2], S[4]
    present = status != LOST
    active = status == ACTIVE
    D = (*G[:5], G[5].copy(), G[6].copy())
    bin_points(pos, present, *D, np.empty(pos.shape[0], np.int64), np.empty(G[3] * G[4], np.int64))
    rest = (pos, vel, heading, present, active, S[11], S[13], S[14], S[15], 0.0, beam_angles, sensor_range,
            neighbour_range, half_width, O, D)  # fmt: skip
    kept = new_sensor_scratch(beam_angles, O[0].shape[0])
    outputs = []
    for step, scratch in ((7, kept), (8, kept), (8, new_sensor_scratch(beam_angles, O[0].shape[0]))):
        out = [np.full_like(a, -1) for a in X]
        sense_all(Serial(), scratch, step, seed, *rest, *out)
        outputs.append(out)
    assert np.isfinite(outputs[1][0]).any()
    for a, b in zip(outputs[1], outputs[2], strict=True):
        assert np.array_equal(a, b)


def test_decisions_do_not_depend_on_the_split(fleet_state):
    params, memory, out_v, out_m, out_f, _, dt, _, S, _, _, _, _, X, *_ = fleet_state
    beam_angles = fleet_state[19]
    destination, config = fleet_state[24], fleet_state[25]
    ranges, lvis, lpos, lvel, lhead = X
    active = S[4] == ACTIVE
    inputs = (300 * dt, S[0], S[1], S[2], destination, lvis, lpos, lvel, lhead, ranges, beam_angles, active, config,
              params)  # fmt: skip
    results = []
    for decide in ("split", "whole"):
        mem = memory.copy()
        outs = (np.zeros_like(out_v), np.zeros_like(out_m), np.zeros_like(out_f))
        if decide == "split":
            coaware_kernel_parallel(numba.get_num_threads(), *inputs, mem, *outs)
        else:
            coaware_kernel(*inputs, mem, *outs)
        results.append((mem, *outs))
    assert np.abs(results[1][1]).sum() > 0
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def test_contact_checks_do_not_depend_on_the_split(fleet_state):
    """Contacts are measured drone by drone on the threads and raised after, in drone order:
    the same clearances, contact memory and events as on one thread."""
    S, O, G, K = fleet_state[8], fleet_state[9], fleet_state[10], fleet_state[14]
    pos = S[0].copy()
    # contacts in both halves of the fleet (so in both threads' chunks): drone on drone and in an obstacle
    pos[1] = pos[0] + (0.2, 0.0)
    pos[N - 1] = pos[N - 2] + (0.1, 0.1)
    pos[N // 2] = O[5][0, :2]
    present = S[4] != LOST
    active = S[4] == ACTIVE
    D = (*G[:5], G[5].copy(), G[6].copy())
    bin_points(pos, present, *D, np.empty(pos.shape[0], np.int64), np.empty(G[3] * G[4], np.int64))
    results = []
    for split in (Parallel(numba.get_num_threads()), Serial()):
        k = [a.copy() for a in K]
        e = [np.zeros(64, np.int64), np.zeros(64, np.int64), np.zeros(64, np.int64), np.zeros(64, np.int64),
             np.zeros(64), np.zeros(1, np.int64)]  # fmt: skip
        summary = contacts(split, 301, pos, present, active, 0.5, O, D, k[0], k[1], k[2], k[3], tuple(e),
                           np.empty(SLOTS, np.int64), k[4], k[5])  # fmt: skip
        results.append((summary, k, e))
    (split_summary, split_k, split_e), (whole_summary, whole_k, whole_e) = results
    assert whole_summary[2] >= 1 and whole_summary[3] >= 2  # an obstacle contact and two drone contacts
    assert split_summary == whole_summary
    # K[4] (`visited`) is one thread's scratch: the parallel checks use their own
    for a, b in zip(split_k[:4] + split_k[5:] + split_e, whole_k[:4] + whole_k[5:] + whole_e, strict=True):
        assert np.array_equal(a, b)
