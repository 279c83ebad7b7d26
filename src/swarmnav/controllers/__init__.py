"""Controllers by name. ``register`` adds your own; ``make_controller`` builds one from a
scenario's ``controller`` block, checking its parameters.

The built-ins are imported on first use, by module path (so that they need not import this
registry, and a run imports only the controller it uses).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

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
from swarmnav.errors import ScenarioError, format_validation_error

# name -> "module:class" of every built-in controller
BUILTINS = {
    "coaware": "swarmnav.controllers.coaware:Coaware",
    "coaware-literal": "swarmnav.controllers.coaware:CoawareLiteral",
    "direct": "swarmnav.controllers.direct:Direct",
    "forcefield": "swarmnav.controllers.forcefield:Forcefield",
    "orca": "swarmnav.controllers.orca:Orca",
    "cbf": "swarmnav.controllers.cbf:Cbf",
    "vasarhelyi": "swarmnav.controllers.vasarhelyi:Vasarhelyi",
    "olfati": "swarmnav.controllers.olfati:Olfati",
}

_REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available by ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def controller_names() -> list[str]:
    """Every controller name: the built-ins and those registered."""
    return sorted(set(BUILTINS) | set(_REGISTRY))


def controller_class(name: str) -> type[Controller]:
    """The controller class of ``name``.

    Raises:
        KeyError: no such controller.
    """
    if name not in _REGISTRY:
        if name not in BUILTINS:
            raise KeyError(name)
        module, _, cls = BUILTINS[name].partition(":")
        _REGISTRY[name] = getattr(importlib.import_module(module), cls)
    return _REGISTRY[name]


def controller_problems(name: str, params: Mapping[str, Any]) -> list[str]:
    """Problems with a controller name and its parameters, as ``field: message`` lines."""
    if name not in controller_names():
        return [f"controller.name: unknown controller {name!r} (known: {', '.join(controller_names())})"]
    try:
        controller_class(name).Params(**dict(params))
    except ValidationError as exc:
        return [f"controller.params.{line}" for line in format_validation_error(exc, controller_class(name).Params)]
    return []


def make_controller(name: str, params: Mapping[str, Any] | None = None) -> Controller:
    """A new controller ``name`` with ``params``.

    Raises:
        ScenarioError: unknown name or bad parameters.
    """
    problems = controller_problems(name, params or {})
    if problems:
        raise ScenarioError(problems)
    return controller_class(name)(**dict(params or {}))


__all__ = [
    "BUILTINS",
    "MODES",
    "Command",
    "CompiledController",
    "Controller",
    "ControllerParams",
    "DroneObservation",
    "Observations",
    "PerDroneController",
    "register",
    "controller_names",
    "controller_class",
    "controller_problems",
    "make_controller",
]
