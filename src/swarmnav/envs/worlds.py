"""One world of a learning environment: a run's records (:mod:`swarmnav.core.records`), built as
:class:`~swarmnav.core.engine.Simulation` builds them, and what the environment keeps of it between
steps (:class:`Track`). Many of them, of one scenario, share one numba type, so that a typed list
of them steps in one compiled call (swarmnav.envs.stepping)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.typed import List

from swarmnav.controllers.base import CompiledController
from swarmnav.core.engine import EVENTS_PER_DRONE_STEP, build_system, new_state
from swarmnav.core.events import new_event_buffer
from swarmnav.core.recording import Recorder
from swarmnav.core.records import Commands, Control, Output, Scratch, State, System
from swarmnav.core.stepping import new_scratch
from swarmnav.core.world import build_world
from swarmnav.scenarios.model import Scenario

# a world records its trajectory at step 0 only: an environment's episodes are not runs
NEVER = 1 << 60


class Track(NamedTuple):
    """What the environment keeps of a world between steps."""

    step: np.ndarray  # (1,) int64: steps taken in this episode
    last_position: np.ndarray  # (N, 2) float64, m: where each drone was before the step
    last_energy: np.ndarray  # (N,) float64, J: what it had spent before the step
    finished: np.ndarray  # (N,) bool: it has arrived, crashed, landed, stuck or been lost
    error: np.ndarray  # (1,) int64: the first drone whose built-in command could not be flown, -1 for none


class EnvWorld(NamedTuple):
    """A world's records: the run's static and dynamic halves, the built-in controller's, the
    step's outputs and scratch, and the environment's :class:`Track`."""

    system: System
    state: State
    control: Control
    output: Output
    scratch: Scratch
    track: Track


def event_room(n: int) -> int:
    """Events a world's buffer holds: one step's, since every step empties it (a run's holds 65,536
    and more, 2.6 MB a world: 2.6 GB for 1,000 worlds)."""
    return 2 * EVENTS_PER_DRONE_STEP * n + 64


def build_env_world(scn: Scenario, seed: int, controller: CompiledController, neighbours: int) -> EnvWorld:
    """World ``seed`` of ``scn``, its built-in drones flown by ``controller`` (reset here, for this
    world); its drones hear ``neighbours`` neighbours, or as many as the controller asks for, so
    that it flies as it flies in a run."""
    world = build_world(scn, seed)
    n = world.spawn.shape[0]
    system = build_system(scn, world, seed, NEVER, max(neighbours, controller.wanted_neighbours))
    system = system._replace(params=system.params._replace(measure=False))
    state = new_state(world, system)
    controller.reset(n, system.config)
    control = Control(controller.kernel_params, controller.memory, Commands.empty(n))
    recorder = Recorder(n, 2, (), scn.sensors.obstacle.beams)
    output = Output(new_event_buffer(event_room(n)), recorder.buffers())
    track = Track(np.zeros(1, np.int64), state.swarm.position.copy(), state.swarm.energy.copy(),
                  np.zeros(n, np.bool_), np.full(1, -1, np.int64))  # fmt: skip
    return packed(EnvWorld(system, state, control, output, new_scratch(system, state, control), track))


# arrays up to this size move into a world's one buffer; larger ones (the shape metric's 32 kB
# matrices, which an environment's world never touches) stay where they are
PACKED_UP_TO = 4096
ALIGN = 64  # a cache line


def packed(world: EnvWorld) -> EnvWorld:
    """``world`` with its small arrays moved, in order, into one buffer of its own: a step reads
    them as one stretch of memory instead of a hundred allocations scattered among a thousand
    worlds'. An array two records share stays shared; arrays that overlap stay as they are."""
    leaves: list[np.ndarray] = []

    def collect(x) -> None:
        if isinstance(x, np.ndarray):
            leaves.append(x)
        elif isinstance(x, tuple):
            for v in x:
                collect(v)

    collect(world)
    unique = list({id(a): a for a in leaves}.values())
    small = [a for a in unique if 0 < a.nbytes <= PACKED_UP_TO and a.flags.c_contiguous]
    overlapping = {id(a) for a in small for b in small if a is not b and np.may_share_memory(a, b)}
    small = [a for a in small if id(a) not in overlapping]
    offsets, size = {}, 0
    for a in small:
        offsets[id(a)] = size
        size += -(-a.nbytes // ALIGN) * ALIGN
    buffer = np.empty(size + ALIGN, np.uint8)
    start = -buffer.ctypes.data % ALIGN
    moved = {}
    for a in small:
        at = start + offsets[id(a)]
        view = buffer[at : at + a.nbytes].view(a.dtype).reshape(a.shape)
        view[...] = a
        moved[id(a)] = view

    def rebuild(x):
        if isinstance(x, np.ndarray):
            return moved.get(id(x), x)
        if isinstance(x, tuple) and hasattr(x, "_fields"):
            return type(x)(*(rebuild(v) for v in x))
        if isinstance(x, tuple):
            return tuple(rebuild(v) for v in x)
        return x

    return rebuild(world)


# The list of worlds is made, grown and read in compiled code that numba caches: its methods called
# from Python compile anew in every process for a world's type, 27 s before a first reset.
@njit(cache=True)
def world_list(first):
    """A typed list of worlds, holding ``first``."""
    items = List()
    items.append(first)
    return items


@njit(cache=True)
def append_world(items, world):
    items.append(world)


@njit(cache=True)
def put_world(items, b, world):
    items[b] = world


@njit(cache=True)
def world_at(items, b):
    return items[b]
