"""Reading scenarios: from a YAML file or a built-in name, with ``--set`` overrides, into a
validated :class:`~swarmnav.scenarios.model.Scenario`. Every problem becomes one line of a
:class:`ScenarioError` that names the field (``obstacles[3].circle.radius: must be > 0, got -5``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from swarmnav.scenarios.model import Scenario


class ScenarioError(ValueError):
    """A scenario (or the file holding it) is unusable. ``problems`` holds one line each."""

    def __init__(self, problems: Iterable[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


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
        raise ScenarioError([f"{where}: expected a mapping of scenario keys, got {_kind(data)}"])
    return data


def apply_overrides(data: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with each ``KEY=VALUE`` applied; VALUE is read as YAML and
    KEY is a dotted path whose numeric parts index lists (``obstacles.0.circle.radius=5``)."""
    result = copy.deepcopy(dict(data))
    problems = []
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
    if problems:
        raise ScenarioError(problems)
    return result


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
            raise TypeError(f"cannot set {part!r} inside a {_kind(node)}")


def validate(data: Mapping[str, Any]) -> Scenario:
    """Validate a raw mapping into a :class:`Scenario`, reporting every problem at once."""
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(format_validation_error(exc)) from None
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


def format_location(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(scenario)"


def format_validation_error(exc: ValidationError) -> list[str]:
    """One ``field: what is wrong`` line per pydantic error, in words a user can act on."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = tuple(p for p in err["loc"] if p not in _UNION_TAGS)
        message = _describe(err)
        sub, sep, rest = message.partition(": ")
        if err["type"] == "value_error" and sep and sub.isidentifier():
            loc, message = (*loc, sub), rest
        lines.append(f"{format_location(loc)}: {message}")
    return sorted(set(lines), key=lines.index)


# pydantic names the branch of a union or an Annotated constraint in the location; drop those.
_UNION_TAGS = {
    "tuple[float, float]",
    "list[tuple[float, float]]",
    "constrained-int",
    "function-after[_exactly_one_shape(), Obstacle]",
}


def _describe(err: Mapping[str, Any]) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    shown = _show(got)
    if kind == "greater_than":
        return f"must be > {_num(ctx['gt'])}, got {shown}"
    if kind == "greater_than_equal":
        return f"must be >= {_num(ctx['ge'])}, got {shown}"
    if kind == "less_than_equal":
        return f"must be <= {_num(ctx['le'])}, got {shown}"
    if kind == "less_than":
        return f"must be < {_num(ctx['lt'])}, got {shown}"
    if kind == "finite_number":
        return f"must be a finite number, got {shown}"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return f"must be a number, got {shown}"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}, got {shown}"
    if kind in ("tuple_type", "list_type"):
        return f"must be a list, got {shown}"
    if kind == "too_short":
        return f"needs at least {ctx.get('min_length')} items, got {shown}"
    if kind in ("too_long",):
        return f"needs exactly {ctx.get('max_length')} items, got {shown}"
    if kind == "model_type" or kind == "dict_type":
        return f"must be a mapping, got {shown}"
    if kind == "string_type":
        return f"must be a string, got {shown}"
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    return f"{err['msg']}, got {shown}"


def _num(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _show(value: Any) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _kind(value: Any) -> str:
    return {
        list: "a list",
        str: "a string",
        int: "a number",
        float: "a number",
        bool: "a boolean",
    }.get(type(value), type(value).__name__)
