"""The controller interface.

A controller turns observations into commands. The engine hands it :class:`Observations`:
one array per field, one row per drone, and nothing else of the world. Every built-in
controller computes row ``i`` of its commands from row ``i`` of the observations (and its own
per-drone memory) only, so it is decentralized by construction.

Two ways to write one:

- :class:`CompiledController`: a numba kernel over all drones (``kernel``), which the engine
  can also call from inside its compiled stepping loop. The built-ins are of this kind.
- :class:`PerDroneController`: plain Python, ``act_one(observation) -> Command`` for one drone;
  the engine calls it once per drone per step.
"""

from __future__ import annotations

import math
import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict

from swarmnav.scenarios.model import Scenario

MODES: tuple[str, ...] = (
    "cruise",  # a follower within tolerance of its slot: keeps the leader's velocity
    "formation",  # Algorithm 2: steering to the slot behind the leader
    "collision_aware",  # Algorithm 3: obstacle sensed, slot shifted away from it
    "avoidance",  # Algorithm 4: obstacle within the collision radius, formation ignored
    "self_lead",  # leading itself to the destination (drone 1, or the fail-safe)
    "lost",  # set by the engine: the drone is gone
    "stuck",  # set by the engine: the drone stopped and became an obstacle
    "hold",  # set by the engine: the range sensor is down, the drone hovers (DroneSpec.sensor_failsafe)
)
CRUISE, FORMATION, COLLISION_AWARE, AVOIDANCE, SELF_LEAD, LOST_MODE, STUCK_MODE, HOLD_MODE = range(len(MODES))


class DroneConfig(NamedTuple):
    """What every drone knows about itself and its mission (SI units, radians).

    Passed to kernels as a numba named tuple.
    """

    dt: float
    spacing: float
    tolerance: float
    safe_distance: float
    collision_radius: float
    width: float
    cruise_speed: float
    max_speed: float
    max_accel: float
    max_turn_rate: float
    sensor_range: float
    fov: float
    neighbour_range: float
    arrival_radius: float

    @classmethod
    def from_scenario(cls, scn: Scenario) -> DroneConfig:
        d = scn.swarm.drone
        return cls(
            scn.dt,
            scn.formation.spacing,
            scn.formation.tolerance,
            scn.safety.safe_distance,
            scn.safety.collision_radius,
            d.width,
            d.cruise_speed,
            d.max_speed,
            d.max_accel,
            math.radians(d.max_turn_rate),
            scn.sensors.obstacle.range,
            math.radians(scn.sensors.obstacle.fov),
            scn.sensors.neighbour.range,
            scn.arrival_radius,
        )


@dataclass(frozen=True)
class Observations:
    """All drones' observations at one step; row ``i`` belongs to drone ``i + 1``.

    Attributes:
        t: simulated time, s.
        position, velocity: GPS, (N, 2), m and m/s.
        heading: (N,), rad, counter-clockwise from +x.
        destination: (N, 2), the drone's (squad's) destination.
        leader_visible: (N,) bool, whether the followed drone is sensed.
        leader_position, leader_velocity: (N, 2), the followed drone relative to the observer.
        leader_heading: (N,), rad, absolute.
        ranges: (N, B) beam returns in m, ``inf`` for nothing.
        beam_angles: (B,) beam directions relative to the heading, rad.
        active: (N,) bool, drones that need a command this step.
        config: the drones' own constants.
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    destination: np.ndarray
    leader_visible: np.ndarray
    leader_position: np.ndarray
    leader_velocity: np.ndarray
    leader_heading: np.ndarray
    ranges: np.ndarray
    beam_angles: np.ndarray
    active: np.ndarray
    config: DroneConfig

    def drone(self, i: int) -> DroneObservation:
        """Drone ``i``'s own observation (0-based row), as a per-drone controller sees it."""
        return DroneObservation(
            t=self.t,
            position=self.position[i].copy(),
            velocity=self.velocity[i].copy(),
            heading=float(self.heading[i]),
            destination=self.destination[i].copy(),
            leader_visible=bool(self.leader_visible[i]),
            leader_position=self.leader_position[i].copy(),
            leader_velocity=self.leader_velocity[i].copy(),
            leader_heading=float(self.leader_heading[i]),
            ranges=self.ranges[i].copy(),
            beam_angles=self.beam_angles,
            config=self.config,
        )


@dataclass(frozen=True)
class DroneObservation:
    """One drone's observation (see :class:`Observations` for the fields)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    heading: float
    destination: np.ndarray
    leader_visible: bool
    leader_position: np.ndarray
    leader_velocity: np.ndarray
    leader_heading: float
    ranges: np.ndarray
    beam_angles: np.ndarray
    config: DroneConfig


@dataclass
class Commands:
    """All drones' commands: desired velocity (N, 2), mode code (N,) into :data:`MODES`, and
    whether each drone follows its leader (False: it leads itself)."""

    velocity: np.ndarray
    mode: np.ndarray
    following: np.ndarray

    @classmethod
    def empty(cls, n: int) -> Commands:
        return cls(np.zeros((n, 2)), np.zeros(n, np.int64), np.zeros(n, np.bool_))


@dataclass(frozen=True)
class Command:
    """One drone's command: desired velocity (m/s), a mode name from :data:`MODES`, and
    whether it is following its leader."""

    velocity: tuple[float, float]
    mode: str = "cruise"
    following: bool = False


class ControllerParams(BaseModel):
    """Base of a controller's parameters: unknown names and NaN are rejected."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class Controller(ABC):
    """A controller: parameters in the constructor (no work done there), state in ``reset``.

    Subclasses set ``name`` and ``Params`` (a :class:`ControllerParams` model).
    """

    name: ClassVar[str]
    Params: ClassVar[type[ControllerParams]] = ControllerParams

    def __init__(self, **params: Any) -> None:
        self.params = self.Params(**params)

    def reset(self, n_drones: int, config: DroneConfig) -> None:  # noqa: B027
        """Prepare for a run of ``n_drones`` drones; called once before the first step."""

    @abstractmethod
    def act(self, obs: Observations) -> Commands:
        """Commands for every active drone."""


class CompiledController(Controller):
    """A controller whose decisions are a numba kernel:
    ``kernel(t, position, velocity, heading, destination, leader_visible, leader_position,
    leader_velocity, leader_heading, ranges, beam_angles, active, config, params, memory,
    out_velocity, out_mode, out_following)``, which must write row ``i`` of the outputs from row
    ``i`` of the inputs and ``memory[i]`` only.

    Subclasses set ``kernel`` and ``memory_width`` (floats of per-drone memory); the kernel
    receives the parameters as a named tuple with the fields of ``Params``, by name. They may
    set ``parallel_kernel(chunks, *kernel's arguments)`` too: the same decisions with the drones
    split into ``chunks`` chunks on numba's threads, bit for bit; the engine uses it for swarms
    that :func:`~swarmnav.geometry.drone_split` splits. And they may set
    ``new_scratch(beam_angles)`` with ``scratch_kernel(scratch, *kernel's arguments)``: the kernel
    working in scratch arrays the engine makes once per run instead of once per call.
    """

    kernel: ClassVar[Any]
    parallel_kernel: ClassVar[Any] = None
    new_scratch: ClassVar[Any] = None
    scratch_kernel: ClassVar[Any] = None
    ParamsTuple: ClassVar[Any]
    memory_width: ClassVar[int] = 1

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        fields = [(name, float) for name in cls.Params.model_fields]
        name = f"{cls.Params.__name__}Tuple"
        tuple_type = NamedTuple(name, fields)  # type: ignore[misc]
        # numba's on-disk cache pickles the type by reference: give it an importable home
        tuple_type.__module__ = cls.__module__
        setattr(sys.modules[cls.__module__], name, tuple_type)
        cls.ParamsTuple = tuple_type

    def reset(self, n_drones: int, config: DroneConfig) -> None:
        self.memory = np.zeros((n_drones, self.memory_width))
        self.kernel_params = self.ParamsTuple(**{k: float(v) for k, v in self.params.model_dump().items()})

    def act(self, obs: Observations) -> Commands:
        out = Commands.empty(obs.position.shape[0])
        type(self).kernel(
            obs.t,
            obs.position,
            obs.velocity,
            obs.heading,
            obs.destination,
            obs.leader_visible,
            obs.leader_position,
            obs.leader_velocity,
            obs.leader_heading,
            obs.ranges,
            obs.beam_angles,
            obs.active,
            obs.config,
            self.kernel_params,
            self.memory,
            out.velocity,
            out.mode,
            out.following,
        )
        return out


class PerDroneController(Controller):
    """Write ``act_one`` in plain Python; it sees one drone's observation at a time."""

    @abstractmethod
    def act_one(self, observation: DroneObservation) -> Command:
        """The command of one drone from its own observation."""

    def act(self, obs: Observations) -> Commands:
        out = Commands.empty(obs.position.shape[0])
        for i in np.flatnonzero(obs.active):
            command = self.act_one(obs.drone(int(i)))
            out.velocity[i] = command.velocity
            out.mode[i] = MODES.index(command.mode)
            out.following[i] = command.following
        return out
