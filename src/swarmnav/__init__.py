"""swarmnav: decentralized drone-swarm formation keeping and collision avoidance, simulated
and measured.

>>> import swarmnav
>>> result = swarmnav.simulate(swarmnav.load_scenario("open"), controller="direct", seed=1)
>>> result.metrics["all_arrived"]
True
"""

from swarmnav.core import jitcache

jitcache.install()  # before any kernel is defined: numba's cache keyed on the whole package's source

from swarmnav.controllers import (  # noqa: E402
    Command,
    CompiledController,
    Controller,
    DroneObservation,
    Observations,
    PerDroneController,
    controller_names,
    make_controller,
    register,
)
from swarmnav.core.engine import Simulation, simulate  # noqa: E402
from swarmnav.core.result import Result, read_run  # noqa: E402
from swarmnav.scenarios import Scenario, ScenarioError, builtin_names, load_scenario  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Command",
    "CompiledController",
    "Controller",
    "DroneObservation",
    "Observations",
    "PerDroneController",
    "Result",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "builtin_names",
    "controller_names",
    "load_scenario",
    "make_controller",
    "read_run",
    "register",
    "simulate",
]
