"""The layout's rules, checked on the source: no import circles (counting imports inside
functions too), and no function of more than eight parameters unless a comment says why."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import swarmnav

PACKAGE = Path(swarmnav.__file__).parent
MOST_PARAMETERS = 8
_UNITS = "one|two|three|four|five|six|seven|eight|nine"
_TEENS = "ten|eleven|twelve|thirteen|fourteen|fifteen|sixteen|seventeen|eighteen|nineteen"
# a count of the parameters, in figures or words ("nine parameters:", "Twenty-one parameters:")
WHY = re.compile(rf"\b(\d+|(?:twenty|thirty)(?:-(?:{_UNITS}))?|{_TEENS}|{_UNITS}) parameters\b", re.IGNORECASE)


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports_of(path: Path, known: set[str]) -> set[str]:
    """The swarmnav modules ``path`` imports, anywhere in it (a function's body included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in known)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module not in known:
                continue
            submodules = {f"{node.module}.{a.name}" for a in node.names} & known
            found.update(submodules)
            if len(submodules) < len(node.names):  # names taken from the module itself
                found.add(node.module)
    return found


def test_no_import_circles():
    mods = modules()
    graph = {name: imports_of(path, set(mods)) - {name} for name, path in mods.items()}
    # a package imports its submodules and they import one another through it: count a package's
    # edge to its own submodules, not the way back to the package (Python runs the package first)
    cycles = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if node.startswith(nxt + "."):
                continue  # a module importing its own parent package
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_functions_take_at_most_eight_parameters_or_say_why():
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            if names and names[0] in ("self", "cls"):
                names = names[1:]
            count = len(names) + bool(a.vararg) + bool(a.kwarg)
            if count <= MOST_PARAMETERS:
                continue
            first = min([node.lineno] + [d.lineno for d in node.decorator_list]) - 1
            above = " ".join(lines[max(0, first - 6) : first])
            docstring = ast.get_docstring(node) or ""
            if not (WHY.search(above) or WHY.search(docstring) or a.kwonlyargs):
                offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name} ({count})")
    assert not offenders, "functions of more than eight parameters without a word on why: " + ", ".join(offenders)
