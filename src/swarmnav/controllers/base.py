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

import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict

from swarmnav.codes import (
    AVOIDANCE,
    COLLISION_AWARE,
    CRUISE,
    FORMATION,
    HOLD_MODE,
    LOST_MODE,
    MODES,
    SELF_LEAD,
    STUCK_MODE,
)
from swarmnav.core.records import Commands, DroneConfig, DroneObservation, Observations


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
    # the obstacle sensors (sensors.obstacle.model) whose readings it understands: the beams'
    # ``ranges``, or the exact model's ``edges`` and ``discs``
    obstacle_models: ClassVar[tuple[str, ...]] = ("beams",)

    def __init__(self, **params: Any) -> None:
        self.params = self.Params(**params)

    def reset(self, n_drones: int, config: DroneConfig) -> None:  # noqa: B027
        """Prepare for a run of ``n_drones`` drones; called once before the first step."""

    @property
    def wanted_neighbours(self) -> int:
        """How many neighbours this controller asks to hear on the neighbour channel
        (swarmnav.sensors.neighbours) when the scenario's ``sensors.neighbour.max_neighbours`` is unset."""
        return 0

    @abstractmethod
    def act(self, obs: Observations) -> Commands:
        """Commands for every active drone (:class:`~swarmnav.core.records.Commands`)."""


class CompiledController(Controller):
    """A controller whose decisions are a numba kernel ``kernel(obs, params, memory, out)``:
    ``obs`` the :class:`~swarmnav.core.records.Observations`, ``params`` the controller's parameters
    as a named tuple of floats with the fields of ``Params`` (booleans as 0.0 or 1.0), ``memory``
    its per-drone memory (:meth:`new_memory`) and ``out`` the :class:`~swarmnav.core.records.Commands`
    to write. It must write row ``i`` of ``out`` from row ``i`` of ``obs`` and drone ``i``'s
    memory only.

    Subclasses set ``kernel`` and either ``memory_width`` (floats of per-drone memory, an
    ``(N, memory_width)`` array) or their own :meth:`new_memory` (a record of ``(N, ...)``
    arrays). They may set ``range_kernel(first, last, obs, params, memory, out)`` instead, the
    decisions of drones ``first`` .. ``last - 1``: their ``kernel`` is then
    :func:`~swarmnav.controllers.shared.threads.decide_all` (unless they set one) and their
    ``parallel_kernel`` :func:`~swarmnav.controllers.shared.threads.decide_parallel`, the same
    decisions with the drones split into chunks on numba's threads, bit for bit; the engine uses
    it for swarms that :func:`~swarmnav.core.jit.drone_split` splits. And they may
    set ``new_scratch(beam_angles)`` with ``scratch_kernel(scratch, obs, params, memory, out)``:
    the kernel working in scratch arrays the engine makes once per run instead of once per call.
    """

    kernel: ClassVar[Any]
    range_kernel: ClassVar[Any] = None
    parallel_kernel: ClassVar[Any] = None
    new_scratch: ClassVar[Any] = None
    scratch_kernel: ClassVar[Any] = None
    ParamsTuple: ClassVar[Any]
    memory_width: ClassVar[int] = 1

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.range_kernel is not None:
            from swarmnav.controllers.shared.threads import decide_all, decide_parallel

            if getattr(cls, "kernel", None) is None:
                cls.kernel = decide_all
            if cls.parallel_kernel is None:
                cls.parallel_kernel = decide_parallel
        fields = [(name, float) for name in cls.Params.model_fields]
        inherited = getattr(cls, "ParamsTuple", None)
        if inherited is not None and list(inherited._fields) == [name for name, _ in fields]:
            return  # the same fields as the parent's (other defaults): the parent's compiled code serves
        name = f"{cls.Params.__name__}Tuple"
        tuple_type = NamedTuple(name, fields)  # type: ignore[misc]
        # numba's on-disk cache pickles the type by reference: give it an importable home
        tuple_type.__module__ = cls.__module__
        setattr(sys.modules[cls.__module__], name, tuple_type)
        # the compiled loop picks the kernel by the type of the parameters it is handed
        tuple_type.controller = cls
        cls.ParamsTuple = tuple_type

    def new_memory(self, n_drones: int) -> Any:
        """Every drone's memory before the first step (default: ``memory_width`` zeros each)."""
        return np.zeros((n_drones, self.memory_width))

    def reset(self, n_drones: int, config: DroneConfig) -> None:
        self.memory = self.new_memory(n_drones)
        self.kernel_params = self.ParamsTuple(**{k: float(v) for k, v in self.params.model_dump().items()})

    def act(self, obs: Observations) -> Commands:
        out = Commands.empty(obs.position.shape[0])
        type(self).kernel(obs, self.kernel_params, self.memory, out)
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
            if command.mode not in MODES:
                raise ValueError(f"drone {i + 1}: mode {command.mode!r} is not one of {', '.join(MODES[:5])}")
            out.mode[i] = MODES.index(command.mode)
            out.following[i] = command.following
        return out


__all__ = [
    "AVOIDANCE",
    "COLLISION_AWARE",
    "CRUISE",
    "FORMATION",
    "HOLD_MODE",
    "LOST_MODE",
    "MODES",
    "SELF_LEAD",
    "STUCK_MODE",
    "Command",
    "Commands",
    "CompiledController",
    "Controller",
    "ControllerParams",
    "DroneConfig",
    "DroneObservation",
    "Observations",
    "PerDroneController",
]
