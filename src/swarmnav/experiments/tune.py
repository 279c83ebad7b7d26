"""``swarmnav tune``: an optuna study of a controller's parameters, each trial's seeds run through
the executor (:mod:`swarmnav.experiments.executor`), so that a Dask cluster runs them (docs/cluster.md).

The sampler is optuna's TPE, seeded, on log scale where a range asks for it (``KEY=LOW:HIGH:log``).
The study lives in an optuna storage (default: ``study.db``, sqlite, in the output folder; any
RDB URL, PostgreSQL for many workers): a second start with the same storage and study name
continues the same study.

Objectives (all minimised; the default is ``safety-formation``):

- ``safety-formation``: fewest collisions first, then most formation kept. The value is the mean
  collisions per run plus ``0.999 · (1 − mean formation_kept_fraction)``, so one collision more
  always weighs more than any formation gained; a run that never formed counts as kept 0.
- ``collisions``: mean collisions per run.
- ``kept``: ``1 − mean formation_kept_fraction``.
- ``energy``: mean energy per drone, kJ.
- ``time``: mean time to destination, s (a run that did not arrive counts as its ``duration``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmnav.experiments.sweep import SweepRun, _override, _run_id, _source_text, execute, scenario_of
from swarmnav.scenarios.load import ScenarioError

OBJECTIVES = ("safety-formation", "collisions", "kept", "energy", "time")


@dataclass(frozen=True)
class ParamRange:
    """One ``--param KEY=LOW:HIGH[:log]`` over a controller parameter."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False


def parse_params(items: Sequence[str], controller: str) -> list[ParamRange]:
    """Parse ``--param`` options against ``controller``'s parameters; raises ScenarioError naming
    what is wrong."""
    from swarmnav.controllers import UnknownController, controller_class

    try:
        fields = controller_class(controller).Params.model_fields
    except UnknownController as exc:
        raise ScenarioError([f"--controller: {exc}"]) from None
    ranges, problems = [], []
    for item in items:
        name, sep, text = item.partition("=")
        name = name.removeprefix("controller.params.")  # the path --set takes is a spelling of the same key
        parts = text.split(":")
        if not sep or len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
            problems.append(f"--param {item}: expected KEY=LOW:HIGH or KEY=LOW:HIGH:log")
            continue
        if name not in fields:
            problems.append(f"--param {name}: {controller} has no parameter {name!r}")
            continue
        kind = fields[name].annotation
        if kind not in (int, float):
            problems.append(f"--param {name}: is not a number (a {getattr(kind, '__name__', kind)})")
            continue
        try:
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            problems.append(f"--param {name}: LOW and HIGH must be numbers, got {parts[0]!r} and {parts[1]!r}")
            continue
        log = len(parts) == 3
        if not low < high:
            problems.append(f"--param {name}: LOW must be below HIGH, got {low:g}:{high:g}")
        elif log and low <= 0:
            problems.append(f"--param {name}: a log range needs LOW > 0, got {low:g}")
        else:
            ranges.append(ParamRange(name, low, high, log, kind is int))
    if problems:
        raise ScenarioError(problems)
    if not ranges:
        raise ScenarioError(["--param: give at least one KEY=LOW:HIGH"])
    return ranges


def objective_value(rows: Sequence[dict], objective: str, duration: float) -> float:
    """The value to minimise over one trial's runs (see the module's docstring)."""
    ok = [r for r in rows if r.get("status") != "failed"]
    if not ok:
        return float("inf")
    collisions = float(np.mean([r["collisions"] for r in ok]))
    kept = float(np.mean([r["formation_kept_fraction"] or 0.0 for r in ok]))
    if objective == "safety-formation":
        return collisions + 0.999 * (1.0 - kept)
    if objective == "collisions":
        return collisions
    if objective == "kept":
        return 1.0 - kept
    if objective == "energy":
        return float(np.mean([r["energy_J"] / max(1, r["drones"]) / 1000.0 for r in ok]))
    if objective == "time":
        return float(np.mean([r["time_to_destination_s"] if r["time_to_destination_s"] is not None else duration
                              for r in ok]))  # fmt: skip
    raise ValueError(f"objective: {objective!r} is not one of {OBJECTIVES}")


@dataclass
class TuneSetup:
    """What a study tunes, on what, and where it keeps its trials."""

    source: str  # a built-in name, a YAML path, or "stress"
    controller: str
    ranges: list[ParamRange]
    seeds: list[int]
    objective: str = "safety-formation"
    storage: str | None = None  # default: sqlite in the output folder
    study_name: str | None = None  # default: <scenario>-<controller>
    sampler_seed: int = 0


def run_tune(setup: TuneSetup, trials: int, directory: Path, executor,
             progress: Callable[[int, int], None] | None = None):  # fmt: skip
    """Run ``trials`` more trials of the study; returns it (the files: :func:`write_tune_outputs`)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    directory.mkdir(parents=True, exist_ok=True)
    storage = setup.storage or f"sqlite:///{(directory / 'study.db').resolve()}"
    name = setup.study_name or f"{Path(setup.source).stem}-{setup.controller}"
    sampler = optuna.samplers.TPESampler(seed=setup.sampler_seed + _completed(storage, name))
    study = optuna.create_study(study_name=name, storage=storage, direction="minimize", sampler=sampler,
                                load_if_exists=True)  # fmt: skip
    text = _source_text(setup.source)
    duration = scenario_of(setup.source, setup.seeds[0], setup.controller, ()).duration
    for k in range(trials):
        trial = study.ask()
        params = {}
        for r in setup.ranges:
            if r.integer:
                params[r.name] = trial.suggest_int(r.name, int(r.low), int(r.high), log=r.log)
            else:
                params[r.name] = trial.suggest_float(r.name, r.low, r.high, log=r.log)
        overrides = tuple(_override(f"controller.params.{n}", v) for n, v in params.items())
        runs = [SweepRun(_run_id(text, overrides, setup.controller, s), setup.source, overrides, setup.controller, s)
                for s in setup.seeds]  # fmt: skip
        rows = []
        for outcome in executor.run(execute, runs):
            rows.append(outcome.value if outcome.ok else {"status": "failed", "error": str(outcome.error)})
        value = objective_value(rows, setup.objective, duration)
        ok = [r for r in rows if r.get("status") != "failed"]
        trial.set_user_attr("collisions", float(np.mean([r["collisions"] for r in ok])) if ok else None)
        trial.set_user_attr("formation_kept", float(np.mean([r["formation_kept_fraction"] or 0.0 for r in ok]))
                            if ok else None)  # fmt: skip
        trial.set_user_attr("failed_runs", len(rows) - len(ok))
        study.tell(trial, value if np.isfinite(value) else None,
                   state=None if np.isfinite(value) else optuna.trial.TrialState.FAIL)  # fmt: skip
        if progress is not None:
            progress(k + 1, trials)
    return study


def _completed(storage: str, name: str) -> int:
    """Trials the study already has (so that a continued study's sampler does not replay the
    first one's suggestions)."""
    import optuna

    try:
        return len(optuna.load_study(study_name=name, storage=storage).trials)
    except KeyError:
        return 0


def write_tune_outputs(study, setup: TuneSetup, directory: Path) -> list[Path]:
    """``best.yaml`` (the best parameters, usable under ``controller``), ``history.png`` and
    ``importance.png`` (when optuna can compute importances)."""
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna
    import yaml

    best = study.best_trial
    text = (
        f"# best of {len(study.trials)} trials of study {study.study_name!r}: {setup.objective} = {best.value:.6g}\n"
        f"# (collisions {best.user_attrs.get('collisions')}, formation kept {best.user_attrs.get('formation_kept')} "
        f"over seeds {setup.seeds[0]}..{setup.seeds[-1]} of {setup.source})\n"
        "# use it in a scenario, or as: "
        + " ".join(f"--set controller.params.{k}={v}" for k, v in best.params.items())
        + "\n"
        + yaml.safe_dump({"controller": {"name": setup.controller, "params": dict(best.params)}}, sort_keys=False)
    )
    paths = [directory / "best.yaml"]
    paths[0].write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna's matplotlib plots are marked experimental
        ax = optuna.visualization.matplotlib.plot_optimization_history(study)
        ax.figure.savefig(directory / "history.png", dpi=100, bbox_inches="tight")
        plt.close(ax.figure)
        paths.append(directory / "history.png")
        complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        if len(complete) >= 2 and len(setup.ranges) >= 2:
            ax = optuna.visualization.matplotlib.plot_param_importances(study)
            ax.figure.savefig(directory / "importance.png", dpi=100, bbox_inches="tight")
            plt.close(ax.figure)
            paths.append(directory / "importance.png")
    return paths
