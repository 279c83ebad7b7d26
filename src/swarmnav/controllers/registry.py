"""Every controller, by name: the one place a name becomes a class.

A name is one of, in this order:

- a controller registered in this process with :func:`register`;
- a built-in (:data:`BUILTINS`);
- an entry point of an installed package in the group ``swarmnav.controllers``
  (``straight = "my_package.straight:Straight"``);
- ``module:Class``, an importable module and a class in it;
- ``path/to/file.py:Class``, a Python file and a class in it.

Every command, process pool and Dask worker resolves a name with :func:`controller_class`, so a
controller named on the command line runs wherever the runs go (a file must be readable at the
same path there). The built-ins are imported on first use, so a run imports only the controller
it uses; the lists that name controllers (the leaderboard's, the paper's) are derived from
:data:`BUILTINS`.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from swarmnav.controllers.base import CompiledController, Controller
from swarmnav.errors import ScenarioError, format_validation_error

ENTRY_POINT_GROUP = "swarmnav.controllers"


@dataclass(frozen=True)
class Builtin:
    """A built-in controller: where its class lives, and whether the paper's experiment flies it."""

    target: str
    in_paper: bool = False


BUILTINS: dict[str, Builtin] = {
    "coaware": Builtin("swarmnav.controllers.coaware.decision:Coaware", in_paper=True),
    "coaware-literal": Builtin("swarmnav.controllers.coaware.decision:CoawareLiteral", in_paper=True),
    "forcefield": Builtin("swarmnav.controllers.forcefield:Forcefield", in_paper=True),
    "orca": Builtin("swarmnav.controllers.orca:Orca"),
    "cbf": Builtin("swarmnav.controllers.cbf:Cbf"),
    "olfati": Builtin("swarmnav.controllers.olfati:Olfati"),
    "vasarhelyi": Builtin("swarmnav.controllers.vasarhelyi:Vasarhelyi"),
    "direct": Builtin("swarmnav.controllers.direct:Direct"),
}

_REGISTERED: dict[str, type[Controller]] = {}  # by register()
_RESOLVED: dict[str, type[Controller]] = {}  # every name resolved so far
_NAME_OF: dict[type[Controller], str] = {}  # the name a class was first resolved or registered under


class UnknownController(KeyError):
    """A name that is no controller; ``str()`` says why, and what would be."""

    def __str__(self) -> str:
        return str(self.args[0])


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available by ``cls.name`` in this process (and in the process
    pools it forks). Batches sent to other processes name it by its module (``module:Class``),
    so a class defined in an importable module or file runs there too."""
    _check_controller(cls, cls.__name__)
    _REGISTERED[cls.name] = cls
    _RESOLVED.pop(cls.name, None)
    _NAME_OF.setdefault(cls, cls.name)
    return cls


def plugin_names() -> list[str]:
    """The controllers installed packages declare in the entry-point group ``swarmnav.controllers``."""
    return sorted(ep.name for ep in entry_points(group=ENTRY_POINT_GROUP))


def controller_names() -> list[str]:
    """Every controller known by a plain name: the built-ins, the installed plugins and those
    registered (``module:Class`` and ``file.py:Class`` names are open-ended, so not listed)."""
    return sorted(set(BUILTINS) | set(plugin_names()) | set(_REGISTERED))


def leaderboard_names() -> tuple[str, ...]:
    """The controllers ``swarmnav leaderboard`` ranks by default: every built-in, then every plugin."""
    return tuple(BUILTINS) + tuple(n for n in plugin_names() if n not in BUILTINS)


def paper_names() -> tuple[str, ...]:
    """The controllers the paper's experiment compares (its method, its literal reading, its baseline)."""
    return tuple(name for name, builtin in BUILTINS.items() if builtin.in_paper)


def is_builtin(cls: type) -> bool:
    """Whether ``cls`` is one of swarmnav's own controller classes (whose compiled code the package's
    cache may hold), as opposed to a user's class or a user's subclass of a built-in."""
    return any(_is(cls, b.target) for b in BUILTINS.values())


def controller_class(name: str) -> type[Controller]:
    """The controller class of ``name`` (see the module's docstring for what a name may be).

    Raises:
        UnknownController: no such controller, with the reason (no such file, module or class).
    """
    if name in _RESOLVED:
        return _RESOLVED[name]
    if name in _REGISTERED:
        cls = _REGISTERED[name]
    elif name in BUILTINS:
        cls = _import_target(BUILTINS[name].target, name)
    elif name in (plugins := {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}):
        try:
            cls = plugins[name].load()
        except Exception as exc:  # a broken plugin names itself, not a traceback of the loader
            raise UnknownController(f"controller {name!r}: its entry point {plugins[name].value!r} failed to "
                                    f"load ({type(exc).__name__}: {exc})") from None  # fmt: skip
    elif ":" in name:
        where, _, class_name = name.rpartition(":")
        cls = _load_from_file(where, class_name, name) if where.endswith(".py") else _import_target(name, name)
    else:
        known = ", ".join(controller_names())
        raise UnknownController(f"unknown controller {name!r} (known: {known}; or module:Class, or file.py:Class)")
    _check_controller(cls, name)
    _RESOLVED[name] = cls
    _NAME_OF.setdefault(cls, name)
    return cls


def name_of(controller: Controller | type[Controller]) -> str:
    """A name that resolves to the class of ``controller`` in any process, for a run's scenario.yaml:
    the name it was resolved or registered under (a file made absolute), else where it lives."""
    cls = controller if isinstance(controller, type) else type(controller)
    name = _NAME_OF.get(cls) or next((n for n, b in BUILTINS.items() if _is(cls, b.target)), None)
    return portable_name(name or _where_it_lives(cls) or f"{cls.__module__}:{cls.__qualname__}")


def portable_name(name: str) -> str:
    """``name`` as another process resolves it: a class registered only in this process becomes
    ``module:Class`` (or ``/absolute/file.py:Class`` for a script), a file becomes absolute."""
    if name in _REGISTERED and name not in BUILTINS:
        return _where_it_lives(_REGISTERED[name]) or name
    if ":" in name and name not in BUILTINS:
        where, _, class_name = name.rpartition(":")
        if where.endswith(".py"):
            return f"{Path(where).resolve()}:{class_name}"
    return name


def _where_it_lives(cls: type) -> str | None:
    """``module:Class``, or ``/absolute/file.py:Class`` for a class of a script or of a file loaded by
    path (None: a script with no file, as in an interactive session)."""
    if cls.__module__ == "__main__" or cls.__module__.startswith(_FILE_MODULE_PREFIX):
        file = getattr(sys.modules.get(cls.__module__), "__file__", None)
        return f"{Path(file).resolve()}:{cls.__qualname__}" if file else None
    return f"{cls.__module__}:{cls.__qualname__}"


def runs_in_compiled_loop(controller: Controller) -> bool:
    """Whether the compiled step loop can run ``controller``: a :class:`CompiledController` whose
    ``kernel`` is a numba function, acting as the base class acts, whose parameter tuple is its own
    (a subclass that changes only the kernel shares its parent's tuple, which picks the parent's
    kernel, so it runs step by step)."""
    cls = type(controller)
    if not isinstance(controller, CompiledController) or cls.act is not CompiledController.act:
        return False
    owner = getattr(cls.ParamsTuple, "controller", None)
    return owner is not None and owner.kernel is cls.kernel and hasattr(cls.kernel, "py_func")


def controller_problems(name: str, params: Mapping[str, Any]) -> list[str]:
    """Problems with a controller name and its parameters, as ``field: message`` lines."""
    try:
        cls = controller_class(name)
    except UnknownController as exc:
        return [f"controller.name: {exc}"]
    try:
        cls.Params(**dict(params))
    except ValidationError as exc:
        return [f"controller.params.{line}" for line in format_validation_error(exc, cls.Params)]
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


# modules loaded from a file are named by this prefix and a digest of the file's path
_FILE_MODULE_PREFIX = "swarmnav_file_"


def _target(target: str) -> tuple[str, str]:
    module, _, qualname = target.partition(":")
    return module, qualname


def _is(cls: type, target: str) -> bool:
    return _target(target) == (cls.__module__, cls.__qualname__)


def _import_target(target: str, name: str) -> type:
    module_name, qualname = _target(target)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise UnknownController(f"controller {name!r}: cannot import module {module_name!r} ({exc})") from None
    return _attribute(module, qualname, name)


def _load_from_file(path: str, qualname: str, name: str) -> type:
    file = Path(path).expanduser().resolve()
    if not file.is_file():
        raise UnknownController(f"controller {name!r}: no file {path}")
    module_name = _FILE_MODULE_PREFIX + file.stem + "_" + hashlib.sha256(str(file).encode()).hexdigest()[:8]
    module = sys.modules.get(module_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(module_name, file)
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module  # before running it: CompiledController gives its tuple a home there
        try:
            spec.loader.exec_module(module)
        except Exception as exc:
            del sys.modules[module_name]
            why = f"{type(exc).__name__}: {exc}"
            raise UnknownController(f"controller {name!r}: {path} failed to load ({why})") from None
    return _attribute(module, qualname, name)


def _attribute(module: Any, qualname: str, name: str) -> type:
    found: Any = module
    for part in qualname.split("."):
        if not hasattr(found, part):
            raise UnknownController(f"controller {name!r}: {module.__name__} has no {qualname!r}")
        found = getattr(found, part)
    return found


def _check_controller(cls: Any, name: str) -> None:
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise UnknownController(f"controller {name!r}: {cls!r} is not a swarmnav Controller subclass")
    if getattr(cls, "__abstractmethods__", None):
        missing = ", ".join(sorted(cls.__abstractmethods__))
        raise UnknownController(f"controller {name!r}: {cls.__name__} does not define {missing}")
    if not isinstance(getattr(cls, "name", None), str):
        cls.name = name  # a class that does not name itself goes by the name it was asked for


__all__ = [
    "BUILTINS",
    "ENTRY_POINT_GROUP",
    "Builtin",
    "UnknownController",
    "controller_class",
    "controller_names",
    "controller_problems",
    "is_builtin",
    "leaderboard_names",
    "make_controller",
    "name_of",
    "paper_names",
    "plugin_names",
    "portable_name",
    "register",
    "runs_in_compiled_loop",
]
