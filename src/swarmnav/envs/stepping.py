"""The batched step: B worlds of one scenario, each a typed list item (worlds.EnvWorld), stepped in
one compiled call, on numba's threads by chunks of worlds. A world's step is the engine's own
phases (swarmnav.core.stepping) around the policy's commands, then its rewards and next observations.

Within a step a world runs: the built-in controller's decision for the drones that do not learn,
the actions as the learners' commands, ``finish_step`` (dynamics, contacts, arrivals, metrics), the
rewards (rewards.score), and, unless its episode ended, ``begin_step`` of the next step (faults,
sensing) and every drone's observation row (layout.write_row)."""

from __future__ import annotations

from numba import njit, prange

from swarmnav.codes import ACTIVE, COLLISION_AWARE, CRUISE, FORMATION, SELF_LEAD
from swarmnav.controllers.cbf import filter_commands
from swarmnav.core.geometry import norm
from swarmnav.core.jit import borrowed_item, borrowing, compiled_only
from swarmnav.core.records import Parallel, Serial
from swarmnav.core.stepping import bad_command, begin_step, decide, finish_step, observe
from swarmnav.envs.layout import write_row
from swarmnav.envs.rewards import score, share_contacts, weighted

# the modes a policy may name (codes.MODES' first five: the others the engine sets)
POLICY_MODES = 5
# Worlds stay on one thread below this many: waking numba's threads costs more than a few worlds' steps.
PARALLEL_WORLDS_FROM = 8


def world_split(worlds: int) -> Serial | Parallel:
    """How the loop over ``worlds`` worlds runs (the per-drone loops inside a world then run on one thread)."""
    import numba

    threads = numba.get_num_threads()
    if worlds < PARALLEL_WORLDS_FROM or threads < 2:
        return Serial()
    return Parallel(min(worlds, threads))


# Nine parameters: a compiled kernel takes the arrays it reads and writes, not an object holding them.
@borrowing
def take_actions(swarm, active, finished, learner, velocity, modes, use_modes, max_speed, commands):
    """The learners' commands from their actions: the velocity, within the drone's ``max_speed``;
    the mode named, or formation for a drone that has a leader and self-lead for one that has not.
    A drone follows its leader when it has one and its mode is one of following (cruise,
    formation, collision-aware). A learner that has finished hovers."""
    for i in range(swarm.status.shape[0]):
        if not learner[i] or not active[i]:
            continue
        has_leader = swarm.followed[i] >= 0
        if finished[i]:
            commands.velocity[i, 0] = 0.0
            commands.velocity[i, 1] = 0.0
        else:
            vx, vy = float(velocity[i, 0]), float(velocity[i, 1])
            speed = norm(vx, vy)
            cut = max_speed / speed if speed > max_speed else 1.0  # a command beyond the limit keeps its direction
            commands.velocity[i, 0] = vx * cut
            commands.velocity[i, 1] = vy * cut
        mode = modes[i] if use_modes else (FORMATION if has_leader else SELF_LEAD)
        commands.mode[i] = mode
        commands.following[i] = has_leader and (mode == CRUISE or mode == FORMATION or mode == COLLISION_AWARE)


@borrowing
def observe_all(system, state, k_max, obs):
    for i in range(obs.shape[0]):
        write_row(system, state, i, k_max, obs[i])


@borrowing
def remember(swarm, track):
    """Where each drone is and what it has spent, before the step."""
    for i in range(swarm.status.shape[0]):
        track.last_position[i, 0] = swarm.position[i, 0]
        track.last_position[i, 1] = swarm.position[i, 1]
        track.last_energy[i] = swarm.energy[i]


@borrowing
def copy_velocity(commands, commanded):
    for i in range(commanded.shape[0]):
        commanded[i, 0] = commands.velocity[i, 0]
        commanded[i, 1] = commands.velocity[i, 1]


# Eleven parameters: the world's records, the step and the rows it writes (reward, terms, dones).
@borrowing
def settle(system, state, track, step, learner, steps, weights, reward, terms, terminated, truncated):
    """Every drone's reward and terms for the step just taken (the ``step``-th), and whether it has
    finished; returns whether the episode has ended: every learner finished (every drone, with
    none), or ``steps`` taken."""
    swarm = state.swarm
    learners_left, drones_left, learners = 0, 0, 0
    out_of_time = step >= steps
    for i in range(swarm.status.shape[0]):
        score(system, state, track, i, step, terms[i])
    share_contacts(state.contacts.new_contacts, terms)
    for i in range(swarm.status.shape[0]):
        reward[i] = weighted(weights, terms[i])
        track.finished[i] = swarm.status[i] != ACTIVE or swarm.arrived[i]
        terminated[i] = track.finished[i]
        truncated[i] = out_of_time and not terminated[i]
        if learner[i]:
            learners += 1
        if not track.finished[i]:
            drones_left += 1
            if learner[i]:
                learners_left += 1
    return out_of_time or (learners_left == 0 if learners > 0 else drones_left == 0)


# Fourteen parameters: a world, its rows of the batch's inputs and of the outputs the step writes.
# step_world itself holds no loop: compiled with a loop of its own before the inlined decision, the
# loop's stores were lost (numba 0.68; tests/test_envs.py checks the progress a step is paid)
@borrowing
def step_world(drones, world, velocity, modes, learner, settings, weights, obs, reward, terms, terminated, truncated,
               commanded, advised):
    """One step of ``world`` (``settings``, int64: use_modes, any_builtin, steps, k_max); returns
    whether its episode ended (every learner finished, or truncation). Rows are the world's (N, ...)."""
    use_modes, any_builtin, steps, k_max = settings[0] != 0, settings[1] != 0, settings[2], settings[3]
    system, state, control, output, scratch, track = world
    step = track.step[0]
    active = scratch.step.active  # begin_step's, of this step
    remember(state.swarm, track)
    if any_builtin:
        decide(drones, scratch.decision, observe(step, system, state, active), control)
        copy_velocity(control.commands, advised)  # what it would have every drone fly, learners too
    take_actions(state.swarm, active, track.finished, learner, velocity, modes, use_modes, system.config.max_speed,
                 control.commands)  # fmt: skip
    if system.params.safety_filter:
        filter_commands(observe(step, system, state, active), system.params.barrier, control.commands)
    bad = bad_command(control.commands, active)
    if bad >= 0:
        track.error[0] = bad
        return True
    copy_velocity(control.commands, commanded)
    finish_step(drones, step, system, state, control.commands, output, scratch.step)
    output.events.count[0] = 0  # an episode keeps no events: the buffer holds one step's
    step += 1
    track.step[0] = step
    done = settle(system, state, track, step, learner, steps, weights, reward, terms, terminated, truncated)
    if not done:
        begin_step(drones, scratch.sensor, step, system, state, output.events, scratch.step)
        output.events.count[0] = 0
        observe_all(system, state, k_max, obs)
    return done


# Seventeen parameters: the batch's arrays in and out, each (B, ...), handed on to step_world.
@compiled_only
def step_range(first, last, drones, worlds, velocity, modes, learner, settings, weights, obs, reward, terms,
               terminated, truncated, commanded, advised, done):  # fmt: skip
    """Worlds ``first`` .. ``last - 1``, each borrowed from the typed list and stepped."""
    for b in range(first, last):
        done[b] = step_world(drones, borrowed_item(worlds, b), velocity[b], modes[b], learner, settings, weights,
                             obs[b], reward[b], terms[b], terminated[b], truncated[b], commanded[b],
                             advised[b])  # fmt: skip


# Seventeen parameters: those of step_range.
@njit(cache=True)
def step_chunk(first, last, drones, worlds, velocity, modes, learner, settings, weights, obs, reward, terms,
               terminated, truncated, commanded, advised, done):  # fmt: skip
    """:func:`step_range`, from Python or a parallel loop (a typed list is unboxed with reference counting)."""
    step_range(first, last, drones, worlds, velocity, modes, learner, settings, weights, obs, reward, terms,
               terminated, truncated, commanded, advised, done)  # fmt: skip


# Sixteen parameters: those of step_range, the chunks for its range.
# The loop's body only calls a function: numba 0.68 loses what a parallel loop's body writes through
# a record (core/jit.py), and the worlds are records.
@njit(cache=True, parallel=True)
def step_parallel(chunks, n, worlds, velocity, modes, learner, settings, weights, obs, reward, terms, terminated,
                  truncated, commanded, advised, done):  # fmt: skip
    for c in prange(chunks):
        step_chunk(c * n // chunks, (c + 1) * n // chunks, Serial(), worlds, velocity, modes, learner, settings,
                   weights, obs, reward, terms, terminated, truncated, commanded, advised, done)  # fmt: skip


# Seventeen parameters: those of step_range, with how the worlds are split.
def step_worlds(split, drones, worlds, velocity, modes, learner, settings, weights, obs, reward, terms, terminated,
                truncated, commanded, advised, done) -> None:  # fmt: skip
    """Every world one step, its per-world loop split as ``split`` says (per-drone loops as ``drones``
    says when the worlds run on one thread). Plain arrays and records only: numba types a tuple
    argument in Python, some microseconds a call."""
    if isinstance(split, Parallel):
        step_parallel(split.chunks, done.shape[0], worlds, velocity, modes, learner, settings, weights, obs, reward,
                      terms, terminated, truncated, commanded, advised, done)  # fmt: skip
    else:
        step_chunk(0, done.shape[0], drones, worlds, velocity, modes, learner, settings, weights, obs, reward, terms,
                   terminated, truncated, commanded, advised, done)  # fmt: skip


@borrowing
def begin_world(drones, world, k_max, obs):
    """A fresh world's first observations: ``begin_step`` of step 0, and every drone's row."""
    system, state, _, output, scratch, _ = world
    begin_step(drones, scratch.sensor, 0, system, state, output.events, scratch.step)
    output.events.count[0] = 0
    observe_all(system, state, k_max, obs)


@njit(cache=True)
def begin_worlds(drones, worlds, which, k_max, obs):
    """:func:`begin_world` for the worlds ``which`` (their rows of ``obs``)."""
    for q in range(which.shape[0]):
        b = which[q]
        begin_world(drones, worlds[b], k_max, obs[b])


__all__ = ["POLICY_MODES", "world_split", "step_worlds", "begin_worlds"]
