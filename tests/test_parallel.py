"""Splitting the drones into chunks, one per thread, changes nothing: the parallel kernels
give, bit for bit, what a single chunk gives (on a fleet large enough to be split)."""

from __future__ import annotations

import copy

import numba
import numpy as np
import pytest

import swarmnav
from swarmnav.codes import ACTIVE, LOST
from swarmnav.controllers.registry import controller_names, make_controller, runs_in_compiled_loop
from swarmnav.core import engine
from swarmnav.core.collisions import SLOTS, contacts
from swarmnav.core.drones import move
from swarmnav.core.events import new_event_buffer
from swarmnav.core.geometry import bin_points
from swarmnav.core.jit import drone_split
from swarmnav.core.records import Commands, Parallel, Scene, Serial, copy_memory
from swarmnav.core.stepping import observations_of
from swarmnav.sensors.range import new_sensed, new_sensor_scratch, sense_all

N = 400

pytestmark = pytest.mark.skipif(numba.get_num_threads() < 2, reason="one thread: the drones are never split")


@pytest.fixture(scope="module")
def fleet_state():
    """advance()'s records at the start of its second chunk of steps (the queues forming)."""
    captured = []
    real = engine.advance

    def spy(split, first, last, system, state, control, output, scratch):
        if first > 0 and not captured:
            captured.append(copy.deepcopy((system, state, control)))
        return real(split, first, last, system, state, control, output, scratch)

    scn = swarmnav.load_scenario("fleet", [f"swarm.count={N}", "obstacle_field.count=300", "duration=20"])
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(engine, "advance", spy)
        swarmnav.simulate(scn, seed=3)
    assert captured, "the run ended within one chunk of steps"
    return captured[0]


def scene_of(system, state, position=None):
    """The scene of the captured step: the drones binned in a grid of their own."""
    swarm = state.swarm
    pos = swarm.position if position is None else position
    present = swarm.status != LOST
    grid = state.drone_grid._replace(start=state.drone_grid.start.copy(), items=state.drone_grid.items.copy())
    bin_points(pos, present, grid, np.empty(pos.shape[0], np.int64), np.empty(grid.nx * grid.ny, np.int64))
    return Scene(system.obstacles, grid, pos, present)


def test_the_fleet_is_split(fleet_state):
    assert isinstance(drone_split(N), Parallel)
    assert drone_split(N).chunks == min(N, numba.get_num_threads())
    assert isinstance(drone_split(5), Serial)


def test_sensing_does_not_depend_on_the_split(fleet_state):
    system, state, _ = fleet_state
    swarm = state.swarm
    scene = scene_of(system, state)
    active = swarm.status == ACTIVE
    sensor = system.params.sensor._replace(dropout=0.1)
    outputs = []
    for split, scratch in ((Parallel(numba.get_num_threads()), None),
                           (Serial(), new_sensor_scratch(sensor.beam_angles, system.obstacles.count))):  # fmt: skip
        sensed = new_sensed(N, sensor.beam_angles.shape[0])
        sense_all(split, scratch, 7, scene, swarm, active, sensor, sensed)
        outputs.append(sensed)
    assert np.isfinite(outputs[1].ranges).any() and outputs[1].leader_visible.any()
    for a, b in zip(*outputs, strict=True):
        assert np.array_equal(a, b)


def test_sensing_scratch_can_be_kept_from_step_to_step(fleet_state):
    """The engine makes the sensing scratch once per run: what a step left in it must not
    change the next step's returns (an obstacle marked as cast against, above all)."""
    system, state, _ = fleet_state
    swarm = state.swarm
    scene = scene_of(system, state)
    active = swarm.status == ACTIVE
    sensor = system.params.sensor
    kept = new_sensor_scratch(sensor.beam_angles, system.obstacles.count)
    outputs = []
    for step, scratch in ((7, kept), (8, kept), (8, new_sensor_scratch(sensor.beam_angles, system.obstacles.count))):
        sensed = new_sensed(N, sensor.beam_angles.shape[0])
        sense_all(Serial(), scratch, step, scene, swarm, active, sensor, sensed)
        outputs.append(sensed)
    assert np.isfinite(outputs[1].ranges).any()
    for a, b in zip(outputs[1], outputs[2], strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("name", [n for n in controller_names() if runs_in_compiled_loop(make_controller(n))])
def test_decisions_do_not_depend_on_the_split(fleet_state, name):
    system, state, _ = fleet_state
    obs = observations_of(int(round(15.0 / system.params.dt)), system, state, state.swarm.status == ACTIVE)
    controller = make_controller(name)
    assert type(controller).parallel_kernel is not None, f"{name} decides on one thread"
    controller.reset(N, obs.config)
    results = []
    for decide in ("split", "whole"):
        memory = copy_memory(controller.memory)
        out = Commands.empty(N)
        if decide == "split":
            type(controller).parallel_kernel(numba.get_num_threads(), obs, controller.kernel_params, memory, out)
        else:
            type(controller).kernel(obs, controller.kernel_params, memory, out)
        results.append(((memory,) if isinstance(memory, np.ndarray) else tuple(memory)) + tuple(out))
    assert np.abs(results[1][-3]).sum() > 0
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


def test_motion_does_not_depend_on_the_split(fleet_state):
    system, state, control = fleet_state
    active = state.swarm.status == ACTIVE
    command = np.random.default_rng(0).normal(0.0, 6.0, (N, 2))
    results = []
    for split in (Parallel(numba.get_num_threads()), Serial()):
        swarm = copy_memory(state.swarm)
        move(split, system.params.dt, command, active, swarm, system.params.drone, np.array([1.5, -0.5, 0.0, 0.0]))
        results.append(swarm)
    assert not np.array_equal(results[1].position, state.swarm.position)
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b)


def test_contact_checks_do_not_depend_on_the_split(fleet_state):
    """Contacts are measured drone by drone on the threads and raised after, in drone order:
    the same clearances, contact memory and events as on one thread."""
    system, state, _ = fleet_state
    pos = state.swarm.position.copy()
    # contacts in both halves of the fleet (so in both threads' chunks): drone on drone and in an obstacle
    pos[1] = pos[0] + (0.2, 0.0)
    pos[N - 1] = pos[N - 2] + (0.1, 0.1)
    pos[N // 2] = system.obstacles.bound[0, :2]
    scene = scene_of(system, state, pos)
    active = state.swarm.status == ACTIVE
    results = []
    for split in (Parallel(numba.get_num_threads()), Serial()):
        memory = copy_memory(state.contacts)
        events = new_event_buffer(64)
        summary = contacts(split, 301, scene, active, system.params.drone.width, memory, events,
                           np.empty(SLOTS, np.int64))  # fmt: skip
        results.append((summary, memory, events))
    (split_summary, split_memory, split_events), (whole_summary, whole_memory, whole_events) = results
    assert whole_summary[2] >= 1 and whole_summary[3] >= 2  # an obstacle contact and two drone contacts
    assert split_summary == whole_summary
    # `visited` is one thread's scratch: the parallel checks use their own
    for name in split_memory._fields:
        if name != "visited":
            assert np.array_equal(getattr(split_memory, name), getattr(whole_memory, name)), name
    for a, b in zip(split_events, whole_events, strict=True):
        assert np.array_equal(a, b)
