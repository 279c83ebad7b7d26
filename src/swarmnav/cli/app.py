"""The ``swarmnav`` command line (docs/commands.md). Exit status: 0 success, 2 bad input (a usage
error, a scenario that does not validate, an unknown name, an output folder that cannot be
made), 1 internal error; a run stopped by a controller error exits 1, one interrupted by Ctrl-C
exits 130, both after writing what they had."""

from __future__ import annotations

import faulthandler
import hashlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated

import typer
import yaml
from rich.table import Table

from swarmnav.cli.console import Progress, err, out, print_errors, stage
from swarmnav.core.world import WorldError
from swarmnav.errors import ScenarioError
from swarmnav.experiments.executor import check_scheduler
from swarmnav.scenarios.load import builtin_names, load_scenario, read_raw, validate

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Simulate drone swarms that keep a formation and avoid collisions, and measure them.",
)

SchedulerOption = Annotated[
    str | None,
    typer.Option(
        metavar="tcp://HOST:PORT",
        help="run on the Dask cluster whose scheduler is at this address (default: this machine)",
    ),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="KEY=VALUE",
        help="override a scenario field by its dotted path, VALUE read as YAML "
        "(--set swarm.count=12 --set 'destination=[600, 100]'); repeat it for several",
    ),
]


def _controller_help(prefix: str) -> str:
    from swarmnav.controllers import controller_names

    return f"{prefix}; one of {', '.join(controller_names())}"


class BadInput(Exception):
    """Reported as ``error: ...`` lines with exit status 2."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines


def _version(value: bool) -> None:
    if value:
        from swarmnav import __version__

        out.print(f"swarmnav {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="print the version and exit")
    ] = False,
) -> None:
    """Simulate drone swarms that keep a formation and avoid collisions, and measure them."""


def _check_out(directory: Path) -> Path:
    """Refuse an output folder that cannot be made or written, before anything runs (a run that
    only fails when it saves has been lost); returns it. Nothing is created: a trial folder is
    made and removed in the nearest folder that exists."""
    existing = directory
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing == directory and not directory.is_dir():
        raise BadInput([f"--out: {directory} exists and is not a folder"])
    if not existing.is_dir():
        raise BadInput([f"--out: {existing} is a file, so {directory} cannot be made"])
    try:
        os.rmdir(tempfile.mkdtemp(dir=existing, prefix=".swarmnav-check-"))
    except OSError as exc:
        raise BadInput([f"--out: {directory} cannot be made: cannot write in {existing} ({exc.strerror})"]) from None
    return directory


def _check_replace(directory: Path, scenario_yaml: str, overwrite: bool) -> None:
    """Refuse to replace a run of another scenario, controller or seed in ``directory`` unless
    ``--overwrite`` (the same run again is replaced: it gives the same files)."""
    old = directory / "scenario.yaml"
    if overwrite or not old.is_file():
        return
    if old.read_text() != scenario_yaml:
        raise BadInput(
            [
                f"--out: {directory} holds another run (its scenario.yaml differs); "
                "pass --overwrite to replace it, or give another --out"
            ]
        )


def default_run_folder(scenario: str, controller: str, seed: int, overrides: list[str] | None) -> Path:
    """``runs/<scenario>-<controller>-<seed>``, and with ``--set`` overrides a short digest of
    them (``runs/fleet-coaware-1-set-3f9a2c1b``), so that differently sized runs do not land in
    one folder."""
    name = f"{scenario}-{controller}-{seed}"
    if overrides:
        digest = hashlib.sha256("\n".join(overrides).encode()).hexdigest()[:8]
        name += f"-set-{digest}"
    return Path("runs") / name


def _load(scenario: str, overrides: list[str] | None):
    try:
        return load_scenario(scenario, overrides or [])
    except ScenarioError as exc:
        raise BadInput([f"{scenario}: " + p if not p.startswith(str(scenario)) else p for p in exc.problems]) from None


def _summary(metrics: dict, jit: str = "auto") -> Table:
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

    interpreted = metrics.get("execution") == "interpreted"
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
        ("steps (wall time)", f"{metrics['steps']} ({metrics['wall_time_s']:.2f} s)"),
        ("execution", _execution(interpreted, jit)),
        (
            "decision mean / p99",
            f"{fmt(metrics['decision_us_mean'])} / {fmt(metrics['decision_us_p99'])} µs",
        ),
    ]
    if "error" in metrics:
        rows.insert(1, ("error", metrics["error"]))
    for key, value in rows:
        table.add_row(key, value)
    return table


def _execution(interpreted: bool, jit: str) -> str:
    if not interpreted:
        return "compiled"
    # under --jit auto an interpreted run is the head start of a compilation still going on
    return "interpreted (kernels compiling in the background)" if jit == "auto" else "interpreted"


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file or a built-in name")],
    controller: Annotated[
        str | None, typer.Option(help=_controller_help("the controller (default: the scenario's)"))
    ] = None,
    seed: Annotated[int | None, typer.Option(min=0, help="seed (default: the scenario's)")] = None,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="output folder (default: runs/<scenario>-<controller>-<seed>[-set-<digest>])"),
    ] = None,
    set_: SetOption = None,
    record_every: Annotated[int | None, typer.Option(min=1, help="record every N steps")] = None,
    overwrite: Annotated[bool, typer.Option(help="replace a run of another scenario already in --out")] = False,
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
    from swarmnav.cli.tiers import JIT_MODES
    from swarmnav.controllers import make_controller
    from swarmnav.core.engine import Simulation, refuse_beyond_memory
    from swarmnav.core.result import scenario_text

    if jit not in JIT_MODES:
        raise BadInput([f"--jit: {jit!r} is not one of {', '.join(JIT_MODES)}"])
    # --controller is --set controller.name, first: the scenario's parameters then stay with its
    # own controller, and those of --set controller.params.KEY go to this one (swarmnav.scenarios.load)
    try:
        scn = _load(scenario, ([f"controller.name={controller}"] if controller else []) + (set_ or []))
    except BadInput as exc:
        raise BadInput([p.replace("controller.name:", "--controller:") if controller else p
                        for p in exc.lines]) from None  # fmt: skip
    name = scn.controller.name
    ctrl = make_controller(name, scn.controller.params)
    try:
        refuse_beyond_memory(scn, record_every)
    except WorldError as exc:
        raise BadInput([str(exc)]) from None
    run_seed = scn.seed if seed is None else seed
    directory = _check_out(out_dir or default_run_folder(scn.name, _folder_name(name), run_seed, set_))
    ran = scn.model_copy(update={"seed": run_seed}, deep=True)
    ran.controller = type(ran.controller)(name=name, params=ctrl.params.model_dump(mode="json"))
    _check_replace(directory, scenario_text(ran), overwrite)
    metrics = _run_interpreted(scn, name, ctrl.params.model_dump(mode="json"), run_seed, record_every, jit, directory)
    if metrics is None:
        from swarmnav.core.jitcache import will_compile

        if will_compile(name, scn.swarm.count):
            stage(f"compiling the {name} kernels first (once per machine, about a minute)")
        try:
            # the progress ends as the run did: interrupted (Ctrl-C caught by the run, or not), or finished
            with Progress(f"{scn.name} · {name}", scn.steps, "steps") as progress:
                result = Simulation(scn, ctrl, run_seed, record_every).run(progress.update)
                stopped = result.metrics["status"] == "interrupted"
                progress.finish("" if stopped else _ended_early(progress, scn), interrupted=stopped)
        except WorldError as exc:
            raise BadInput([str(exc)]) from None
        result.save(directory)
        metrics = result.metrics
    out.print(_summary(metrics, jit))
    out.print(f"outputs: {directory}", highlight=False, soft_wrap=True)
    if metrics["status"] == "interrupted":
        err.print("[yellow]interrupted: the outputs hold what ran until then[/yellow]")
        raise typer.Exit(130)
    if metrics["status"] == "error":
        print_errors([str(metrics.get("error"))])
        raise typer.Exit(1)


def _folder_name(controller: str) -> str:
    """A controller name fit for a folder name (``path/to/mine.py:Mine`` becomes ``mine.py-Mine``)."""
    return controller.rpartition("/")[2].replace(":", "-")


def _ended_early(progress: Progress, scn) -> str:
    if 0 < progress.done < scn.steps:
        return f"ended at step {progress.done:,} of at most {scn.steps:,}: every live drone arrived, or it stopped"
    return ""


def _run_interpreted(scn, controller: str, params: dict, seed: int, record_every: int | None, jit: str,
                     directory: Path) -> dict | None:  # fmt: skip
    """Run interpreted into ``directory`` if ``--jit`` says so (see :mod:`swarmnav.cli.tiers`) and
    return its metrics; None if the run is left to the caller to run compiled."""
    from swarmnav.cli import tiers

    if not tiers.wants_interpreted(jit, controller, scn.swarm.count, scn.steps):
        return None
    text = yaml.safe_dump(scn.model_dump(mode="json"), sort_keys=False)
    if jit == "auto":
        started = tiers.start_compiling(text, controller, params, scn.swarm.count)
        what = "compiling" if started is not None else "an earlier run is still compiling"
        stage(
            f"{what} the {controller} kernels in the background (once per machine, about a minute); "
            "this run is interpreted meanwhile, with the same results"
        )
    folder = directory.parent / f".{directory.name}.interpreting-{os.getpid()}"
    child = tiers.start_interpreted(folder, text, controller, params, seed, record_every)
    code = tiers.race(child, controller if jit == "auto" else None, scn.swarm.count)
    if code is None:
        tiers.discard(folder)
        stage(f"the {controller} kernels are compiled: the run goes on compiled")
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


def _obstacles_in_words(scn) -> str:
    words = f"{len(scn.obstacles)} obstacle{'s' if len(scn.obstacles) != 1 else ''}"
    field = scn.obstacle_field
    if field is not None and field.count:
        words += f" and a field of {field.count} random circles"
    return words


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
        from swarmnav.core.world import build_world

        build_world(scn, scn.seed)
    except WorldError as exc:
        raise BadInput([f"{file}: {exc}"]) from None
    out.print(f"{file}: valid scenario '{scn.name}' ({scn.swarm.count} drones, {_obstacles_in_words(scn)})")


def _check_run_folder(directory: Path) -> None:
    missing = [
        f
        for f in ("metrics.json", "trajectory.parquet", "scenario.yaml", "events.jsonl")
        if not (directory / f).is_file()
    ]
    if missing:
        raise BadInput([f"{directory}: not a run folder (missing {', '.join(missing)})"])


def _check_out_file(path: Path, option: str = "--out") -> None:
    """An output file's folder must exist and be writable (nothing is made or lost for bad input)."""
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise BadInput([f"{option}: {path} is a folder; give a file name"])
    if not folder.is_dir():
        raise BadInput([f"{option}: {folder} is not a folder"])
    if not os.access(folder, os.W_OK):
        raise BadInput([f"{option}: cannot write in {folder}"])


@app.command()
def plot(directory: Annotated[Path, typer.Argument(help="a run's output folder")]) -> None:
    """Draw fig4.png, fig5.png and map.png of a finished run into its folder."""
    from swarmnav.outputs.plots import plot_run

    _check_run_folder(directory)
    for path in plot_run(directory):
        out.print(f"wrote {path}")


@app.command()
def replay(
    directory: Annotated[Path, typer.Argument(help="a run's output folder")],
    out_file: Annotated[Path | None, typer.Option("--out", help="the page to write (default: DIR/replay.html)")] = None,
) -> None:
    """Write DIR/replay.html: the run played in the browser, one self-contained file (open it
    at a moment with #t=SECONDS&drone=K)."""
    from swarmnav.outputs.replay import write_replay

    _check_run_folder(directory)
    target = out_file if out_file is not None else directory / "replay.html"
    _check_out_file(target)
    path = write_replay(directory, target)
    out.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


@app.command()
def animate(
    directory: Annotated[Path, typer.Argument(help="a run's output folder")],
    file_format: Annotated[str, typer.Option("--format", help="gif or mp4")] = "gif",
    fps: Annotated[int, typer.Option(min=1, max=60, help="frames per second of the animation")] = 20,
    speed: Annotated[float, typer.Option(min=0.01, help="simulated seconds per second of animation")] = 8.0,
    out_file: Annotated[
        Path | None, typer.Option("--out", help="the file to write (default: DIR/animation.gif or .mp4)")
    ] = None,
) -> None:
    """Write an animation of the run's map view (GIF, or MP4 with the ffmpeg that
    imageio-ffmpeg ships)."""
    from swarmnav.outputs.animation import FORMATS, animate_run

    if file_format not in FORMATS:
        raise BadInput([f"--format: {file_format!r} is not one of {', '.join(FORMATS)}"])
    _check_run_folder(directory)
    target = out_file if out_file is not None else directory / f"animation.{file_format}"
    _check_out_file(target)
    with Progress("animate", 1, "frames", delay=0.5) as progress:
        path = animate_run(directory, target, file_format, fps, speed, progress.update)
    out.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


def _comparison_console(rows, controllers, title: str) -> Table:
    table = Table(title=title, caption="mean ± 95 % confidence half-width over seeds (Student's t)")
    table.add_column("measure")
    table.add_column("unit")
    for c in controllers:
        table.add_column(c, justify="right")
    for row in rows:
        table.add_row(str(row["measure"]), str(row["unit"]), *[row[c].text() for c in controllers])
    return table


def _table2_console(rows, controllers) -> Table:
    table = Table(title="Table 2: σ1 and σ2 (m)", caption="ours: mean ± standard deviation over seeds")
    table.add_column("UAV")
    table.add_column("paper σ1", justify="right")
    table.add_column("paper σ2", justify="right")
    for c in controllers:
        table.add_column(f"{c} σ1", justify="right")
        table.add_column(f"{c} σ2", justify="right")
    from swarmnav.experiments.paper import table2_cell

    for row in rows:
        cells = [str(row["drone"]), f"{row['paper_sigma1']:.2f}", f"{row['paper_sigma2']:.2f}"]
        for c in controllers:
            cells += [table2_cell(row, c, "sigma1"), table2_cell(row, c, "sigma2")]
        table.add_row(*cells)
    return table


def _check_controllers(names: list[str], option: str = "--controllers") -> None:
    """Refuse a controller that does not resolve (swarmnav.controllers.registry), saying why."""
    from swarmnav.controllers import UnknownController, controller_class

    problems = []
    for name in names:
        try:
            controller_class(name)
        except UnknownController as exc:
            problems.append(f"{option}: {exc}")
    if problems or not names:
        raise BadInput(problems or [f"{option}: give at least one controller"])


def _batch(scn, names: list[str], seeds: list[int], workers: int | None, label: str, scheduler: str | None = None):
    from swarmnav.experiments.batches import run_batch

    runs = len(names) * len(seeds)
    stage(f"{label}: {len(names)} controller{'s' * (len(names) > 1)} × {len(seeds)} seeds, {runs} runs"
          + _where(runs, workers, scheduler))  # fmt: skip
    _say_compiling(names, scn.swarm.count)
    with Progress(label, runs, "runs", delay=0.0) as progress:
        return run_batch(scn, names, seeds, workers, progress=progress.update, scheduler=scheduler)


def _say_compiling(names: list[str], drones: int) -> None:
    """Say so when the first runs will compile, which on a new machine takes minutes."""
    from swarmnav.core.jitcache import will_compile

    first = [n for n in names if will_compile(n, drones)]
    if first:
        stage(f"compiling the kernels of {', '.join(first)} first (once per machine, about a minute each; the "
              "workers compile side by side)")  # fmt: skip


def _where(jobs: int, workers: int | None, scheduler: str | None) -> str:
    from swarmnav.experiments.executor import Executor

    where = Executor(scheduler, workers).where(jobs)
    processes = min(workers or os.cpu_count() or 1, jobs)
    return {"scheduler": f", on the Dask cluster at {scheduler}", "local-cluster": ", on a local Dask cluster",
            "process-pool": f", on {processes} worker processes"}.get(where, "")  # fmt: skip


@app.command()
def compare(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file or a built-in name")],
    controllers: Annotated[str, typer.Option(help=_controller_help("comma-separated controller names"))] = (
        "coaware,forcefield"
    ),
    seeds: Annotated[int, typer.Option(min=1, help="number of seeds (0 .. K-1)")] = 10,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output folder")] = None,
    set_: SetOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Run each controller on the same seeds; print and write compare.csv and compare.md."""
    from swarmnav.experiments.batches import comparison_table, write_comparison

    names = [c.strip() for c in controllers.split(",") if c.strip()]
    _check_controllers(names)
    scn = _load(scenario, set_)
    _scheduler_errors(lambda: check_scheduler(scheduler))
    directory = _check_out(out_dir or Path("runs") / f"compare-{scn.name}")
    results = _batch(scn, names, list(range(seeds)), workers, f"compare {scn.name}", scheduler)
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
    ablation: Annotated[bool, typer.Option(help="also run coaware with each of its extras off (the ablation)")] = True,
    scheduler: SchedulerOption = None,
) -> None:
    """Reproduce the paper's experiment: coaware, coaware-literal and forcefield on the same seeds,
    the ablation of coaware's extras, Table 2, Figures 4-8 and report.md."""
    from swarmnav.experiments.batches import comparison_table, write_comparison
    from swarmnav.experiments.paper import (
        CONTROLLERS,
        ablation_rows,
        ablation_variants,
        paper_figures,
        paper_report,
        run_paper,
        table2,
        write_ablation,
        write_replays,
        write_table2,
    )

    _scheduler_errors(lambda: check_scheduler(scheduler))
    _check_out(out_dir)
    names = list(CONTROLLERS)
    t0 = time.perf_counter()
    variants = len(names) + (len(ablation_variants()) if ablation else 0)
    runs = variants * seeds
    stage(f"paper: {len(names)} controllers" + (f" and {variants - len(names)} ablation variants" if ablation else "")
          + f" × {seeds} seeds, {runs} runs" + _where(runs, workers, scheduler))  # fmt: skip
    _say_compiling(names, _load("paper", None).swarm.count)
    with Progress("paper", runs, "runs", delay=0.0) as progress:
        experiment = run_paper(range(seeds), workers, progress.update, ablation, scheduler)
    out_dir.mkdir(parents=True, exist_ok=True)
    stage("writing the tables, figures and report")
    rows2 = table2(experiment.controllers)
    comparison = comparison_table(experiment.controllers)
    paths = write_table2(rows2, names, out_dir, seeds) + write_comparison(comparison, names, out_dir, "compare")
    rows_ablation = ablation_rows(experiment) if ablation else ablation_rows(experiment)[:1]
    paths += write_ablation(rows_ablation, out_dir, seeds)
    paths += paper_figures(experiment, out_dir)
    pages = write_replays(experiment, out_dir)
    paths += list(pages.values())
    report = out_dir / "report.md"
    relative = {c: p.relative_to(out_dir) for c, p in pages.items()}
    report.write_text(paper_report(experiment, rows2, rows_ablation, relative))
    paths.append(report)
    out.print(_table2_console(rows2, names))
    out.print(_comparison_console(comparison, names, f"paper: {', '.join(names)} on seeds 0..{seeds - 1}"))
    for path in paths:
        out.print(f"wrote {path}")
    out.print(f"done in {time.perf_counter() - t0:.1f} s; the report is {report}")


@app.command()
def stress(
    trials: Annotated[int, typer.Option(min=1, help="number of random worlds")] = 50,
    noise: Annotated[float, typer.Option(min=0.0, help="range-sensor noise_std, m")] = 0.0,
    controller: Annotated[str, typer.Option(help=_controller_help("the controller"))] = "coaware",
    first_seed: Annotated[int, typer.Option(min=0, help="seed of the first world")] = 0,
    out_dir: Annotated[Path, typer.Option("--out", help="where failing worlds are written")] = Path("runs/stress"),
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
    scheduler: SchedulerOption = None,
    set_: SetOption = None,
) -> None:
    """Run random worlds in parallel and summarise; failing worlds are written out to replay.
    --set applies to every world (--set controller.params.turn_guard=false)."""
    from swarmnav.experiments.stress import run_stress, stress_world, write_trials

    _check_controllers([controller], "--controller")
    _bad_input_from(lambda: stress_world(first_seed, noise, controller, set_ or []))
    _scheduler_errors(lambda: check_scheduler(scheduler))
    _check_out(out_dir)
    stage(f"stress: {trials} random worlds with {controller}" + _where(trials, workers, scheduler))
    with Progress("stress", trials, "worlds", delay=0.0) as progress:
        summary, results = run_stress(trials, noise, controller, first_seed, workers, out_dir, progress.update,
                                      scheduler, overrides=set_ or [])  # fmt: skip
    table = Table(title=f"stress: {controller}, noise_std {noise:g}, {trials} worlds", show_header=False)
    for key, value in summary.items():
        table.add_row(key, json.dumps(value) if isinstance(value, list) else str(value))
    out.print(table)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_trials(results, out_dir / "trials.csv")
    if summary["failing_seeds"]:
        out.print(f"failing worlds written to {out_dir / 'failing'}; replay one with swarmnav run <file>")


@app.command()
def sweep(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file, a built-in name, or 'stress' (random worlds)")],
    grid: Annotated[
        list[str] | None,
        typer.Option(metavar="KEY=V1,V2,...", help="a scenario key and its values (each read as YAML); repeat it"),
    ] = None,
    controllers: Annotated[str | None, typer.Option(help=_controller_help("comma-separated controller names"))] = None,
    seeds: Annotated[int, typer.Option(min=1, help="number of seeds (0 .. K-1)")] = 5,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output folder (runs again resume)")] = None,
    set_: SetOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Run the grid × controllers × seeds; results.parquet (one row per run), summary.md and a
    figure per measure. Resumable: runs already in --out are skipped."""
    from swarmnav.controllers import portable_name
    from swarmnav.experiments.executor import Executor
    from swarmnav.experiments.sweep import STRESS, keys_that_changed_nothing, parse_grid, plan, run_sweep

    axes = _bad_input_from(lambda: parse_grid(grid or []))
    if scenario != STRESS:
        scn = _load(scenario, set_)
        name = scn.name
        default_controllers = scn.controller.name
    else:
        name, default_controllers = "stress", "coaware"
    names = [c.strip() for c in (controllers or default_controllers).split(",") if c.strip()]
    _check_controllers(names)
    names = [portable_name(n) for n in names]  # a file named relative to here, absolute for the workers
    _scheduler_errors(lambda: check_scheduler(scheduler))
    directory = _check_out(out_dir or Path("runs") / f"sweep-{name}")
    runs = _bad_input_from(lambda: plan(scenario, axes, names, list(range(seeds)), set_ or []))
    stage(f"sweep {name}: {len(runs) // (len(names) * seeds)} grid points × {len(names)} controllers × {seeds} "
          f"seeds, {len(runs)} runs" + _where(len(runs), workers, scheduler))  # fmt: skip
    with Progress(f"sweep {name}", len(runs), "runs", delay=0.0) as progress:
        result = _scheduler_errors(lambda: run_sweep(runs, directory, axes, Executor(scheduler, workers),
                                                     progress.update))  # fmt: skip
    out.print(f"{result.ran} runs ran, {result.skipped} were already in {directory}, {result.failed} failed")
    for key, controller in keys_that_changed_nothing(result.rows, axes):
        err.print(f"[yellow]warning:[/yellow] {key}: every value gave {controller} the same runs (it does not "
                  "read this key, or not in these worlds)", highlight=False, soft_wrap=True)  # fmt: skip
    for path in result.files:
        out.print(f"wrote {path}")
    if result.interrupted:
        err.print(f"interrupted: {len(result.rows)} of {len(runs)} runs kept; run the same command again to resume")
        sys.exit(130)


@app.command()
def leaderboard(
    scenarios: Annotated[
        list[str] | None, typer.Argument(help="scenarios (default: the built-ins but fleet, and 'stress' worlds)")
    ] = None,
    controllers: Annotated[str | None, typer.Option(help=_controller_help("comma-separated controller names"))] = None,
    seeds: Annotated[int, typer.Option(min=1, help="seeds of every scenario (0 .. K-1)")] = 5,
    out_dir: Annotated[Path, typer.Option("--out", help="output folder (runs again resume)")] = Path(
        "runs/leaderboard"
    ),
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
    scheduler: SchedulerOption = None,
    sets: Annotated[list[str] | None, typer.Option("--set", help="override every scenario's field, as for run")] = None,
    wind: Annotated[str | None, typer.Option(help="wind speeds, m/s, comma-separated: one leaderboard each, in "
                                             "OUT/wind-W, a steady wind across the way with moderate gusts "
                                             "(0: calm)")] = None,
) -> None:
    """Every controller on every scenario and seed, ranked safety first: leaderboard.md,
    leaderboard.csv, leaderboard.png and results.parquet (one row per run)."""
    from swarmnav.controllers import leaderboard_names, portable_name
    from swarmnav.experiments.executor import Executor
    from swarmnav.experiments.leaderboard import (
        DEFAULT_SCENARIOS,
        leaderboard_plan,
        tag_rows,
        wind_overrides,
        write_leaderboard,
    )
    from swarmnav.experiments.sweep import STRESS, run_sweep

    names = [c.strip() for c in (controllers or ",".join(leaderboard_names())).split(",") if c.strip()]
    _check_controllers(names)
    names = [portable_name(n) for n in names]
    chosen = list(scenarios or DEFAULT_SCENARIOS)
    for s in chosen:
        if s != STRESS:
            _load(s, None)
    _scheduler_errors(lambda: check_scheduler(scheduler))
    directory = _check_out(out_dir)
    speeds = _bad_input_from(lambda: _wind_speeds(wind)) if wind is not None else [None]
    for speed in speeds:
        overrides = list(sets or []) + (wind_overrides(speed) if speed is not None else [])
        where = directory if speed is None else directory / f"wind-{speed:g}"
        where.mkdir(parents=True, exist_ok=True)
        runs = _bad_input_from(lambda o=overrides: leaderboard_plan(chosen, names, list(range(seeds)), o))
        stage(f"leaderboard{'' if speed is None else f' in {speed:g} m/s of wind'}: {len(names)} controllers × "
              f"{len(chosen)} scenarios × {seeds} seeds, {len(runs)} runs" + _where(len(runs), workers, scheduler))
        with Progress("leaderboard", len(runs), "runs", delay=0.0) as progress:
            result = _scheduler_errors(lambda r=runs, w=where: run_sweep(r, w, [], Executor(scheduler, workers),
                                                                         progress.update))  # fmt: skip
        by_id = {r["run_id"]: r for r in result.rows}
        kept = [(by_id[r.run_id], r) for r in runs if r.run_id in by_id]
        rows = tag_rows([row for row, _ in kept], [run for _, run in kept])
        paths = write_leaderboard(rows, names, chosen, seeds, where)
        out.print((where / "leaderboard.md").read_text().split("\n\nPer scenario")[0])
        for path in [*paths, where / "results.parquet"]:
            out.print(f"wrote {path}")
        if result.interrupted:
            err.print(f"interrupted: {len(result.rows)} of {len(runs)} runs kept; run the same command again to "
                      "resume")  # fmt: skip
            sys.exit(130)


def _wind_speeds(text: str) -> list[float]:
    """``--wind 0,5,10`` as speeds (m/s); bad input names the option."""
    try:
        speeds = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BadInput([f"--wind: {text!r} is not comma-separated speeds in m/s"]) from None
    if not speeds or any(not (0.0 <= v < 100.0) for v in speeds):
        raise BadInput([f"--wind: {text!r}: give speeds from 0 to 100 m/s"])
    return speeds


# eleven parameters: one for each of tune's command-line options (typer reads them off the signature)
@app.command()
def tune(
    scenario: Annotated[str, typer.Argument(help="a scenario YAML file, a built-in name, or 'stress' (random worlds)")],
    controller: Annotated[str, typer.Option(help=_controller_help("the controller to tune"))] = "coaware",
    param: Annotated[
        list[str] | None,
        typer.Option(metavar="KEY=LOW:HIGH[:log]", help="a controller parameter and its range; repeat it"),
    ] = None,
    trials: Annotated[int, typer.Option(min=1, help="trials to run (more, on a continued study)")] = 20,
    objective: Annotated[str, typer.Option(help="safety-formation (default), collisions, kept, energy or time")] = (
        "safety-formation"
    ),
    seeds: Annotated[int, typer.Option(min=1, help="seeds per trial (0 .. K-1)")] = 3,
    storage: Annotated[
        str | None, typer.Option(help="an optuna storage URL (default: sqlite study.db in --out)")
    ] = None,
    study_name: Annotated[str | None, typer.Option(help="the study's name (default: <scenario>-<controller>)")] = None,
    out_dir: Annotated[Path | None, typer.Option("--out", help="output folder")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="processes (default: cores)")] = None,
    scheduler: SchedulerOption = None,
) -> None:
    """Tune a controller's parameters with optuna (TPE); best.yaml, history.png, importance.png.
    The same storage and study name continue a study."""
    from swarmnav.experiments.executor import Executor
    from swarmnav.experiments.sweep import STRESS
    from swarmnav.experiments.tune import OBJECTIVES, TuneSetup, parse_params, run_tune, write_tune_outputs

    if objective not in OBJECTIVES:
        raise BadInput([f"--objective: {objective!r} is not one of {', '.join(OBJECTIVES)}"])
    _check_controllers([controller], "--controller")
    ranges = _bad_input_from(lambda: parse_params(param or [], controller))
    name = "stress" if scenario == STRESS else _load(scenario, None).name
    _scheduler_errors(lambda: check_scheduler(scheduler))
    directory = _check_out(out_dir or Path("runs") / f"tune-{name}-{_folder_name(controller)}")
    setup = TuneSetup(scenario, controller, ranges, list(range(seeds)), objective, storage, study_name)
    stage(f"tune {controller} on {name}: {trials} trials × {seeds} seeds" + _where(seeds, workers, scheduler))
    with Progress(f"tune {name}", trials, "trials", delay=0.0) as progress:
        study = _scheduler_errors(lambda: run_tune(setup, trials, directory, Executor(scheduler, workers),
                                                   progress.update))  # fmt: skip
    best = study.best_trial
    out.print(f"best of {len(study.trials)} trials: {objective} = {best.value:.6g} with "
              + ", ".join(f"{k}={v:.6g}" for k, v in best.params.items()))  # fmt: skip
    out.print("use it as: " + " ".join(f"--set controller.params.{k}={v}" for k, v in best.params.items()))
    for path in write_tune_outputs(study, setup, directory):
        out.print(f"wrote {path}")


def _bad_input_from(make):
    """``make()``, its ScenarioError as bad input."""
    try:
        return make()
    except ScenarioError as exc:
        raise BadInput(exc.problems) from None


def _scheduler_errors(work):
    """``work()``, an unreachable scheduler as bad input."""
    from swarmnav.experiments.executor import SchedulerError

    try:
        return work()
    except SchedulerError as exc:
        raise BadInput([str(exc)]) from None


def _usage_error(exc: BaseException) -> bool:
    """Whether ``exc`` is one of the CLI library's own usage errors (typer's, or click's: both
    carry an exit code and show themselves), recognised without importing click, which a typer
    may or may not bring."""
    return isinstance(getattr(exc, "exit_code", None), int) and callable(getattr(exc, "show", None))


def main() -> None:
    """Entry point: runs the app and turns bad input into exit status 2 without a traceback."""
    # a crash in native code (numba's, a C extension's) prints where Python was, for a report
    faulthandler.enable()
    try:
        code = app(standalone_mode=False)  # the CLI library returns typer.Exit's code here
    except BadInput as exc:
        print_errors(exc.lines)
        sys.exit(2)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        err.print("aborted")
        sys.exit(130)
    except Exception as exc:
        if _usage_error(exc):
            exc.show()
            sys.exit(exc.exit_code)
        raise
    sys.exit(code if isinstance(code, int) else 0)
