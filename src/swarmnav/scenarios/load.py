"""Reading scenarios: from a YAML file or a built-in name, with ``--set`` overrides, into a
validated :class:`~swarmnav.scenarios.model.Scenario`. Every problem becomes one line of a
:class:`ScenarioError` that names the field (``obstacles[3].circle.radius: must be > 0, got -5``).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from swarmnav.errors import ScenarioError, format_validation_error, kind_of
from swarmnav.scenarios.model import Scenario


def builtin_names() -> list[str]:
    """Names of the built-in scenarios, sorted."""
    folder = resources.files("swarmnav.scenarios") / "builtin"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def builtin_text(name: str) -> str:
    return (resources.files("swarmnav.scenarios") / "builtin" / f"{name}.yaml").read_text()


def read_raw(path_or_name: str | Path) -> dict[str, Any]:
    """The scenario's YAML mapping, before validation.

    Args:
        path_or_name: a path to a YAML file, or the name of a built-in scenario.

    Raises:
        ScenarioError: the file is missing, unreadable, empty, not YAML or not a mapping.
    """
    path = Path(path_or_name)
    if path.is_file():
        where = str(path)
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError([f"{where}: cannot read file: {exc}"]) from None
    elif str(path_or_name) in builtin_names():
        where = f"built-in scenario {path_or_name}"
        text = builtin_text(str(path_or_name))
    elif path.exists():
        raise ScenarioError([f"{path}: not a file"])
    else:
        raise ScenarioError(
            [
                f"{path_or_name}: no such file and no built-in scenario of that name "
                f"(built-ins: {', '.join(builtin_names())})"
            ]
        )
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError([f"{where}: not valid YAML: {exc}".replace("\n", " ")]) from None
    if data is None:
        raise ScenarioError([f"{where}: empty file, expected a scenario mapping"])
    if not isinstance(data, dict):
        raise ScenarioError([f"{where}: expected a mapping of scenario keys, got {kind_of(data)}"])
    return data


def apply_overrides(data: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with each ``KEY=VALUE`` applied; VALUE is read as YAML and
    KEY is a dotted path whose numeric parts index lists (``obstacles.0.circle.radius=5``)."""
    result = copy.deepcopy(dict(data))
    named = _controller_name(result)
    problems = []
    params_set = set()
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key:
            problems.append(f"--set {item}: expected KEY=VALUE")
            continue
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        try:
            _set_path(result, key.split("."), value)
        except (KeyError, IndexError, TypeError) as exc:
            problems.append(f"--set {key}: {exc.args[0] if exc.args else exc}")
        if key.startswith("controller.params."):
            params_set.add(key.split(".")[2])
    if problems:
        raise ScenarioError(problems)
    if _controller_name(result) != named and isinstance(result["controller"].get("params"), dict):
        # the file's parameters are another controller's: keep only those set here
        result["controller"]["params"] = {k: v for k, v in result["controller"]["params"].items() if k in params_set}
    return result


def _controller_name(data: Mapping[str, Any]) -> Any:
    controller = data.get("controller")
    return controller.get("name", "coaware") if isinstance(controller, dict) else None


def _set_path(node: Any, parts: list[str], value: Any) -> None:
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.lstrip("-").isdigit():
                raise KeyError(f"{part!r} is not a list index")
            index = int(part)
            if not -len(node) <= index < len(node):
                raise IndexError(f"index {index} out of range (list has {len(node)} items)")
            if last:
                node[index] = value
            else:
                node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        else:
            raise TypeError(f"cannot set {part!r} inside a {kind_of(node)}")


def validate(data: Mapping[str, Any]) -> Scenario:
    """Validate a raw mapping into a :class:`Scenario`, reporting every problem at once."""
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc, Scenario)) from None
    from swarmnav.scenarios.checks import check_scenario

    problems = check_scenario(scenario)
    if problems:
        raise ScenarioError(problems)
    return scenario


def load_scenario(path_or_name: str | Path | Scenario, overrides: Iterable[str] = ()) -> Scenario:
    """Load, override and validate a scenario.

    Args:
        path_or_name: a YAML file, a built-in scenario name, or an already built Scenario.
        overrides: ``KEY=VALUE`` strings as given to ``--set``.

    Raises:
        ScenarioError: with one message per problem, each naming its field.
    """
    if isinstance(path_or_name, Scenario):
        data = path_or_name.model_dump(mode="json")
    else:
        data = read_raw(path_or_name)
    return validate(apply_overrides(data, overrides))


__all__ = [
    "ScenarioError",
    "apply_overrides",
    "builtin_names",
    "format_validation_error",
    "load_scenario",
    "read_raw",
    "validate",
]
