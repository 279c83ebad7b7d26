"""The ``swarmnav`` command line (SPEC §1). Exit status: 0 success, 2 bad input, 1 internal
error; a run stopped by a controller error exits 1, one interrupted by Ctrl-C exits 130, both
after writing what they had."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from swarmnav.scenarios.load import ScenarioError, builtin_names, load_scenario, read_raw, validate
from swarmnav.world import WorldError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Simulate drone swarms that keep a formation and avoid collisions, and measure them.",
)
out = Console()
err = Console(stderr=True)

SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="override a scenario field: KEY=VALUE, VALUE read as YAML"),
]


class BadInput(Exception):
    """Reported as ``error: ...`` lines with exit status 2."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines


def _check_out(directory: Path) -> Path:
    """Refuse an output folder that cannot be made or written, before anything runs (a run that
    only fails when it saves has been lost); returns it."""
    existing = directory
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing == directory and not directory.is_dir():
        raise BadInput([f"--out: {directory} exists and is not a folder"])
    if not existing.is_dir():
        raise BadInput([f"--out: {existing} is a file, so {directory} cannot be made"])
    if not os.access(existing, os.W_OK | os.X_OK):
        raise BadInput([f"--out: no permission to write in {existing}"])
    return directory


def _load(scenario: str, overrides: list[str] | None):
    try:
        return load_scenario(scenario, overrides or [])
    except ScenarioError as exc:
        raise BadInput([f"{scenario}: " + p if not p.startswith(str(scenario)) else p for p in exc.problems]) from None


class LazyProgress:
    """A progress bar that only appears once a run has taken more than ``delay`` seconds."""

    def __init__(self, label: str, delay: float = 2.0) -> None:
        self.label = label
        self.delay = delay
        self.start = time.perf_counter()
        self.bar: Progress | None = None
        self.task = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            if time.perf_counter() - self.start < self.delay or not err.is_terminal:
                return
            self.bar = Progress(
                TextColumn(self.label),
                BarColumn(),
                TextColumn("{task.completed}/{task.total} steps"),
                TimeRemainingColumn(),
                console=err,
                transient=True,
            )
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _summary(metrics: dict, directory: Path) -> Table:
    table = Table(
        title=f"{metrics['scenario']} · {metrics['controller']} · seed {metrics['seed']}",
        show_header=False,
    )
    table.add_column("metric")
    table.add_column("value", justify="right")

    def fmt(value, unit=""):
        if value is None:
            return "—"
        if isinstance(value, float):
            return f"{value:.3g}{unit}"
        return f"{value}{unit}"

    rows = [
        ("status", metrics["status"]),
        (
            "arrived",
            f"{metrics['arrived']}/{metrics['drones']}" + (" (all live)" if metrics["all_arrived"] else ""),
        ),
        ("time to destination", fmt(metrics["time_to_destination_s"], " s")),
        (
            "obstacle / drone collisions",
            f"{metrics['obstacle_collisions']} / {metrics['drone_collisions']}",
        ),
        ("min obstacle clearance", fmt(metrics["min_obstacle_clearance_m"], " m")),
        ("min separation", fmt(metrics["min_separation_m"], " m")),
        ("formation time", fmt(metrics["formation_time_s"], " s")),
        ("formation kept", fmt(metrics["formation_kept_fraction"])),
        ("energy", fmt(metrics["energy_J"] / 1000.0, " kJ")),
        (
            "steps (wall time)",
            f"{metrics['steps']} ({metrics['wall_time_s']:.2f} s"
            + (", interpreted)" if metrics.get("execution") == "interpreted" else ")"),
        ),
        (
            "decision mean / p99",
            f"{fmt(metrics['decision_us_mean'])} / {fmt(metrics['decision_us_p99'])} µs",
        ),
        ("outputs", str(directory)),
    ]
    if "error" in metrics:
        rows.insert(1, ("error", metrics["error"]))
    for key, value in rows:
        table.add_row(key, value)
    return table


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file or a built-in name")],
    controller: Annotated[str | None, typer.Option(help="controller name (default: the scenario's)")] = None,
    seed: Annotated[int | None, typer.Option(help="seed (default: the scenario's)")] = None,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output folder")] = None,
    set_: SetOption = None,
    record_every: Annotated[int | None, typer.Option(min=1, help="record every N steps")] = None,
    jit: Annotated[
        str,
        typer.Option(
            envvar="SWARMNAV_JIT",
            help="auto: a small run whose compiled code is not cached yet runs interpreted (same results) while "
            "it compiles in the background; always: compile first; never: interpreted",
        ),
    ] = "auto",
) -> None:
    """Simulate one scenario and write metrics.json, trajectory.parquet, scenario.yaml, events.jsonl."""
    from swarmnav.controllers import make_controller
    from swarmnav.engine import Simulation
    from swarmnav.tiers import JIT_MODES

    if jit not in JIT_MODES:
        raise BadInput([f"--jit: {jit!r} is not one of {', '.join(JIT_MODES)}"])
    scn = _load(scenario, set_)
    name = controller or scn.controller.name
    params = scn.controller.params if name == scn.controller.name else {}
    try:
        ctrl = make_controller(name, params)
    except ScenarioError as exc:
        raise BadInput(
            [p.replace("controller.name", "--controller") if controller else p for p in exc.problems]
        ) from None
    run_seed = scn.seed if seed is None else seed
    directory = _check_out(out_dir or Path("runs") / f"{scn.name}-{name}-{run_seed}")
    metrics = _run_interpreted(scn, name, ctrl.params.model_dump(mode="json"), run_seed, record_every, jit, directory)
    if metrics is None:
        from swarmnav import tiers

        if tiers.will_compile(name, scn.swarm.count):
            err.print(f"[dim]compiling the {name} kernels first (once per machine, about a minute)[/dim]")
        progress = LazyProgress(f"{scn.name} · {name}")
        try:
            result = Simulation(scn, ctrl, run_seed, record_every).run(progress)
        except WorldError as exc:
            raise BadInput([str(exc)]) from None
        finally:
            progress.close()
        result.save(directory)
        metrics = result.metrics
    out.print(_summary(metrics, directory))
    if metrics["status"] == "interrupted":
        err.print("[yellow]interrupted: the outputs hold what ran until then[/yellow]")
        raise typer.Exit(130)
    if metrics["status"] == "error":
        err.print(f"[red]error:[/red] {metrics.get('error')}")
        raise typer.Exit(1)


def _run_interpreted(scn, controller: str, params: dict, seed: int, record_every: int | None, jit: str,
                     directory: Path) -> dict | None:  # fmt: skip
    """Run interpreted into ``directory`` if ``--jit`` says so (see :mod:`swarmnav.tiers`) and
    return its metrics; None if the run is left to the caller to run compiled."""
    import json

    import yaml

    from swarmnav import tiers

    if not tiers.wants_interpreted(jit, controller, scn.swarm.count, scn.steps):
        return None
    text = yaml.safe_dump(scn.model_dump(mode="json"), sort_keys=False)
    if jit == "auto":
        started = tiers.start_compiling(text, controller, params, scn.swarm.count)
        what = "compiling" if started is not None else "an earlier run is still compiling"
        err.print(
            f"[dim]{what} the {controller} kernels in the background (once, about a minute); "
            "this run is interpreted meanwhile, with the same results[/dim]"
        )
    folder = directory.parent / f".{directory.name}.interpreting-{os.getpid()}"
    child = tiers.start_interpreted(folder, text, controller, params, seed, record_every)
    code = tiers.race(child, controller if jit == "auto" else None, scn.swarm.count)
    if code is None:
        tiers.discard(folder)
        return None  # the compiled code arrived first
    if code != 0 or not (folder / "metrics.json").exists():
        tiers.discard(folder)
        raise typer.Exit(code or 1)
    try:
        tiers.move_outputs(folder, directory)
    finally:
        tiers.discard(folder)
    return json.loads((directory / "metrics.json").read_text())


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    table = Table(show_header=True)
    table.add_column("name")
    table.add_column("description")
    for name in builtin_names():
        data = read_raw(name)
        table.add_row(name, str(data.get("description", "")))
    out.print(table)


@app.command(name="validate")
def validate_command(
    file: Annotated[str, typer.Argument(help="scenario YAML file (or built-in name)")],
) -> None:
    """Check a scenario file and say what is wrong, field by field."""
    try:
        scn = validate(read_raw(file))
    except ScenarioError as exc:
        raise BadInput([f"{file}: {p}" if not p.startswith(file) else p for p in exc.problems]) from None
    try:
        from swarmnav.world import build_world

        build_world(scn, scn.seed)
    except WorldError as exc:
        raise BadInput([f"{file}: {exc}"]) from None
    out.print(f"{file}: valid scenario '{scn.name}' ({scn.swarm.count} drones, {len(scn.obstacles)} obstacles)")


@app.command()
def plot(directory: Annotated[Path, typer.Argument(help="a run's output folder")]) -> None:
    """Draw fig4.png, fig5.png and map.png of a finished run into its folder."""
    from swarmnav.plots import plot_run

    missing = [
        f
        for f in ("metrics.json", "trajectory.parquet", "scenario.yaml", "events.jsonl")
        if not (directory / f).is_file()
    ]
    if missing:
        raise BadInput([f"{directory}: not a run folder (missing {', '.join(missing)})"])
    for path in plot_run(directory):
        out.print(f"wrote {path}")


def _comparison_console(rows, controllers, title: str) -> Table:
    table = Table(title=title)
    table.add_column("measure")
    table.add_column("unit")
    for c in controllers:
        table.add_column(c, justify="right")
    for row in rows:
        table.add_row(str(row["measure"]), str(row["unit"]), *[row[c].text() for c in controllers])
    return table


def _check_controllers(names: list[str]) -> None:
    from swarmnav.controllers import controller_names

    unknown = [n for n in names if n not in controller_names()]
    if unknown or not names:
        raise BadInput(
            [f"--controllers: unknown controller {n!r} (known: {', '.join(controller_names())})" for n in unknown]
            or ["--controllers: give at least one controller"]
        )


@app.command()
def compare(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file or a built-in name")],
    controllers: Annotated[str, typer.Option(help="comma-separated controller names")] = "coaware,forcefield",
    seeds: Annotated[int, typer.Option(min=1, help="number of seeds (0 .. K-1)")] = 10,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output folder")] = None,
    set_: SetOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
) -> None:
    """Run each controller on the same seeds; print and write compare.csv and compare.md."""
    from swarmnav.experiments import comparison_table, run_batch, write_comparison

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    _check_controllers(names)
    scn = _load(scenario, set_)
    directory = _check_out(out_dir or Path("runs") / f"compare-{scn.name}")
    with err.status(f"running {len(names)} controllers × {seeds} seeds"):
        results = run_batch(scn, names, list(range(seeds)), workers)
    rows = comparison_table(results)
    paths = write_comparison(rows, names, directory, "compare")
    out.print(_comparison_console(rows, names, f"{scn.name}: {', '.join(names)} on seeds 0..{seeds - 1}"))
    for path in paths:
        out.print(f"wrote {path}")


@app.command()
def paper(
    out_dir: Annotated[Path, typer.Option("--out", help="output folder")] = Path("runs/paper"),
    seeds: Annotated[int, typer.Option(min=2, help="number of seeds (0 .. K-1)")] = 10,
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
) -> None:
    """Reproduce the paper's experiment: Table 2, Figures 4-7 and report.md."""
    from swarmnav.experiments import (
        comparison_table,
        paper_figures,
        paper_report,
        run_batch,
        table2,
        write_comparison,
        write_table2,
    )

    scn = _load("paper", [])
    _check_out(out_dir)
    names = ["coaware", "forcefield"]
    t0 = time.perf_counter()
    with err.status(f"running the paper scenario: {len(names)} controllers × {seeds} seeds"):
        results = run_batch(scn, names, list(range(seeds)), workers)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows2 = table2(results)
    comparison = comparison_table(results)
    paths = write_table2(rows2, names, out_dir) + write_comparison(comparison, names, out_dir, "compare")
    paths += paper_figures(results, out_dir)
    report = out_dir / "report.md"
    report.write_text(paper_report(results, rows2, comparison))
    paths.append(report)
    out.print((out_dir / "table2.md").read_text())
    out.print(_comparison_console(comparison, names, f"paper: {', '.join(names)} on seeds 0..{seeds - 1}"))
    for path in paths:
        out.print(f"wrote {path}")
    out.print(f"done in {time.perf_counter() - t0:.1f} s")


@app.command()
def stress(
    trials: Annotated[int, typer.Option(min=1, help="number of random worlds")] = 50,
    noise: Annotated[float, typer.Option(min=0.0, help="range-sensor noise_std, m")] = 0.0,
    controller: Annotated[str, typer.Option(help="controller name")] = "coaware",
    first_seed: Annotated[int, typer.Option(help="seed of the first world")] = 0,
    out_dir: Annotated[Path, typer.Option("--out", help="where failing worlds are written")] = Path("runs/stress"),
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
) -> None:
    """Run random worlds in parallel and summarise; failing worlds are written out to replay."""
    import json

    from swarmnav.stress import run_stress

    _check_controllers([controller])
    _check_out(out_dir)
    with err.status(f"{trials} random worlds with {controller}"):
        summary, _ = run_stress(trials, noise, controller, first_seed, workers, out_dir)
    table = Table(title=f"stress: {controller}, noise_std {noise:g}, {trials} worlds", show_header=False)
    for key, value in summary.items():
        table.add_row(key, json.dumps(value) if isinstance(value, list) else str(value))
    out.print(table)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if summary["failing_seeds"]:
        out.print(f"failing worlds written to {out_dir / 'failing'}; replay one with swarmnav run <file>")


def main() -> None:
    """Entry point: runs the app and turns bad input into exit status 2 without a traceback."""
    try:
        code = app(standalone_mode=False)  # click returns typer.Exit's code here
    except BadInput as exc:
        for line in exc.lines:
            err.print(f"[red]error:[/red] {line}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        err.print("aborted")
        sys.exit(130)
    except KeyboardInterrupt:
        sys.exit(130)
    except Exception as exc:  # click usage errors carry their own exit code
        import click

        if isinstance(exc, click.ClickException):
            exc.show()
            sys.exit(exc.exit_code)
        raise
    sys.exit(code if isinstance(code, int) else 0)
