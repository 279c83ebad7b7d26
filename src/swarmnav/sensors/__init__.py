"""What a drone senses. A sensor is a module here, holding its parameters and records, how they are
made from a scenario, and its kernel: the range beams and the leader link (:mod:`.range`) and the
neighbour channel (:mod:`.neighbours`). :func:`sense` composes them in the order a step runs them;
a new sensor adds its module, its block of the scenario model (``sensors:``) and a line there."""

from __future__ import annotations

from swarmnav.core.jit import borrowing_inline
from swarmnav.sensors.neighbours import sense_neighbours
from swarmnav.sensors.range import sense_all


# nine parameters: the step's split, scratch and scene, the swarm and its masks, and the run's records
@borrowing_inline
def sense(split, sense_scratch, step, scene, swarm, present, active, system, state):
    """Every sensor's readings of this step into ``state.sensed`` (the beams see the ``active``
    drones, the channel carries the messages of the ``present`` ones)."""
    sense_all(split, sense_scratch, step, scene, swarm, active, system.params.sensor, state.sensed)
    sense_neighbours(split, step, swarm, present, system.params.neighbour, system.params.sensor.seed,
                     state.drone_grid, state.channel, state.sensed)  # fmt: skip
