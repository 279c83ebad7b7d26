"""Scenarios: the schema, loading and checking, and the built-in scenario files."""

from swarmnav.scenarios.load import ScenarioError, builtin_names, load_scenario
from swarmnav.scenarios.model import Scenario

__all__ = ["Scenario", "ScenarioError", "builtin_names", "load_scenario"]
