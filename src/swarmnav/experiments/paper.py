"""The paper's experiment (docs/paper.md): the built-in scenario ``paper`` for the paper's method
as we run it (``coaware``), as written (``coaware-literal``) and the force-field baseline
(``forcefield``) on the same seeds, an ablation of every extra of ``coaware``, and what they add
up to: Table 2, Figures 4-8 and a plain report that says everything it measured.

Running is kept apart from recording (:func:`run_paper` returns the runs; the functions below
turn them into tables, figures and text).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmnav.controllers.registry import paper_names
from swarmnav.experiments.batches import RunSummary, Variant, estimate, followers, markdown_cell, run_variants
from swarmnav.metrics.windows import nanmean
from swarmnav.scenarios.model import Scenario

CONTROLLERS = paper_names()  # coaware, its literal reading and the baseline (swarmnav.controllers.registry)

# the paper's Table 2, drones 2..5
PAPER_SIGMA_BEFORE = {2: 10.5430785734, 3: 5.0412687286, 4: 11.1664821141, 5: 36.9613886179}
PAPER_SIGMA_AFTER = {2: 7.0531634715, 3: 3.1362290768, 4: 3.128475562, 5: 3.5387336333}

# what each extra of coaware is, for the report (docs/method.md says more)
EXTRAS = {
    "slot_steering": "slot steering: a follower steers to a slot behind its leader along the leader's heading "
    "(paper: it pursues the leader along the bearing to it, eqs. 1-3)",
    "reciprocal": "the drones heard are agents, kept off by ORCA's reciprocal half-planes (paper: obstacles)",
    "back_off": "a pursuer nearer its leader than the spacing backs away (paper: it slows to a stop)",
    "aware_dwell": "collision-aware formation holds 15 s after the last return (paper: it ends with it)",
    "cruise": "cruise mode: inside the tolerance a follower keeps its leader's velocity (paper: keeps its own)",
    "lead_time": "slot prediction: the bearing is taken to where the slot will be in 1 s",
    "heading_smoothing": "the leader's heading that places the slot is smoothed (0.5 s)",
    "leader_keepout": "a follower goes round its leader on the way to its slot",
    "avoid_toward_slot": "avoidance keeps steering to the slot (paper: oblivious of the formation)",
    "stopping_limit": "the speed lets the drone stop before the first return in its way",
    "remember_side": "the side taken round an obstacle is kept (hysteresis, dwell, memory)",
    "out_of_view_rules": "an obstacle running out of the view is passed on its other side",
    "paper_gap_rule": "the gap rule D_fs >= 2 f_s + d_u (paper: D_fs > R_c)",
    "edge_margin_beams": "a visible edge cleared by one beam more (the a2 test one beam wider)",
    "merge_unseen_gaps": "a gap whose edges were not seen to end is closed",
    "turn_one_way": "a turn on the spot goes on the way it began until the command is within 90 degrees",
    "turn_guard": "no turn whose arc passes too close to a return while another turn is clear",
    "heard_turn_guard": "a turn at speed whose path meets a heard drone waits while the drone brakes",
}


@dataclass
class PaperRuns:
    """The experiment's runs, by label (a controller, or ``no <extra>`` for the ablation), each a
    list in seed order; the three controllers' runs keep their whole results."""

    scenario: Scenario
    seeds: list[int]
    runs: dict[str, list[RunSummary]]

    @property
    def controllers(self) -> dict[str, list[RunSummary]]:
        return {c: self.runs[c] for c in CONTROLLERS if c in self.runs}

    @property
    def ablation(self) -> dict[str, list[RunSummary]]:
        """coaware with one extra off, by ``no <extra>``."""
        return {label: runs for label, runs in self.runs.items() if label.startswith("no ")}

    @property
    def additions(self) -> dict[str, list[RunSummary]]:
        """coaware-literal with one extra on, by ``literal + <extra>``."""
        return {label: runs for label, runs in self.runs.items() if label.startswith(ADDED)}


ADDED = "literal + "


def ablation_variants() -> list[Variant]:
    """Both ways: coaware with each of its extras off (its paper value), one at a time, and
    coaware-literal with each on (coaware's value), one at a time, so that an extra another one
    makes redundant in coaware still shows what it does alone."""
    from swarmnav.controllers.coaware.decision import LITERAL, CoawareParams

    minus = [Variant(f"no {name}", "coaware", ((name, value),)) for name, value in LITERAL.items()]
    plus = [Variant(f"{ADDED}{name}", "coaware-literal", ((name, CoawareParams.model_fields[name].default),))
            for name in LITERAL]  # fmt: skip
    return minus + plus


def _keeps_result(variant: Variant) -> bool:
    """The three controllers' runs keep their whole results (for figures and replays)."""
    return variant.label in CONTROLLERS


def run_paper(
    seeds: Sequence[int],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    ablation: bool = True,
    scheduler: str | None = None,
) -> PaperRuns:
    """Run ``paper`` for the three controllers, and (``ablation``) coaware with each extra off."""
    from swarmnav.scenarios.load import load_scenario

    scn = load_scenario("paper")
    variants = [Variant(c, c) for c in CONTROLLERS] + (ablation_variants() if ablation else [])
    runs = run_variants(scn, variants, list(seeds), workers, progress, keep_results=_keeps_result, scheduler=scheduler)
    return PaperRuns(scn, list(seeds), runs)


# --- tables ----------------------------------------------------------------------------------


def _mean(values) -> float | None:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def table2(runs: dict[str, list[RunSummary]]) -> list[dict[str, object]]:
    """σ1 and σ2 of drones 2-5 per controller: mean and standard deviation over the seeds that
    have the value (σ2 needs the formation), with their count."""
    rows = []
    for drone in (2, 3, 4, 5):
        row: dict[str, object] = {
            "drone": drone,
            "paper_sigma1": PAPER_SIGMA_BEFORE[drone],
            "paper_sigma2": PAPER_SIGMA_AFTER[drone],
        }
        for controller, summaries in runs.items():
            for key, label in (("sigma_before", "sigma1"), ("sigma_after", "sigma2")):
                vals = [r.metrics["per_drone"][str(drone)][key] for r in summaries]
                vals = [v for v in vals if v is not None]
                row[f"{controller}_{label}_mean"] = float(np.mean(vals)) if vals else None
                row[f"{controller}_{label}_sd"] = float(np.std(vals, ddof=1)) if len(vals) > 1 else None
                row[f"{controller}_{label}_n"] = len(vals)
        rows.append(row)
    return rows


def table2_cell(row: dict[str, object], controller: str, label: str) -> str:
    """One cell of Table 2: mean ± SD over seeds, with the count when some seed lacks the value."""
    m, sd = row[f"{controller}_{label}_mean"], row[f"{controller}_{label}_sd"]
    if m is None:
        return "— (never formed)" if label == "sigma2" else "—"
    text = f"{m:.2f} ± {sd:.2f}" if sd is not None else f"{m:.2f}"
    return text


def write_table2(rows: list[dict[str, object]], controllers: Sequence[str], directory: Path, seeds: int) -> list[Path]:
    csv_path = directory / "table2.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: "" if v is None else v for k, v in row.items()})
    md_path = directory / "table2.md"
    md_path.write_text(table2_markdown(rows, controllers, seeds))
    return [csv_path, md_path]


def table2_markdown(rows: list[dict[str, object]], controllers: Sequence[str], seeds: int) -> str:
    head = "| UAV | paper σ1 | paper σ2 | " + " | ".join(f"{c} σ1 | {c} σ2" for c in controllers) + " |"
    lines = [head, "|" + " --- |" * (3 + 2 * len(controllers))]
    for row in rows:
        cells = [str(row["drone"]), f"{row['paper_sigma1']:.2f}", f"{row['paper_sigma2']:.2f}"]
        for c in controllers:
            cells += [table2_cell(row, c, "sigma1"), table2_cell(row, c, "sigma2")]
        lines.append("| " + " | ".join(cells) + " |")
    formed = {c: rows[0][f"{c}_sigma2_n"] for c in controllers}
    note = ", ".join(f"{c} {n} of {seeds}" for c, n in formed.items())
    return (
        "\n".join(lines)
        + "\n\nσ1: the standard deviation of each follower's distance to its leader from the start to arrival; "
        "σ2: the same from `formation_time_s` on (m). Ours: mean ± standard deviation (SD) over seeds; σ2 over "
        f"the seeds in which the queue formed ({note}).\n"
    )


@dataclass(frozen=True)
class Outcome:
    """What a set of runs of one controller or variant adds up to."""

    runs: int
    arrived: int  # runs in which every live drone arrived
    stalled: int
    formed: int
    obstacle_collisions: int
    drone_collisions: int
    sigma2: float | None  # mean over followers and the seeds that formed, m
    kept: float | None  # mean formation_kept_fraction over those seeds
    formation_time: float | None
    arrival_time: float | None  # mean over the runs that arrived, s
    window_runs: int  # runs with a window (formed, not stalled)
    window_error: object  # Estimate of the window's mean |d - spacing|, m
    window_energy: object  # Estimate of the window's energy per drone, kJ
    window_energy_per_metre: object  # Estimate, J/m
    energy: object  # Estimate of the whole run's energy per drone, kJ


def outcome(summaries: Sequence[RunSummary]) -> Outcome:
    ms = [r.metrics for r in summaries]
    formed = [m for m in ms if m["formation_time_s"] is not None]
    sigma2 = [f["sigma_after"] for m in formed for f in followers(m) if f["sigma_after"] is not None]
    usable = [r.window for r in summaries if r.window.usable]
    return Outcome(
        runs=len(ms),
        arrived=sum(bool(m["all_arrived"]) for m in ms),
        stalled=sum(r.window.stalled for r in summaries),
        formed=len(formed),
        obstacle_collisions=sum(m["obstacle_collisions"] for m in ms),
        drone_collisions=sum(m["drone_collisions"] for m in ms),
        sigma2=_mean(sigma2),
        kept=_mean([m["formation_kept_fraction"] for m in formed]),
        formation_time=_mean([m["formation_time_s"] for m in formed]),
        arrival_time=_mean([m["time_to_destination_s"] for m in ms if m["all_arrived"]]),
        window_runs=len(usable),
        window_error=estimate([w.spacing_error_m for w in usable]),
        window_energy=estimate([w.energy_per_drone_J / 1000.0 for w in usable if w.energy_per_drone_J is not None]),
        window_energy_per_metre=estimate([w.energy_per_metre_J for w in usable]),
        energy=estimate([m["energy_J"] / 1000.0 / max(1, m["drones"]) for m in ms]),
    )


def _num(value: float | None, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def ablation_rows(paper: PaperRuns) -> list[dict[str, object]]:
    """One row per variant (coaware first, then each extra off), with its outcome and its change
    from coaware's."""
    base = outcome(paper.runs["coaware"])
    rows = [{"label": "coaware (every extra on)", "extra": "", "outcome": base}]
    for label, runs in paper.ablation.items():
        name = label[3:]
        rows.append({"label": label, "extra": name, "outcome": outcome(runs)})
    if paper.additions and "coaware-literal" in paper.runs:
        rows.append({"label": "coaware-literal (every extra off)", "extra": "", "outcome":
                     outcome(paper.runs["coaware-literal"])})  # fmt: skip
        for label, runs in paper.additions.items():
            rows.append({"label": label, "extra": label[len(ADDED):], "outcome": outcome(runs)})
    return rows


def write_ablation(rows: list[dict[str, object]], directory: Path, seeds: int) -> list[Path]:
    csv_path = directory / "ablation.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "arrived", "stalled", "formed", "obstacle_collisions", "drone_collisions", "sigma2_m",
                    "formation_kept", "formation_time_s", "arrival_time_s", "window_spacing_error_m"])  # fmt: skip
        for row in rows:
            o = row["outcome"]
            w.writerow([row["label"], o.arrived, o.stalled, o.formed, o.obstacle_collisions, o.drone_collisions,
                        _csv(o.sigma2), _csv(o.kept), _csv(o.formation_time), _csv(o.arrival_time),
                        _csv(o.window_error.mean)])  # fmt: skip
    md_path = directory / "ablation.md"
    md_path.write_text(ablation_markdown(rows, seeds))
    return [csv_path, md_path]


def _csv(value) -> str:
    return "" if value is None else repr(value)


def ablation_markdown(rows: list[dict[str, object]], seeds: int) -> str:
    lines = [
        "| variant | arrived | collisions (obstacle / drone) | formed | σ2 (m) | formation kept | "
        "mean \\|d − spacing\\| while formed and flying (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        o = row["outcome"]
        lines.append(
            f"| {markdown_cell(row['label'])} | {o.arrived} of {o.runs} | {o.obstacle_collisions} / "
            f"{o.drone_collisions} | {o.formed} of {o.runs} | {_num(o.sigma2)} | {_num(o.kept, 3)} | "
            f"{o.window_error.text()} |"
        )
    return (
        "\n".join(lines)
        + f"\n\nEach row is `paper`, seeds 0–{seeds - 1}: coaware with one extra switched to the paper's rule, then "
        "coaware-literal with one extra switched on (the extra alone). "
        "σ2 and formation kept: means over the seeds in which the queue formed; the last column: mean ± 95 % "
        "confidence half-width over the runs that formed and did not stall (Student's t).\n"
    )


# --- figures -----------------------------------------------------------------------------------


def figure_window(paper: PaperRuns) -> float:
    """The time the figures show: until the last arrival of any run that arrived (and, if none did,
    the whole run), so that a swarm that stalls until ``duration`` does not squeeze the rest."""
    arrivals = [r.metrics["time_to_destination_s"] for runs in paper.controllers.values() for r in runs]
    arrivals = [t for t in arrivals if t is not None]
    return 1.05 * max(arrivals) if arrivals else paper.scenario.duration


def _leader_gaps(summary: RunSummary) -> tuple[np.ndarray, np.ndarray]:
    """Times and each follower's distance to the drone ahead, (T, followers)."""
    from swarmnav.core.recording import dense_frames

    f = dense_frames(summary.result.trajectory)
    times, x, y = f.t, f.x, f.y
    followers = [i for i in range(x.shape[1]) if i % summary.result.scenario.squad_size != 0]
    previous = [i - 1 for i in followers]
    return times, np.hypot(x[:, followers] - x[:, previous], y[:, followers] - y[:, previous])


COLOURS = {"coaware": "#1f77b4", "coaware-literal": "#2ca02c", "forcefield": "#d62728"}


def distance_figure(paper: PaperRuns, path: Path, which: str) -> Path:
    """Figure 6 (``which`` = "21": UAV 2 to UAV 1) or 7 ("mean": each UAV to the one ahead,
    averaged): every seed a thin line, the mean over seeds thick, one colour per controller."""
    import matplotlib.pyplot as plt

    end = figure_window(paper)
    spacing = paper.scenario.formation.spacing
    fig, ax = plt.subplots(figsize=(10, 5))
    for controller, runs in paper.controllers.items():
        colour = COLOURS.get(controller, None)
        grid = np.arange(0.0, end, paper.scenario.dt * 4)
        curves = []
        for r in runs:
            times, gaps = _leader_gaps(r)
            value = gaps[:, 0] if which == "21" else nanmean(gaps, axis=1)
            curve = np.interp(grid, times, value, right=np.nan)
            curves.append(curve)
            ax.plot(grid, curve, color=colour, lw=0.5, alpha=0.35)
        ax.plot(grid, nanmean(np.array(curves), axis=0), color=colour, lw=2.0,
                label=f"{controller}: mean of {len(runs)} seeds")  # fmt: skip
    ax.axhline(spacing, color="k", ls="--", lw=0.8, label=f"spacing ({spacing:g} m)")
    ax.set_xlim(0, end)
    ax.set_ylim(0, 4 * spacing)
    ax.set_xlabel("time (s)")
    if which == "21":
        ax.set_ylabel("distance from UAV 2 to UAV 1 (m)")
        ax.set_title("Figure 6: distance kept from UAV 2 to UAV 1, every seed")
    else:
        ax.set_ylabel("mean distance from each UAV to the one ahead (m)")
        ax.set_title("Figure 7: average distance between UAVs and their leaders, every seed")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def paths_figure(paper: PaperRuns, controller: str, path: Path) -> Path:
    """Every seed's paths of ``controller`` on ``paper`` over the obstacles, where each drone ended
    marked (a cross: it did not arrive)."""
    import matplotlib.pyplot as plt

    from swarmnav.core.recording import dense_frames
    from swarmnav.outputs.plots import draw_obstacles

    scn = paper.scenario
    fig, ax = plt.subplots(figsize=(10, 10 * scn.arena.height / scn.arena.width + 0.5))
    draw_obstacles(ax, scn)
    for r in paper.runs[controller]:
        f = dense_frames(r.result.trajectory)
        x, y = f.x, f.y
        ax.plot(x, y, lw=0.5, alpha=0.6)
        if not r.metrics["all_arrived"]:
            ax.plot(x[-1], y[-1], "x", color="k", ms=4)
    ax.set_xlim(0, scn.arena.width)
    ax.set_ylim(0, scn.arena.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    arrived = sum(bool(r.metrics["all_arrived"]) for r in paper.runs[controller])
    ax.set_title(f"{controller} on paper, seeds {paper.seeds[0]}–{paper.seeds[-1]}: every drone's path "
                 f"(× where one ended without arriving; {arrived} of {len(paper.seeds)} runs arrived)")  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def paper_figures(paper: PaperRuns, directory: Path) -> list[Path]:
    """Figures 4 and 5 (coaware, the first seed), 6 and 7 (every controller and seed) and 8
    (coaware-literal's paths)."""
    from swarmnav.outputs.plots import figure4, figure5, series

    first = paper.runs["coaware"][0].result
    per_drone = series(first.trajectory)
    title = f" (coaware, seed {first.seed})"
    paths = [directory / f"fig{k}.png" for k in (4, 5, 6, 7)]
    figure4(per_drone, first.scenario, paths[0], title)
    figure5(per_drone, paths[1], title)
    distance_figure(paper, paths[2], "21")
    distance_figure(paper, paths[3], "mean")
    if "coaware-literal" in paper.runs:
        paths.append(paths_figure(paper, "coaware-literal", directory / "fig8.png"))
    return paths


# --- the report --------------------------------------------------------------------------------


def _count(o: Outcome, what: str) -> str:
    return f"{getattr(o, what)} of {o.runs}"


def write_replays(paper: PaperRuns, directory: Path) -> dict[str, Path]:
    """Each controller's first seed saved under ``directory/replays/<controller>/`` with its
    ``replay.html`` (swarmnav.outputs.replay); the pages by controller."""
    from swarmnav.outputs.replay import write_replay

    pages = {}
    for controller, runs in paper.controllers.items():
        folder = directory / "replays" / controller
        runs[0].result.save(folder)
        pages[controller] = write_replay(folder)
    return pages


def paper_report(
    paper: PaperRuns,
    rows2: list[dict[str, object]],
    ablation: list[dict[str, object]],
    replays: dict[str, Path] | None = None,
) -> str:
    """The plain-language report: every number measured from the runs, where they agree with the
    paper and where not, and every way in which we differ from it; with ``replays`` (pages by
    controller, relative to the report's folder) a link to each."""
    seeds = paper.seeds
    k = len(seeds)
    outcomes = {c: outcome(runs) for c, runs in paper.controllers.items()}
    lines = [
        "# The paper's experiment, reproduced",
        "",
        f"Scenario `paper` (700 × 500 m, 5 drones, a single obstacle, a passable gap, a too narrow gap and a "
        f"wall wider than the sensor's view), seeds {seeds[0]}–{seeds[-1]} ({k} runs for each controller):",
        "",
        "- `coaware`: the paper's Algorithms 1–4 with our documented extras (the default);",
        "- `coaware-literal`: the paper's Algorithms 1–4 as written, every extra off;",
        "- `forcefield`: the force-field baseline standing for the paper's reference [9], at its best reading "
        "(both-edges trigger and merged obstacles as [9], a vortex field against local minima, the keep-off "
        "from the leader).",
        "",
        "Every number below is measured from these runs. ± is the 95 % confidence half-width of the mean over "
        "seeds (Student's t), except in Table 2, where it is the standard deviation (SD) over seeds.",
        "",
        "## Arrivals and safety",
        "",
        "| controller | arrived (every drone) | stalled | formed | collisions (obstacle / drone) "
        "| time to destination (s) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c, o in outcomes.items():
        lines.append(
            f"| {c} | {_count(o, 'arrived')} | {_count(o, 'stalled')} | {_count(o, 'formed')} | "
            f"{o.obstacle_collisions} / {o.drone_collisions} | {_num(o.arrival_time, 1)} |"
        )
    lines += [
        "",
        "A run *stalled* when it did not arrive and its drones moved, on average, less than 5 m over its last 30 s; "
        "*formed*: every follower within `spacing ± tolerance` of its leader for a second at least once.",
        "",
        "## Table 2: σ1 and σ2",
        "",
        table2_markdown(rows2, list(paper.controllers), k).rstrip(),
        "",
    ]
    lines += _table2_findings(paper, rows2)
    lines += [
        "",
        "## Figures 6 and 7: distance keeping while formed and flying",
        "",
        "Distance keeping and energy are compared over each run's window: from its formation time to its end, the "
        "steps in which the swarm flies (mean speed at least 1 m/s). A stalled run, or one that never formed, has "
        "no window and is left out of these means; the count says how many remain.",
        "",
        "| controller | runs in the window | mean \\|d − spacing\\| (m) | energy per drone (kJ) "
        "| energy per metre (J/m) | whole-run energy per drone (kJ) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c, o in outcomes.items():
        lines.append(
            f"| {c} | {o.window_runs} of {o.runs} | {o.window_error.text()} | {o.window_energy.text()} | "
            f"{o.window_energy_per_metre.text()} | {o.energy.text()} |"
        )
    lines += [""] + _distance_findings(outcomes) + _prediction_finding(paper, outcomes) + [""]
    lines += _where_they_stopped(paper)
    lines += [
        "Figures 6 and 7 show every seed (thin) and the mean over seeds (thick) for each controller, until the last "
        "arrival of any run (`fig6.png`, `fig7.png`). Figure 8 shows where the paper's rules alone take the swarm "
        "(`fig8.png`, coaware-literal's paths on every seed).",
        "",
    ]
    if replays:
        links = ", ".join(f"[{c}]({p.as_posix()})" for c, p in replays.items())
        lines += [f"Watch seed {seeds[0]} of each in the browser: {links} (`#t=SECONDS` opens a page at that moment).",
                  ""]  # fmt: skip
    lines += [
        "## Ablation, both ways: coaware with each extra off, coaware-literal with each on",
        "",
        ablation_markdown(ablation, k).rstrip(),
        "",
        "## What differs from the paper",
        "",
    ]
    lines += _deviations(ablation)
    lines += [
        "",
        "Files: `table2.csv`, `table2.md`, `compare.csv`, `compare.md`, `ablation.csv`, `ablation.md`, `fig4.png` … "
        "`fig8.png`.",
    ]
    return "\n".join(lines) + "\n"


def _table2_findings(paper: PaperRuns, rows2) -> list[str]:
    out = []
    for c in paper.controllers:
        s1 = [row[f"{c}_sigma1_mean"] for row in rows2]
        s2 = [row[f"{c}_sigma2_mean"] for row in rows2]
        if all(v is None for v in s2):
            out.append(f"- **{c}**: the queue never formed, so σ2 does not exist; σ1 "
                       + ", ".join(_num(v) for v in s1) + " m for drones 2–5.")  # fmt: skip
            continue
        holds = [a is not None and b is not None and b < a for a, b in zip(s1, s2, strict=True)]
        per_seed = 0
        formed = 0
        for r in paper.runs[c]:
            fs = followers(r.metrics)
            if r.metrics["formation_time_s"] is None:
                continue
            formed += 1
            per_seed += all(f["sigma_after"] is not None and f["sigma_after"] < f["sigma_before"] for f in fs)
        out.append(
            f"- **{c}**: σ2 < σ1 (the paper's claim) holds on the means for "
            f"{sum(holds)} of 4 followers, and for all four followers in {per_seed} of the {formed} seeds that formed. "
            "σ2 "
            + ", ".join(_num(v) for v in s2)
            + " m against the paper's "
            + ", ".join(f"{PAPER_SIGMA_AFTER[d]:.2f}" for d in (2, 3, 4, 5))
            + " m."
        )
    out.append(
        "- σ1 is dominated by how far apart the drones spawn, which is random and not given in the paper; the "
        "paper does not give its gains, speed profile or dynamics either, so its absolute values are not expected "
        "to match. The ordering σ2 < σ1, and how the controllers compare, is what carries over."
    )
    return out


def _distance_findings(outcomes: dict[str, Outcome]) -> list[str]:
    out = []
    co = outcomes.get("coaware")
    for other in ("forcefield", "coaware-literal"):
        o = outcomes.get(other)
        if co is None or o is None:
            continue
        a, b = co.window_error, o.window_error
        if a.mean is None or b.mean is None:
            out.append(f"- coaware against {other}: {other} has no run in the window, so they cannot be compared "
                       "on distance keeping.")  # fmt: skip
            continue
        apart = a.half_width is not None and b.half_width is not None and a.mean + a.half_width < b.mean - b.half_width
        out.append(
            f"- coaware keeps {a.mean:.2f} m from the spacing on average while formed and flying "
            f"({co.window_runs} runs), "
            f"{other} {b.mean:.2f} m ({o.window_runs} runs): coaware keeps the distance "
            + ("better, and the 95 % intervals do not overlap." if apart else
               ("better on the means, but the 95 % intervals overlap." if a.mean < b.mean else "no better."))
        )  # fmt: skip
    return out


def _prediction_finding(paper: PaperRuns, outcomes: dict[str, Outcome]) -> list[str]:
    """How much of coaware's lead over forcefield its slot prediction carries."""
    if "no lead_time" not in paper.ablation or "forcefield" not in outcomes:
        return []
    without, ff = outcome(paper.ablation["no lead_time"]).window_error, outcomes["forcefield"].window_error
    if without.mean is None or ff.mean is None:
        return []
    verdict = "better than" if without.mean < ff.mean else "no better than"
    return [
        f"- Much of that lead is coaware's slot prediction (`lead_time`), which forcefield's defaults leave off "
        f"because it made forcefield worse (docs/method.md): without it coaware keeps {without.text()} m, "
        f"{verdict} forcefield's {ff.text()} m."
    ]


# what each obstacle of the built-in ``paper`` is, in its order
PAPER_OBSTACLES = ("the single obstacle", "the passable gap", "the passable gap", "the narrow pair",
                   "the narrow pair", "the wall")  # fmt: skip


def _where_they_stopped(paper: PaperRuns) -> list[str]:
    """For each controller, the runs that did not arrive: the obstacle nearest to where their
    drones ended, and the seeds."""
    from shapely.geometry import Point

    from swarmnav.core.recording import dense_frames
    from swarmnav.core.world import obstacle_shape

    shapes = [obstacle_shape(o) for o in paper.scenario.obstacles]
    names = PAPER_OBSTACLES
    if len(shapes) != len(PAPER_OBSTACLES):
        names = tuple(f"obstacle {k}" for k in range(len(shapes)))
    out = []
    for controller, runs in paper.controllers.items():
        by_place: dict[str, list[str]] = {}
        for r in runs:
            if r.metrics["all_arrived"]:
                continue
            f = dense_frames(r.result.trajectory)
            x, y = f.x, f.y
            end = Point(float(nanmean(x[-1])), float(nanmean(y[-1])))
            nearest = min(range(len(shapes)), key=lambda k: shapes[k].distance(end)) if shapes else None
            place = "open air" if nearest is None or shapes[nearest].distance(end) > 40 else f"at {names[nearest]}"
            by_place.setdefault(place, []).append(f"{r.seed} ({end.x:.0f}, {end.y:.0f})")
        if by_place:
            where = "; ".join(f"{place} on seeds {', '.join(seeds)}" for place, seeds in by_place.items())
            out.append(f"- **{controller}** did not arrive on {sum(map(len, by_place.values()))} of {len(runs)} "
                       f"seeds. Where its drones ended (their mean position): {where}.")  # fmt: skip
    if out:
        out.append("")
    return out


def _deviations(ablation: list[dict[str, object]]) -> list[str]:
    base = ablation[0]["outcome"]
    out = [
        "Each extra of `coaware` departs from the paper's rule; its effect is what switching it back to the paper's "
        "rule does to coaware on these seeds (the ablation above: that row against the first).",
        "",
    ]
    literal = next((k for k, row in enumerate(ablation) if row["label"].startswith("coaware-literal")), len(ablation))
    for k, row in enumerate(ablation[1:], start=1):
        if k == literal:
            base = row["outcome"]
            out += ["", "What each extra does alone: coaware-literal with that one extra on, against coaware-literal "
                    "(the second part of the ablation).", ""]  # fmt: skip
            continue
        o = row["outcome"]
        changes = []
        if o.arrived != base.arrived:
            changes.append(f"arrivals {base.arrived} → {o.arrived} of {o.runs}")
        collisions, was = o.obstacle_collisions + o.drone_collisions, base.obstacle_collisions + base.drone_collisions
        if collisions != was:
            changes.append(f"collisions {was} → {collisions}")
        if o.formed != base.formed:
            changes.append(f"formed {base.formed} → {o.formed} of {o.runs}")
        if o.sigma2 is not None and base.sigma2 is not None:
            changes.append(f"σ2 {base.sigma2:.2f} → {o.sigma2:.2f} m")
        if o.kept is not None and base.kept is not None and abs(o.kept - base.kept) >= 0.005:
            changes.append(f"formation kept {base.kept:.3f} → {o.kept:.3f}")
        effect = "; ".join(changes) if changes else "no measurable change on these seeds"
        how = "with it alone" if k > literal else "without it"
        out.append(f"- **{EXTRAS.get(row['extra'], row['extra'])}** (`{row['extra']}`): {how}, {effect}.")
    out += [
        "- **The gains and limits the paper leaves open** (`formation_gain`, `angular_tolerance`, `max_shift`, "
        "`aware_slowdown`, `avoid_speed`, `brake_share`, `min_speed`) are ours, and so are the drone dynamics "
        "(turn rate, acceleration) and the energy model's drone: the paper gives none of them.",
        "- **The leader mask**: a follower ignores the returns on its leader's body (the paper's drone knows where its "
        "leader is; without the mask a follower 12 m behind its leader, with R_c = 12 m, would be in collision "
        "avoidance against the drone it follows). Kept in coaware-literal.",
        "- **The spawn**: drones start at random in a 120 × 160 m region, so that most start within neighbour range of "
        "their leader; the fail-safe handles those that do not.",
        "- **The simulator**: ours (docs/method.md); the paper's is not published.",
    ]
    return out
