"""Execution tiers of ``swarmnav run``: a small first run interpreted while the kernels compile.

numba compiles swarmnav's kernels once per machine and keeps them in its on-disk cache; that
first compilation takes about 50 s, while a small run such as ``paper`` takes about 8 s
interpreted (the same code with ``NUMBA_DISABLE_JIT=1``), and both give the same result bit for
bit (``tests/test_compiled_vs_python.py``). So with ``--jit auto`` (the default), when a run of a
built-in controller is small (:data:`INTERPRET_UP_TO`) and its compiled code is not cached yet,
``swarmnav run``:

1. starts the compilation in a background process of lower priority, which leaves the code in
   numba's cache and a stamp beside it (:func:`note_compiled`), and goes on if this run ends;
2. runs the simulation interpreted in a child process meanwhile, into a hidden folder beside
   the output folder;
3. takes whichever is first: the child's outputs are moved into place, or, if the compilation
   finishes before the child, the child is stopped and the run is done compiled in this process.

``metrics.json`` says which tier ran (``execution``), so that ``steps / wall_time_s`` is never
mistaken for the compiled speed. ``--jit always`` compiles first, as before; ``--jit never``
runs interpreted and compiles nothing.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import yaml

from swarmnav.core import jitcache
from swarmnav.core.jitcache import is_compiled, jit_enabled, note_compiled, stamp_path, will_compile

# A run is interpreted only up to this many drone-steps (drones x the scenario's step bound).
# coaware runs about 1,300 drone-steps per second interpreted, so this is at most ~75 s, and a
# run that long is overtaken by the compilation (about 50 s) anyway; `paper` is 5 x 12,000.
INTERPRET_UP_TO = 100_000

JIT_MODES = ("auto", "always", "never")
OUTPUT_FILES = ("metrics.json", "trajectory.parquet", "scenario.yaml", "events.jsonl")
# the helper processes' command (not ``-m swarmnav.cli.tiers``: the package imports this module first)
_HELPER = "import sys; from swarmnav.cli.tiers import main; sys.exit(main(sys.argv[1:]))"
STALE_LOCK_S = 900.0  # a compilation lock older than this is taken for a crashed process's


def wants_interpreted(jit: str, controller: str, drones: int, steps: int) -> bool:
    """Whether ``swarmnav run --jit jit`` should run this interpreted (see the module's docstring)."""
    if jit == "never":
        return True
    return jit == "auto" and drones * steps <= INTERPRET_UP_TO and will_compile(controller, drones)


# --- the two helper processes ---------------------------------------------------------------


def _lock_path(controller: str, drones: int) -> Path:
    return stamp_path(controller, drones).with_suffix(".compiling")


def _alive(pid: int) -> bool:
    if os.name != "posix":
        return True  # os.kill(pid, 0) would end the process on Windows; the lock's age decides
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return True


def _take_lock(path: Path) -> bool:
    """Create the compilation lock, or say that a live process holds it."""
    try:
        age = time.time() - path.stat().st_mtime
        if age < STALE_LOCK_S and _alive(int(path.read_text() or 0)):
            return False
    except (OSError, ValueError):
        pass  # no lock, or an unreadable one
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.unlink(missing_ok=True)
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except OSError:
        return False
    with os.fdopen(fd, "w") as handle:
        handle.write(str(os.getpid()))  # until the compiling process's own
    return True


def start_compiling(scenario_yaml: str, controller: str, params: dict, drones: int) -> subprocess.Popen | None:
    """Compile this run's kernels in a detached background process (None if one already is)."""
    lock = _lock_path(controller, drones)
    if not _take_lock(lock):
        return None
    fd, spec = tempfile.mkstemp(prefix="swarmnav-compile-", suffix=".json")
    with os.fdopen(fd, "w") as handle:
        json.dump({"scenario": scenario_yaml, "controller": controller, "params": params, "lock": str(lock)}, handle)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
    # on POSIX in a session of its own, so that this run's Ctrl-C does not stop it, and niced
    posix = {"start_new_session": True, "preexec_fn": lambda: os.nice(10)} if os.name == "posix" else {}
    process = subprocess.Popen(
        [sys.executable, "-c", _HELPER, "compile", spec],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        **posix,
    )
    lock.write_text(str(process.pid))
    return process


def start_interpreted(folder: Path, scenario_yaml: str, controller: str, params: dict, seed: int,
                      record_every: int | None) -> subprocess.Popen:  # fmt: skip
    """Run the simulation interpreted in a child process that writes its outputs into ``folder``."""
    folder.mkdir(parents=True)
    spec = folder / "run.json"
    spec.write_text(json.dumps({"scenario": scenario_yaml, "controller": controller, "params": params, "seed": seed,
                                "record_every": record_every}))  # fmt: skip
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    return subprocess.Popen([sys.executable, "-c", _HELPER, "interpret", str(spec)], env=env)


def race(child: subprocess.Popen, controller: str | None, drones: int, poll_s: float = 0.1) -> int | None:
    """Wait for the interpreted ``child``; stop it and return None as soon as the compiled code of
    ``controller`` (None: never) is cached, for the caller to run compiled; else return the
    child's exit status. Ctrl-C reaches the child too (same process group): it saves what it ran,
    and this waits for it."""
    while True:
        try:
            code = child.poll()
            if code is not None:
                return code
            if controller is not None and is_compiled(controller, drones):
                child.kill()
                child.wait()
                return None
            time.sleep(poll_s)
        except KeyboardInterrupt:
            return child.wait()


def move_outputs(folder: Path, directory: Path) -> None:
    """Move the child's four files into ``directory``, each replaced whole."""
    directory.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES:
        os.replace(folder / name, directory / name)


def discard(folder: Path) -> None:
    """Remove the child's folder, whatever it holds (a child stopped while saving leaves temporary files)."""
    shutil.rmtree(folder, ignore_errors=True)


# --- what the helper processes run ----------------------------------------------------------


def _scenario_of(spec: dict):
    from swarmnav.scenarios.load import validate

    return validate(yaml.safe_load(spec["scenario"]))


def _interpret(spec_path: Path) -> int:
    from swarmnav.cli.console import Progress, print_errors
    from swarmnav.controllers import make_controller
    from swarmnav.core.engine import Simulation
    from swarmnav.core.world import WorldError

    # compiled code computes inf * 0 and the like silently; the same numpy scalars would warn
    warnings.simplefilter("ignore", RuntimeWarning)
    np.seterr(all="ignore")
    spec = json.loads(spec_path.read_text())
    scn = _scenario_of(spec)
    controller = make_controller(spec["controller"], spec["params"])
    try:
        with Progress(f"{scn.name} · {spec['controller']} (interpreted)", scn.steps, "steps") as progress:
            result = Simulation(scn, controller, spec["seed"], spec["record_every"]).run(progress.update)
            progress.finish(interrupted=result.metrics["status"] == "interrupted")
    except WorldError as exc:
        print_errors([str(exc)])
        return 2
    result.save(spec_path.parent)
    return 0


def _compile(spec_path: Path) -> int:
    from swarmnav.controllers import make_controller
    from swarmnav.core.engine import Simulation

    spec = json.loads(spec_path.read_text())
    spec_path.unlink(missing_ok=True)
    lock = Path(spec["lock"])
    jitcache._source_digest()  # of the sources being compiled, should they change meanwhile
    try:
        scn = _scenario_of(spec)
        # two steps compile everything a whole run calls; faults keep their (ignored) times
        short = scn.model_copy(update={"duration": 2 * scn.dt})
        Simulation(short, make_controller(spec["controller"], spec["params"])).run()
    finally:
        lock.unlink(missing_ok=True)
    return 0


def main(argv: list[str]) -> int:
    """The helper processes' entry point: ``interpret|compile SPEC.json`` (started by ``swarmnav run``)."""
    command, spec = argv
    try:
        return {"interpret": _interpret, "compile": _compile}[command](Path(spec))
    except KeyboardInterrupt:
        return 130


__all__ = [
    "INTERPRET_UP_TO",
    "JIT_MODES",
    "is_compiled",
    "jit_enabled",
    "note_compiled",
    "race",
    "stamp_path",
    "start_compiling",
    "start_interpreted",
    "wants_interpreted",
    "will_compile",
]
