"""swarmnav: decentralized drone-swarm formation keeping and collision avoidance, simulated
and measured.

>>> import swarmnav
>>> result = swarmnav.simulate(swarmnav.load_scenario("open"), controller="direct", seed=1)
>>> result.metrics["all_arrived"]
True

The names below are imported on first use, so that ``swarmnav --version`` and a command's help
start without numba; numba's cache is set up by the subpackages that hold kernels
(:mod:`swarmnav.core.jitcache`).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# public name -> the module it lives in
_PUBLIC = {
    "Command": "swarmnav.controllers",
    "CompiledController": "swarmnav.controllers",
    "Controller": "swarmnav.controllers",
    "DroneObservation": "swarmnav.controllers",
    "Observations": "swarmnav.controllers",
    "PerDroneController": "swarmnav.controllers",
    "controller_names": "swarmnav.controllers",
    "make_controller": "swarmnav.controllers",
    "register": "swarmnav.controllers",
    "Simulation": "swarmnav.core.engine",
    "simulate": "swarmnav.core.engine",
    "Result": "swarmnav.core.result",
    "read_run": "swarmnav.core.result",
    "Scenario": "swarmnav.scenarios",
    "ScenarioError": "swarmnav.scenarios",
    "builtin_names": "swarmnav.scenarios",
    "load_scenario": "swarmnav.scenarios",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    if name not in _PUBLIC:
        raise AttributeError(f"module 'swarmnav' has no attribute {name!r}")
    value = getattr(importlib.import_module(_PUBLIC[name]), name)
    globals()[name] = value  # looked up once
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_PUBLIC])
