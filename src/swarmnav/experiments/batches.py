"""Many runs and what they add up to: batches of controllers (or variants of one) on the same
seeds, and ``compare``'s table of them (the paper's experiment builds on these: swarmnav.experiments.paper).

Running is kept apart from recording (Mesa's ``batch_run``): :func:`run_variants` returns a
:class:`RunSummary` of each (variant, seed), and the functions below turn those into tables.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from swarmnav.core.result import Result
from swarmnav.experiments.executor import Executor
from swarmnav.metrics.table import PER_DRONE, measure
from swarmnav.metrics.windows import Window, window_of
from swarmnav.scenarios.model import Scenario

# Student's t, two-sided 95 %, by degrees of freedom (normal beyond 30)
_T95 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042]  # fmt: skip


def t95(df: int) -> float:
    return _T95[df - 1] if 1 <= df <= len(_T95) else 1.96


@dataclass(frozen=True)
class Variant:
    """A controller with some of its parameters set, under a label of its own (an ablation)."""

    label: str
    controller: str
    params: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class RunSummary:
    """One run of a batch: its metrics, its window (:mod:`swarmnav.metrics.windows`), and its whole
    :class:`~swarmnav.core.result.Result` unless the batch kept summaries only."""

    seed: int
    metrics: dict
    window: Window
    result: Result | None = None


def _one(job: tuple[Scenario, Variant, int, bool]) -> RunSummary:
    from swarmnav.controllers import make_controller
    from swarmnav.core.engine import Simulation

    scenario, variant, seed, keep_result = job
    params = dict(scenario.controller.params) if variant.controller == scenario.controller.name else {}
    params.update(dict(variant.params))
    result = Simulation(scenario, make_controller(variant.controller, params), seed).run()
    return RunSummary(seed, result.metrics, window_of(result), result if keep_result else None)


def run_variants(
    scenario: Scenario,
    variants: Sequence[Variant],
    seeds: Sequence[int],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    keep_results: bool | Callable[[Variant], bool] = True,
    scheduler: str | None = None,
) -> dict[str, list[RunSummary]]:
    """Every variant on every seed, in parallel over local cores; summaries in seed order, by
    label.

    Args:
        scenario: the scenario to run.
        variants: the controllers (with parameters) to run.
        seeds: the seeds, the same for every variant.
        workers: processes to use (default: the number of cores; 1 runs in this process).
        progress: called as ``progress(runs_done, runs_total)`` as runs finish.
        keep_results: whether to keep each run's whole Result (its trajectory); a function of the
            variant to decide for each.
        scheduler: a Dask scheduler's address to run on (:mod:`swarmnav.experiments.executor`).

    Raises:
        RuntimeError: when a run fails (its error chained), after the others finished.
    """
    keep = keep_results if callable(keep_results) else (lambda _: keep_results)
    # seed by seed, the variants taking turns: the first jobs, one per worker, then compile
    # different controllers side by side (a worker later loads the others' from numba's cache),
    # not the same one on every core at once
    from swarmnav.controllers import portable_name

    # a worker resolves the controller by a name that any process resolves (swarmnav.controllers.registry)
    portable = [replace(v, controller=portable_name(v.controller)) for v in variants]
    jobs = [(scenario, p, s, bool(keep(v))) for s in seeds for v, p in zip(variants, portable, strict=True)]
    done: list[RunSummary | None] = [None] * len(jobs)
    failed = None
    for count, outcome in enumerate(Executor(scheduler, workers).run(_one, jobs), start=1):
        if outcome.ok:
            done[outcome.index] = outcome.value
        elif failed is None:
            failed = outcome
        if progress is not None:
            progress(count, len(jobs))
    if failed is not None:
        _, variant, seed, _ = jobs[failed.index]
        raise RuntimeError(f"{variant.label}, seed {seed}: {failed.error}") from failed.error
    out: dict[str, list[RunSummary]] = {v.label: [] for v in variants}
    for (_, v, _, _), summary in zip(jobs, done, strict=True):
        out[v.label].append(summary)
    return out


def run_batch(
    scenario: Scenario,
    controllers: Sequence[str],
    seeds: Sequence[int],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
) -> dict[str, list[Result]]:
    """Every controller on every seed (:func:`run_variants` with each controller as it is);
    results in seed order, by controller."""
    runs = run_variants(scenario, [Variant(c, c) for c in controllers], seeds, workers, progress, scheduler=scheduler)
    return {c: [r.result for r in runs[c]] for c in controllers}


def followers(m: dict) -> list[dict]:
    """The ``per_drone`` entries of a run's metrics that have a leader to be measured against."""
    return [v for v in m["per_drone"].values() if v["sigma_before"] is not None]


def _mean_or_none(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


# what compare reports: (column, unit, value of one run); labels and units from the one table
def _run(key: str, scale: float = 1.0, unit: str | None = None) -> tuple[str, str, Callable]:
    m = measure(key)
    return m.label, m.unit if unit is None else unit, lambda r: None if r[key] is None else r[key] * scale


def _followers(key: str) -> tuple[str, str, Callable]:
    m = next(m for m in PER_DRONE if m.key == key)
    return m.label, m.unit, lambda r: _mean_or_none([f[key] for f in followers(r)])


MEASURES: list[tuple[str, str, Callable]] = [
    (measure("collisions").label, "", lambda m: m["obstacle_collisions"] + m["drone_collisions"]),
    (measure("arrived").label, "share", lambda m: m["arrived"] / max(1, m["drones"])),
    _run("min_obstacle_clearance_m"),
    _run("min_separation_m"),
    ("arrival time", "s", lambda m: m["time_to_destination_s"]),
    _run("formation_time_s"),
    _run("formation_kept_fraction"),
    _followers("sigma_before"),
    _followers("sigma_after"),
    _followers("mean_spacing_error_m"),
    _followers("mean_spacing_error_after_m"),
    ("path length", "m", lambda m: float(np.mean([v["path_length_m"] for v in m["per_drone"].values()]))),
    _run("energy_J", 1 / 1000.0, "kJ"),
    ("decision time", "us", lambda m: m["decision_us_mean"]),
]


@dataclass(frozen=True)
class Estimate:
    """Mean and 95 % interval half-width over the runs where the value exists (n of them)."""

    mean: float | None
    half_width: float | None
    n: int

    def text(self) -> str:
        if self.mean is None:
            return "—"
        if self.half_width is None:
            return f"{self.mean:.3g} (n={self.n})"
        return f"{self.mean:.3g} ± {self.half_width:.2g}" + ("" if self.n else "")


def estimate(values: Sequence[float | None]) -> Estimate:
    vals = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if vals.size == 0:
        return Estimate(None, None, 0)
    if vals.size == 1:
        return Estimate(float(vals[0]), None, 1)
    half = t95(vals.size - 1) * vals.std(ddof=1) / math.sqrt(vals.size)
    return Estimate(float(vals.mean()), float(half), int(vals.size))


def comparison_table(results: dict[str, list]) -> list[dict[str, object]]:
    """One row per measure, one column per controller (an :class:`Estimate` each), from runs that
    carry their ``metrics`` (results or summaries)."""
    rows = []
    for name, unit, value in MEASURES:
        row: dict[str, object] = {"measure": name, "unit": unit}
        for controller, runs in results.items():
            row[controller] = estimate([value(r.metrics) for r in runs])
        rows.append(row)
    return rows


def markdown_cell(text: object) -> str:
    """``text`` as a Markdown table cell: a ``|`` in it would end the cell."""
    return str(text).replace("|", "\\|")


def write_comparison(
    rows: list[dict[str, object]], controllers: Sequence[str], directory: Path, stem: str
) -> list[Path]:
    """``<stem>.csv`` (mean, half-width and n per controller) and ``<stem>.md``."""
    directory.mkdir(parents=True, exist_ok=True)
    csv_path = directory / f"{stem}.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["measure", "unit"] + [f"{c}_{k}" for c in controllers for k in ("mean", "ci95", "n")])
        for row in rows:
            cells = [row["measure"], row["unit"]]
            for c in controllers:
                e = row[c]
                cells += [
                    "" if e.mean is None else repr(e.mean),
                    "" if e.half_width is None else repr(e.half_width),
                    e.n,
                ]
            w.writerow(cells)
    md_path = directory / f"{stem}.md"
    lines = [
        "| measure | unit | " + " | ".join(controllers) + " |",
        "| --- | --- | " + " | ".join("---" for _ in controllers) + " |",
    ]
    for row in rows:
        cells = [markdown_cell(row["measure"]), markdown_cell(row["unit"])] + [row[c].text() for c in controllers]
        lines.append("| " + " | ".join(cells) + " |")
    md_path.write_text(
        "\n".join(lines) + "\n\n± is the 95 % confidence half-width of the mean over seeds (Student's t).\n"
    )
    return [csv_path, md_path]
