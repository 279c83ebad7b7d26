"""Controllers: the interface (:mod:`~swarmnav.controllers.base`) and the registry
(:mod:`~swarmnav.controllers.registry`), which turns any controller name into its class."""

from __future__ import annotations

from swarmnav.controllers.base import (
    MODES,
    Command,
    CompiledController,
    Controller,
    ControllerParams,
    DroneObservation,
    Observations,
    PerDroneController,
)
from swarmnav.controllers.registry import (
    BUILTINS,
    ENTRY_POINT_GROUP,
    UnknownController,
    controller_class,
    controller_names,
    controller_problems,
    leaderboard_names,
    make_controller,
    name_of,
    paper_names,
    portable_name,
    register,
)

__all__ = [
    "BUILTINS",
    "ENTRY_POINT_GROUP",
    "MODES",
    "Command",
    "CompiledController",
    "Controller",
    "ControllerParams",
    "DroneObservation",
    "Observations",
    "PerDroneController",
    "UnknownController",
    "controller_class",
    "controller_names",
    "controller_problems",
    "leaderboard_names",
    "make_controller",
    "name_of",
    "paper_names",
    "portable_name",
    "register",
]
