"""The errors a user's input can raise, and how pydantic's validation errors are put in words:
one ``field: what is wrong`` line each (``obstacles[3].circle.radius: must be > 0, got -5``)."""

from __future__ import annotations

import difflib
import math
import typing
from collections.abc import Iterable, Mapping
from typing import Any

from pydantic import BaseModel, ValidationError


class ScenarioError(ValueError):
    """A scenario (or the file holding it) is unusable. ``problems`` holds one line each."""

    def __init__(self, problems: Iterable[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


def format_location(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(scenario)"


def format_validation_error(exc: ValidationError, model: type[BaseModel] | None = None) -> list[str]:
    """One ``field: what is wrong`` line per pydantic error, in words a user can act on; with the
    ``model`` that was validated, an unknown key near a known one gets "did you mean ...?"."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = tuple(p for p in err["loc"] if p not in _UNION_TAGS)
        message = _describe(err)
        sub, sep, rest = message.partition(": ")
        if err["type"] == "value_error" and sep and sub.isidentifier():
            loc, message = (*loc, sub), rest
        if err["type"] == "extra_forbidden" and model is not None and loc and isinstance(loc[-1], str):
            guess = difflib.get_close_matches(loc[-1], known_keys(model, loc[:-1]), n=1, cutoff=0.7)
            if guess:
                message += f"; did you mean {guess[0]!r}?"
        lines.append(f"{format_location(loc)}: {message}")
    return sorted(set(lines), key=lines.index)


def known_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """The keys the model nested at ``loc`` in ``model`` accepts (list indices skipped), or none."""
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", None)
        if not fields or part not in fields:
            return []
        current = _model_in(fields[part].annotation)
        if current is None:
            return []
    return list(getattr(current, "model_fields", {}))


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model an annotation holds (through Optional, list, Annotated), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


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


def kind_of(value: Any) -> str:
    """``value``'s kind in words (``a list``, ``a number``, ...)."""
    return {
        list: "a list",
        str: "a string",
        int: "a number",
        float: "a number",
        bool: "a boolean",
    }.get(type(value), type(value).__name__)
