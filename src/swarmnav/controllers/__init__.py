"""Controllers by name. ``register`` adds your own; ``make_controller`` builds one from a
scenario's ``controller`` block, checking its parameters."""

from __future__ import annotations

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

_REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available by ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def controller_names() -> list[str]:
    _load_builtins()
    return sorted(_REGISTRY)


def controller_class(name: str) -> type[Controller]:
    _load_builtins()
    if name not in _REGISTRY:
        raise KeyError(name)
    return _REGISTRY[name]


def controller_problems(name: str, params: Mapping[str, Any]) -> list[str]:
    """Problems with a controller name and its parameters, as ``field: message`` lines."""
    _load_builtins()
    if name not in _REGISTRY:
        return [f"controller.name: unknown controller {name!r} (known: {', '.join(sorted(_REGISTRY))})"]
    try:
        _REGISTRY[name].Params(**dict(params))
    except ValidationError as exc:
        from swarmnav.scenarios.load import format_validation_error

        return [f"controller.params.{line}" for line in format_validation_error(exc)]
    return []


def make_controller(name: str, params: Mapping[str, Any] | None = None) -> Controller:
    """A new controller ``name`` with ``params``.

    Raises:
        ScenarioError: unknown name or bad parameters.
    """
    from swarmnav.scenarios.load import ScenarioError

    problems = controller_problems(name, params or {})
    if problems:
        raise ScenarioError(problems)
    return _REGISTRY[name](**dict(params or {}))


def _load_builtins() -> None:
    # importing registers them; repeated imports are free
    from swarmnav.controllers import coaware, direct, forcefield  # noqa: F401


__all__ = [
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
