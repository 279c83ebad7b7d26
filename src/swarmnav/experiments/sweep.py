"""``swarmnav sweep``: a parameter grid × controllers × seeds, run through the executor
(:mod:`swarmnav.experiments.executor`), one row per run in ``results.parquet`` (docs/cluster.md).

A sweep is resumable: every finished run is appended to ``runs.jsonl`` in the output folder as
it completes, and a sweep started again over the same folder skips the runs already there (a
run's id is a digest of its scenario, overrides, controller and seed). A run that fails is
recorded with its error; it never costs the finished ones, and is tried again on the next start.
``results.parquet``, ``summary.md`` and the figures are written from ``runs.jsonl`` at the end,
also when the sweep is interrupted.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from swarmnav.core.interrupt import CtrlC
from swarmnav.experiments.batches import estimate, markdown_cell
from swarmnav.metrics.table import MACHINE, SWEEP_SUMMARY, measure
from swarmnav.scenarios.load import ScenarioError

# measures that differ between two runs of the same job (the machine's speed), left out when
# runs are compared
TIMING_COLUMNS = MACHINE
# the measures summary.md and the figures show: (metrics key, label, unit), from the one table
SUMMARY_MEASURES = tuple((key, measure(key).label, measure(key).unit) for key in SWEEP_SUMMARY)
STRESS = "stress"  # as the scenario: the random stress worlds, one per seed (swarmnav.experiments.stress)


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid KEY=V1,V2,...``: a dotted scenario key and its values (each read as YAML)."""

    key: str
    values: tuple


def _split_values(text: str) -> list[str]:
    """``1,2,[3, 4]`` → ``["1", "2", "[3, 4]"]``: commas inside brackets stay."""
    parts, depth, current = [], 0, []
    for char in text:
        if char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        if char == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
        else:
            current.append(char)
    parts.append("".join(current).strip())
    return parts


def parse_grid(items: Sequence[str]) -> list[GridAxis]:
    """Parse ``--grid`` options; raises ScenarioError naming the bad one."""
    axes, problems = [], []
    for item in items:
        key, sep, text = item.partition("=")
        values = _split_values(text) if sep else []
        if not sep or not key or not text or any(v == "" for v in values):
            problems.append(f"--grid {item}: expected KEY=V1,V2,...")
            continue
        if key in {a.key for a in axes}:
            problems.append(f"--grid {key}: given twice")
            continue
        axes.append(GridAxis(key, tuple(yaml.safe_load(v) for v in values)))
    if problems:
        raise ScenarioError(problems)
    return axes


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: what to run and where it sits in the grid."""

    run_id: str
    source: str  # a built-in name, a YAML path, or "stress"
    overrides: tuple[str, ...]
    controller: str
    seed: int
    point: tuple[tuple[str, object], ...] = field(default=())


def _override(key: str, value: object) -> str:
    return f"{key}={json.dumps(value)}"


def _run_id(source_text: str, overrides: Sequence[str], controller: str, seed: int) -> str:
    digest = hashlib.sha256(json.dumps([source_text, list(overrides), controller, seed]).encode()).hexdigest()
    return digest[:16]


def _source_text(source: str) -> str:
    """What identifies the scenario: its file's text (so that an edited file is a new sweep)."""
    if source == STRESS:
        return STRESS
    from swarmnav.scenarios.load import read_raw

    return json.dumps(read_raw(source), sort_keys=True, default=str)


def scenario_of(source: str, seed: int, controller: str, overrides: Sequence[str]):
    """The scenario of one run: ``source`` (or, for ``stress``, the seed's random world) with the
    controller and the overrides applied."""
    from swarmnav.scenarios.load import load_scenario

    if source == STRESS:
        from swarmnav.experiments.stress import random_world

        base = random_world(seed, 0.0, controller)
    else:
        base = load_scenario(source)
    switch = [f"controller.name={controller}"]
    if controller != base.controller.name:
        switch.append("controller.params={}")  # the file's parameters are its own controller's
    return load_scenario(base, switch + list(overrides))


def plan(source: str, grid: Sequence[GridAxis], controllers: Sequence[str], seeds: Sequence[int],
         base_overrides: Sequence[str] = ()) -> list[SweepRun]:  # fmt: skip
    """Every (grid point, controller, seed), each combination validated once before anything runs.

    Raises:
        ScenarioError: a grid point or controller that makes a bad scenario, named.
    """
    text = _source_text(source)
    runs, problems = [], []
    points = list(itertools.product(*[[(a.key, v) for v in a.values] for a in grid])) or [()]
    for point in points:
        overrides = tuple(base_overrides) + tuple(_override(k, v) for k, v in point)
        for controller in controllers:
            try:
                scenario_of(source, seeds[0], controller, overrides)
            except ScenarioError as exc:
                where = ", ".join(f"{k}={v}" for k, v in point) or "the scenario"
                problems += [f"{controller} at {where}: {p}" for p in exc.problems]
                continue
            for seed in seeds:
                runs.append(SweepRun(_run_id(text, overrides, controller, seed), source, overrides, controller, seed,
                                     tuple(point)))  # fmt: skip
    if problems:
        raise ScenarioError(problems)
    return runs


def execute(run: SweepRun) -> dict:
    """Run one job of a sweep (on whichever worker) and return its row."""
    from swarmnav.core.engine import simulate

    scenario = scenario_of(run.source, run.seed, run.controller, run.overrides)
    metrics = simulate(scenario, seed=run.seed).metrics
    return row_of(run, metrics)


def row_of(run: SweepRun, metrics: dict | None, error: str | None = None) -> dict:
    """A run's row: its id, controller, seed, grid values, every scalar metric, status, error."""
    row: dict[str, object] = {"run_id": run.run_id, "controller": run.controller, "seed": run.seed}
    row.update({k: v for k, v in run.point})
    if metrics is None:
        row.update({"status": "failed", "error": error})
        return row
    for key, value in metrics.items():
        if not isinstance(value, dict | list) and key not in ("controller", "seed"):
            row[key] = value
    row["collisions"] = metrics["obstacle_collisions"] + metrics["drone_collisions"]
    row["error"] = metrics.get("error")
    return row


@dataclass
class SweepOutcome:
    """What a sweep left in its folder."""

    rows: list[dict]  # in plan order, one per run that has a row
    ran: int  # runs run this time
    skipped: int  # runs already in runs.jsonl
    failed: int  # runs that failed (this time or before, and not run since)
    interrupted: bool
    files: list[Path]


def _journal(directory: Path) -> dict[str, dict]:
    """The rows in ``runs.jsonl`` by run id, the last of each (a torn last line is ignored)."""
    path = directory / "runs.jsonl"
    rows: dict[str, dict] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[row["run_id"]] = row
    return rows


def run_sweep(
    runs: Sequence[SweepRun],
    directory: Path,
    axes: Sequence[GridAxis],
    executor,
    progress: Callable[[int, int], None] | None = None,
) -> SweepOutcome:
    """Run the ``runs`` not yet in ``directory/runs.jsonl`` on ``executor``, appending each row as
    it completes; then write ``results.parquet``, ``summary.md`` and the figures."""
    done = _journal(directory)
    # a run not yet there, or one that failed, runs (again)
    todo = [r for r in runs if done.get(r.run_id, {}).get("status", "failed") == "failed"]
    skipped = len(runs) - len(todo)
    interrupted = False
    count = 0
    journal = None  # opened with the first result: a sweep that cannot start leaves nothing behind
    # Ctrl-C stops the batch between runs or inside one's step loop, never in the middle of an
    # import or a file being written (swarmnav.core.interrupt): what finished is always written out
    with CtrlC() as ctrl_c:
        try:
            for outcome in executor.run(execute, todo):
                run = todo[outcome.index]
                if outcome.ok:
                    row = outcome.value
                    if row.get("status") == "interrupted":  # Ctrl-C reached the run first: not a result
                        interrupted = True
                        break
                else:
                    row = row_of(run, None, f"{type(outcome.error).__name__}: {outcome.error}")
                if journal is None:
                    directory.mkdir(parents=True, exist_ok=True)
                    journal = (directory / "runs.jsonl").open("a")
                journal.write(json.dumps(row, allow_nan=False, default=_json_default) + "\n")
                journal.flush()
                done[run.run_id] = row
                count += 1
                if progress is not None:
                    progress(skipped + count, len(runs))
                if ctrl_c.pressed and count < len(todo):
                    interrupted = True
                    break
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if journal is not None:
                journal.close()
        directory.mkdir(parents=True, exist_ok=True)
        rows = [done[r.run_id] for r in runs if r.run_id in done]
        files = write_results(rows, directory, axes)
    failed = sum(row.get("status") == "failed" for row in rows)
    return SweepOutcome(rows, count, skipped, failed, interrupted, files)


def keys_that_changed_nothing(rows: list[dict], axes: Sequence[GridAxis]) -> list[tuple[str, str]]:
    """The (key, controller) pairs where every value of the swept key gave the same runs: for each
    seed and each point of the other axes, every measure equal. Such a key is one the controller
    does not read (or reads only where these worlds never go), which a reader should be told."""
    found = []
    for axis in axes:
        if len({json.dumps(v, sort_keys=True, default=str) for v in axis.values}) < 2:
            continue
        others = [a.key for a in axes if a.key != axis.key]
        for controller in dict.fromkeys(row["controller"] for row in rows):
            groups: dict[tuple, list[dict]] = {}
            for row in rows:
                if row["controller"] == controller and row.get("status") != "failed":
                    where = (row["seed"], *(json.dumps(row.get(k), default=str) for k in others))
                    groups.setdefault(where, []).append(row)
            compared = [g for g in groups.values() if len(g) > 1]
            if compared and all(_same_flight(g, axis.key) for g in compared):
                found.append((axis.key, controller))
    return found


def _same_flight(rows: list[dict], key: str) -> bool:
    def measures(row: dict) -> dict:
        return {k: v for k, v in row.items() if k not in TIMING_COLUMNS and k not in (key, "run_id")}

    first = measures(rows[0])
    return all(measures(row) == first for row in rows[1:])


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    raise TypeError(f"not JSON: {value!r}")


def write_results(rows: list[dict], directory: Path, axes: Sequence[GridAxis]) -> list[Path]:
    """``results.parquet`` (one row per run), ``summary.md`` and ``sweep-<measure>.png``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from swarmnav.core.result import _publish

    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    table = pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows]) if rows else pa.table({})
    target = directory / "results.parquet"
    tmp = directory / ".results.parquet.tmp"
    pq.write_table(table, tmp)
    _publish(str(tmp), target)
    summary = directory / "summary.md"
    summary.write_text(summary_markdown(rows, axes))
    return [target, summary] + figures(rows, directory, axes)


def _points(rows: list[dict], axes: Sequence[GridAxis]) -> dict[tuple, dict[str, list[dict]]]:
    by: dict[tuple, dict[str, list[dict]]] = {}
    for row in rows:
        point = tuple(row.get(a.key) for a in axes)
        by.setdefault(point, {}).setdefault(row["controller"], []).append(row)
    return by


def summary_markdown(rows: list[dict], axes: Sequence[GridAxis]) -> str:
    keys = [a.key for a in axes]
    head = ["controller", *keys, "runs", "failed", *[f"{label} ({unit})" if unit else label
                                                      for _, label, unit in SUMMARY_MEASURES]]  # fmt: skip
    lines = ["| " + " | ".join(markdown_cell(h) for h in head) + " |", "|" + " --- |" * len(head)]
    for point, by_controller in _points(rows, axes).items():
        for controller, runs in by_controller.items():
            ok = [r for r in runs if r.get("status") != "failed"]
            cells = [controller, *[json.dumps(v) for v in point], str(len(runs)), str(len(runs) - len(ok))]
            for key, _, _ in SUMMARY_MEASURES:
                values = [float(r[key]) if r.get(key) is not None else None for r in ok]
                cells.append(estimate(values).text())
            lines.append("| " + " | ".join(markdown_cell(c) for c in cells) + " |")
    return (
        "# Sweep\n\n"
        + "\n".join(lines)
        + "\n\nEach cell: mean ± 95 % confidence half-width over the seeds (Student's t); a failed run is counted "
        "in `failed` and left out of the means. Every run is a row of `results.parquet`.\n"
    )


def figures(rows: list[dict], directory: Path, axes: Sequence[GridAxis]) -> list[Path]:
    """One figure per measure against the first grid key: a line per controller (and per value of
    the other keys), mean ± 95 % CI."""
    if not axes or not rows:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = axes[0]
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in first.values)
    positions = {json.dumps(v): (float(v) if numeric else k) for k, v in enumerate(first.values)}
    paths = []
    for key, label, unit in SUMMARY_MEASURES:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        lines: dict[tuple, list[tuple[float, object]]] = {}
        for point, by_controller in _points(rows, axes).items():
            for controller, runs in by_controller.items():
                values = [float(r[key]) for r in runs if r.get("status") != "failed" and r.get(key) is not None]
                x = positions[json.dumps(point[0])]
                lines.setdefault((controller, *point[1:]), []).append((x, estimate(values)))
        for name, series in lines.items():
            series.sort(key=lambda p: p[0])
            xs = [x for x, e in series if e.mean is not None]
            ys = [e.mean for _, e in series if e.mean is not None]
            errors = [e.half_width or 0.0 for _, e in series if e.mean is not None]
            rest = ", ".join(f"{a.key}={v}" for a, v in zip(axes[1:], name[1:], strict=True))
            ax.errorbar(xs, ys, yerr=errors, marker="o", capsize=3, label=name[0] + (f" ({rest})" if rest else ""))
        if not numeric:
            ax.set_xticks(range(len(first.values)), [str(v) for v in first.values])
        ax.set_xlabel(first.key)
        ax.set_ylabel(f"{label} ({unit})" if unit else label)
        ax.set_title(f"{label} against {first.key}: mean ± 95 % CI over seeds")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = directory / f"sweep-{key}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
