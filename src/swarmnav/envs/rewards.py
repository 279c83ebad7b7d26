"""A drone's reward for one step: the weighted sum of documented terms (docs/envs.md, Rewards),
computed for every drone, learning or not, so that the paper's method can be scored by the same
measure a policy is trained on."""

from __future__ import annotations

from swarmnav.codes import ACTIVE
from swarmnav.controllers.shared.slots import slot_of
from swarmnav.core.geometry import norm
from swarmnav.core.jit import borrowing

TERMS: tuple[str, ...] = ("progress", "formation", "clearance", "contact", "energy", "arrival")
PROGRESS, FORMATION, CLEARANCE, CONTACT, ENERGY, ARRIVAL = range(len(TERMS))


@borrowing
def target_of(swarm, slot_offset, destination, i):
    """Where drone ``i`` is bound: its slot from the drone it follows (where that drone truly is),
    or its destination when it leads itself."""
    j = swarm.followed[i]
    if swarm.following[i] and j >= 0:
        return slot_of(swarm.position[j, 0], swarm.position[j, 1], swarm.heading[j], slot_offset[i])
    return destination[i, 0], destination[i, 1]


@borrowing
def score(system, state, track, i, step, terms):
    """Drone ``i``'s terms for the step just taken (the ``step``-th) into ``terms``, its contacts
    with obstacles and with drones of larger ids only (:func:`share_contacts` adds the others)."""
    swarm, contacts = state.swarm, state.contacts
    config = system.config
    tx, ty = target_of(swarm, state.formation.slot_offset, system.fleet.destination, i)
    x, y = swarm.position[i, 0], swarm.position[i, 1]
    before = norm(track.last_position[i, 0] - tx, track.last_position[i, 1] - ty)
    after = norm(x - tx, y - ty)
    # the move's gain toward where the target is now: a target that jumps (a new leader) pays nothing
    terms[PROGRESS] = before - after
    following = swarm.following[i] and swarm.followed[i] >= 0
    terms[FORMATION] = -after * config.dt if following else 0.0
    margin = min(contacts.clearance[i], contacts.separation[i])
    inside = 0.0
    if swarm.status[i] == ACTIVE and margin < config.safe_distance:
        inside = min(1.0, (config.safe_distance - margin) / config.safe_distance)
    terms[CLEARANCE] = -inside * config.dt
    begun = 0
    for s in range(contacts.new_contacts.shape[1]):
        if contacts.new_contacts[i, s] >= 0:
            begun += 1
    terms[CONTACT] = -float(begun)
    terms[ENERGY] = -(swarm.energy[i] - track.last_energy[i]) / 1000.0
    terms[ARRIVAL] = 1.0 if swarm.arrived[i] and swarm.arrival_step[i] == step else 0.0


@borrowing
def share_contacts(new_contacts, terms):
    """A contact between two drones costs both: the collision check notes it on the drone of the
    smaller id only (its last ``SLOTS`` columns)."""
    slots = new_contacts.shape[1] // 2
    for i in range(new_contacts.shape[0]):
        for s in range(slots, 2 * slots):
            j = new_contacts[i, s]
            if j >= 0:
                terms[j, CONTACT] -= 1.0


@borrowing
def weighted(weights, terms):
    """The reward: the terms' sum weighted by ``weights`` (one per term, in the order of :data:`TERMS`)."""
    total = 0.0
    for t in range(weights.shape[0]):
        total += weights[t] * terms[t]
    return total
