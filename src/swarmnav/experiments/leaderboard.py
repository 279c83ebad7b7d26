"""``swarmnav leaderboard``: every controller on every scenario and seed, ranked safety first
(docs/leaderboard.md).

The runs go through the sweep's machinery (:mod:`swarmnav.experiments.sweep`: the executor, a resumable
``runs.jsonl`` journal, failed runs recorded); the tables and the figure are made from the rows.

**The ranking rule**, over all the runs of a controller (every scenario and seed alike):

1. fewest collisions per run (obstacle and drone contacts);
2. then the largest share of runs in which every live drone arrived;
3. then the most formation kept (``formation_kept_fraction``; for a shape other than the queue,
   ``shape_kept_fraction``; a run that never formed counting 0; runs of single-drone squads have
   no formation and are left out of this mean);
4. then the shortest time to destination over the runs that arrived;
5. then the least energy per drone.

The table also shows the shape error (``shape_error_mean``: the similarity error of each squad's
shape after it formed, docs/method.md, Shapes; over the runs whose shape formed), which does not
enter the ranking, since the formation kept does. And the time drones stalled short of their goal
(``stalled_time_s``: drone-seconds slower than 0.5 m/s before arriving, per run), where a
controller's known failures show up (ORCA's symmetric deadlock, a barrier filter with no way out);
it does not enter the ranking either, since collisions and arrival already do.

Each measure is compared at the precision the table prints (collisions and shares to 0.01,
formation kept to 0.001, time to 0.1 s, energy to 0.01 kJ), so that noise below it does not
reorder the table.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmnav.experiments.batches import Estimate, estimate, markdown_cell
from swarmnav.experiments.sweep import STRESS, plan
from swarmnav.metrics.table import measure

DEFAULT_SCENARIOS = ("open", "paper", "gap", "narrow", "wall", "forest", "leader-loss", "queue-10", "queue-20",
                     "line-gap", "ring-corridor", "wedge-forest", "hexagon-forest", "crossing", STRESS)  # fmt: skip


def leaderboard_plan(scenarios: Sequence[str], controllers: Sequence[str], seeds: Sequence[int],
                     overrides: Sequence[str] = ()):  # fmt: skip
    """The runs of every scenario (its rows tagged with the scenario), each with ``overrides``
    (``--set`` paths), validated up front."""
    runs = []
    for scenario in scenarios:
        runs += plan(scenario, [], controllers, seeds, overrides)
    return runs


def wind_overrides(speed: float, gusts: float = 2.9) -> list[str]:
    """``swarmnav leaderboard --wind``'s: a steady wind of ``speed`` m/s from the south (across the
    built-ins' way, west to east) with moderate Dryden gusts (MIL-F-8785C at 10 m: σ 2.9 m/s), or
    calm air for 0."""
    return [f"wind={{velocity: [0, {speed:g}], gusts: {{intensity: {gusts if speed > 0 else 0.0:g}}}}}"]


@dataclass(frozen=True)
class Standing:
    """One controller's measures over a set of runs."""

    controller: str
    runs: int
    failed: int
    collisions: Estimate  # per run
    arrived: Estimate  # share of runs in which every live drone arrived
    kept: Estimate  # formation kept, over runs with a formation
    time: Estimate  # s, over the runs that arrived
    energy: Estimate  # kJ per drone
    stalled: Estimate  # drone-seconds stalled short of the goal, per run
    shape: Estimate = Estimate(None, None, 0)  # the similarity error after forming, over the runs whose shape formed

    def key(self) -> tuple:
        """The ranking rule's sort key (see the module's docstring)."""

        def at(e: Estimate, digits: int, worst: float) -> float:
            return round(e.mean, digits) if e.mean is not None else worst

        return (at(self.collisions, 2, np.inf), -at(self.arrived, 2, 0.0), -at(self.kept, 3, 0.0),
                at(self.time, 1, np.inf), at(self.energy, 2, np.inf))  # fmt: skip


def standing(controller: str, rows: Sequence[dict]) -> Standing:
    ok = [r for r in rows if r.get("status") != "failed"]
    return Standing(
        controller=controller,
        runs=len(rows),
        failed=len(rows) - len(ok),
        collisions=estimate([float(r["collisions"]) for r in ok]),
        arrived=estimate([1.0 if r["all_arrived"] else 0.0 for r in ok]),
        kept=estimate([r[r.get("kept_key", "formation_kept_fraction")] or 0.0 for r in ok if r["has_formation"]]),
        time=estimate([r["time_to_destination_s"] for r in ok if r["all_arrived"]]),
        energy=estimate([r["energy_J"] / max(1, r["drones"]) / 1000.0 for r in ok]),
        stalled=estimate([r["stalled_time_s"] for r in ok if r.get("stalled_time_s") is not None]),
        shape=estimate([r["shape_error_mean"] for r in ok if r.get("shape_error_mean") is not None]),
    )


def tag_rows(rows: list[dict], runs) -> list[dict]:
    """Each row with its scenario's name and whether its squads have a formation to keep."""
    from swarmnav.experiments.sweep import scenario_of

    shapes: dict[str, tuple[bool, str]] = {}
    out = []
    for row, run in zip(rows, runs, strict=True):
        if run.source not in shapes:
            scn = scenario_of(run.source, run.seed, run.controller, run.overrides)
            # a shape's formation kept is its shape's (a queue's: every follower at its spacing)
            key = "formation_kept_fraction" if scn.formation.shape == "queue" else "shape_kept_fraction"
            shapes[run.source] = (scn.squad_size > 1, key)
        has, key = shapes[run.source]
        out.append({**row, "scenario_name": run.source, "has_formation": has, "kept_key": key})
    return out


def write_leaderboard(rows: list[dict], controllers: Sequence[str], scenarios: Sequence[str], seeds: int,
                      directory: Path) -> list[Path]:  # fmt: skip
    """``leaderboard.md``, ``leaderboard.csv`` and ``leaderboard.png`` (runs.parquet comes from the sweep)."""
    overall = sorted((standing(c, [r for r in rows if r["controller"] == c]) for c in controllers), key=Standing.key)
    cells = {(c, s): standing(c, [r for r in rows if r["controller"] == c and r["scenario_name"] == s])
             for c in controllers for s in scenarios}  # fmt: skip
    md = directory / "leaderboard.md"
    md.write_text(leaderboard_markdown(overall, cells, scenarios, seeds))
    csv_path = directory / "leaderboard.csv"
    with csv_path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["rank", "controller", "scenario", "runs", "failed", "collisions_mean", "collisions_ci95",
                    "all_arrived_share", "formation_kept_mean", "formation_kept_ci95", "time_to_destination_s",
                    "energy_kJ_per_drone", "stalled_drone_s", "shape_error_mean"])  # fmt: skip
        for rank, st in enumerate(overall, start=1):
            for scenario, one in [("all", st)] + [(s, cells[(st.controller, s)]) for s in scenarios]:
                w.writerow([rank, st.controller, scenario, one.runs, one.failed, one.collisions.mean,
                            one.collisions.half_width, one.arrived.mean, one.kept.mean, one.kept.half_width,
                            one.time.mean, one.energy.mean, one.stalled.mean, one.shape.mean])  # fmt: skip
    return [md, csv_path, leaderboard_figure(cells, controllers, scenarios, directory / "leaderboard.png")]


def leaderboard_markdown(overall: list[Standing], cells, scenarios: Sequence[str], seeds: int) -> str:
    def head(key: str, per: str = "", unit: str | None = None) -> str:
        m = measure(key)
        unit = m.unit if unit is None else unit
        return m.label + per + (f" ({unit})" if unit and unit != "share" else "")

    columns = [head("collisions", " per run"), head("all_arrived"), head("formation_kept_fraction"),
               head("time_to_destination_s"), head("energy_J", " per drone", "kJ"), head("stalled_time_s"),
               head("shape_error_mean")]
    lines = [
        "| rank | controller | " + " | ".join(columns) + " | runs (failed) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for rank, st in enumerate(overall, start=1):
        lines.append(f"| {rank} | {st.controller} | {st.collisions.text()} | {st.arrived.text()} | {st.kept.text()} | "
                     f"{st.time.text()} | {st.energy.text()} | {st.stalled.text()} | {st.shape.text()} | "
                     f"{st.runs} ({st.failed}) |")  # fmt: skip
    per = ["", "Per scenario (collisions per run / all arrived / formation kept):", "",
           "| controller | " + " | ".join(markdown_cell(s) for s in scenarios) + " |",
           "| --- |" + " --- |" * len(scenarios)]  # fmt: skip
    for st in overall:
        row = [st.controller]
        for s in scenarios:
            c = cells[(st.controller, s)]
            kept = f"{c.kept.mean:.2f}" if c.kept.mean is not None else "—"
            row.append(f"{c.collisions.mean:.2f} / {c.arrived.mean:.2f} / {kept}" if c.collisions.mean is not None
                       else "—")  # fmt: skip
        per.append("| " + " | ".join(markdown_cell(x) for x in row) + " |")
    return (
        "# Leaderboard\n\n"
        + "\n".join(lines)
        + "\n"
        + "\n".join(per)
        + f"\n\nSeeds 0–{seeds - 1} of every scenario (`stress`: the random stress worlds 0–{seeds - 1}). Ranked "
        "safety first: fewest collisions per run, then the share of runs in which every drone arrived, then the "
        "formation kept (single-drone squads have none), then the time to destination over the runs that arrived, "
        "then the energy per drone. Stalled: drone-seconds per run spent slower than 0.5 m/s short of the goal "
        "(not ranked). ± is the 95 % confidence half-width over runs (Student's t).\n"
    )


def leaderboard_figure(cells, controllers: Sequence[str], scenarios: Sequence[str], path: Path) -> Path:
    """Collisions per run against formation kept: a point per controller and scenario, 95 % CIs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6))
    markers = "osD^v<>phX*"
    for k, c in enumerate(controllers):
        xs, ys, xe, ye, names = [], [], [[], []], [[], []], []
        for s in scenarios:
            st = cells[(c, s)]
            if st.kept.mean is None or st.collisions.mean is None:
                continue
            kept, hits = st.kept.mean, st.collisions.mean
            kept_hw, hits_hw = st.kept.half_width or 0.0, st.collisions.half_width or 0.0
            xs.append(kept)
            ys.append(hits)
            # a share lies in [0, 1] and a count is at least 0: the interval is cut where they end
            xe[0].append(min(kept_hw, kept))
            xe[1].append(min(kept_hw, 1.0 - kept))
            ye[0].append(min(hits_hw, hits))
            ye[1].append(hits_hw)
            names.append(s)
        bars = ax.errorbar(xs, ys, xerr=xe, yerr=ye, fmt=markers[k % len(markers)], capsize=3, label=c, alpha=0.8)
        for x, y, s in zip(xs, ys, names, strict=True):
            ax.annotate(s, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=6,
                        color=bars.lines[0].get_color())  # fmt: skip
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(bottom=-0.03 * max(1.0, ax.get_ylim()[1]))
    ax.set_xlabel("formation kept (share of the run after forming)")
    ax.set_ylabel("collisions per run")
    ax.set_title("Each controller on each scenario: mean ± 95 % CI over seeds")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
