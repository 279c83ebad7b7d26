"""Many runs and what they add up to: ``compare`` (controllers head to head on the same seeds)
and ``paper`` (the paper's experiment, docs/paper.md: Table 2, Figures 4-7 and a plain report).

Running is kept apart from recording (Mesa's ``batch_run``): :func:`run_batch` returns the
:class:`~swarmnav.result.Result` of each (controller, seed), and the functions below turn those
into tables, figures and text.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmnav.result import Result
from swarmnav.scenarios.model import Scenario

# the paper's Table 2, drones 2..5
PAPER_SIGMA_BEFORE = {2: 10.5430785734, 3: 5.0412687286, 4: 11.1664821141, 5: 36.9613886179}
PAPER_SIGMA_AFTER = {2: 7.0531634715, 3: 3.1362290768, 4: 3.128475562, 5: 3.5387336333}

# Student's t, two-sided 95 %, by degrees of freedom (normal beyond 30)
_T95 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042]  # fmt: skip


def t95(df: int) -> float:
    return _T95[df - 1] if 1 <= df <= len(_T95) else 1.96


def _one(job: tuple[Scenario, str, int]) -> Result:
    from swarmnav.controllers import make_controller
    from swarmnav.engine import Simulation

    scenario, controller, seed = job
    params = scenario.controller.params if controller == scenario.controller.name else {}
    return Simulation(scenario, make_controller(controller, params), seed).run()


def run_batch(
    scenario: Scenario,
    controllers: Sequence[str],
    seeds: Sequence[int],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, list[Result]]:
    """Every controller on every seed, in parallel over local cores; results in seed order.

    Args:
        scenario: the scenario to run.
        controllers: registered controller names.
        seeds: the seeds, the same for every controller.
        workers: processes to use (default: the number of cores; 1 runs in this process).
        progress: called as ``progress(runs_done, runs_total)`` as runs finish.
    """
    # seed by seed, the controllers taking turns: the first jobs, one per worker, then compile
    # different controllers side by side (a worker later loads the others' from numba's cache),
    # not the same one on every core at once
    jobs = [(scenario, c, s) for s in seeds for c in controllers]
    workers = workers or os.cpu_count() or 1
    results: list[Result | None] = [None] * len(jobs)
    if workers <= 1 or len(jobs) == 1:
        for k, job in enumerate(jobs):
            results[k] = _one(job)
            if progress is not None:
                progress(k + 1, len(jobs))
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            futures = {pool.submit(_one, job): k for k, job in enumerate(jobs)}
            for done, future in enumerate(as_completed(futures), start=1):
                results[futures[future]] = future.result()
                if progress is not None:
                    progress(done, len(jobs))
    out: dict[str, list[Result]] = {c: [] for c in controllers}
    for (_, c, _), r in zip(jobs, results, strict=True):
        out[c].append(r)
    return out


def _followers(m: dict) -> list[dict]:
    return [v for v in m["per_drone"].values() if v["sigma_before"] is not None]


def _mean_or_none(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


# what compare reports: (column, unit, value of one run)
MEASURES: list[tuple[str, str, callable]] = [
    ("collisions", "", lambda m: m["obstacle_collisions"] + m["drone_collisions"]),
    ("arrived", "share", lambda m: m["arrived"] / max(1, m["drones"])),
    ("min clearance", "m", lambda m: m["min_obstacle_clearance_m"]),
    ("min separation", "m", lambda m: m["min_separation_m"]),
    ("arrival time", "s", lambda m: m["time_to_destination_s"]),
    ("formation time", "s", lambda m: m["formation_time_s"]),
    ("formation kept", "share", lambda m: m["formation_kept_fraction"]),
    ("sigma1", "m", lambda m: _mean_or_none([f["sigma_before"] for f in _followers(m)])),
    ("sigma2", "m", lambda m: _mean_or_none([f["sigma_after"] for f in _followers(m)])),
    ("mean |d - spacing|", "m", lambda m: _mean_or_none([f["mean_spacing_error_m"] for f in _followers(m)])),
    (
        "mean |d - spacing| after formation",
        "m",
        lambda m: _mean_or_none([f["mean_spacing_error_after_m"] for f in _followers(m)]),
    ),
    ("path length", "m", lambda m: float(np.mean([v["path_length_m"] for v in m["per_drone"].values()]))),
    ("energy", "kJ", lambda m: m["energy_J"] / 1000.0),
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


def comparison_table(results: dict[str, list[Result]]) -> list[dict[str, object]]:
    """One row per measure, one column per controller (an :class:`Estimate` each)."""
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


# --- the paper's experiment ------------------------------------------------------------------


def table2(results: dict[str, list[Result]]) -> list[dict[str, object]]:
    """σ1 and σ2 of drones 2-5 per controller: mean and standard deviation over seeds."""
    rows = []
    for drone in (2, 3, 4, 5):
        row: dict[str, object] = {
            "drone": drone,
            "paper_sigma1": PAPER_SIGMA_BEFORE[drone],
            "paper_sigma2": PAPER_SIGMA_AFTER[drone],
        }
        for controller, runs in results.items():
            for key, label in (("sigma_before", "sigma1"), ("sigma_after", "sigma2")):
                vals = [r.metrics["per_drone"][str(drone)][key] for r in runs]
                vals = [v for v in vals if v is not None]
                row[f"{controller}_{label}_mean"] = float(np.mean(vals)) if vals else None
                row[f"{controller}_{label}_sd"] = float(np.std(vals, ddof=1)) if len(vals) > 1 else None
                row[f"{controller}_{label}_n"] = len(vals)
        rows.append(row)
    return rows


def table2_cell(row: dict[str, object], controller: str, label: str) -> str:
    """One cell of Table 2: mean ± standard deviation over seeds (— where no seed has the value)."""
    m, sd = row[f"{controller}_{label}_mean"], row[f"{controller}_{label}_sd"]
    if m is None:
        return "—"
    return f"{m:.2f} ± {sd:.2f}" if sd is not None else f"{m:.2f}"


def write_table2(rows: list[dict[str, object]], controllers: Sequence[str], directory: Path) -> list[Path]:
    csv_path = directory / "table2.csv"
    keys = list(rows[0])
    with csv_path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: "" if v is None else v for k, v in row.items()})

    cell = table2_cell
    head = "| UAV | paper σ1 | paper σ2 | " + " | ".join(f"{c} σ1 | {c} σ2" for c in controllers) + " |"
    lines = [head, "|" + " --- |" * (3 + 2 * len(controllers))]
    for row in rows:
        lines.append(
            f"| {row['drone']} | {row['paper_sigma1']:.2f} | {row['paper_sigma2']:.2f} | "
            + " | ".join(f"{cell(row, c, 'sigma1')} | {cell(row, c, 'sigma2')}" for c in controllers)
            + " |"
        )
    md_path = directory / "table2.md"
    md_path.write_text(
        "\n".join(lines)
        + "\n\nσ1: standard deviation of each follower's distance to its leader from the start to arrival; "
        "σ2: the same from `formation_time_s` on. Ours: mean ± standard deviation (SD) over seeds (m).\n"
    )
    return [csv_path, md_path]


def leader_distance_series(result: Result, follower: int) -> tuple[np.ndarray, np.ndarray]:
    """Time and distance from ``follower`` to the drone ahead of it."""
    from swarmnav.plots import leader_distances, series

    return leader_distances(series(result.trajectory), result.scenario)[follower]


def average_distance_series(result: Result) -> tuple[np.ndarray, np.ndarray]:
    """Time and the mean distance of the followers to their leaders."""
    from swarmnav.plots import leader_distances, series

    pairs = leader_distances(series(result.trajectory), result.scenario)
    common = None
    for t, _ in pairs.values():
        common = t if common is None else np.intersect1d(common, t)
    stacked = [np.interp(common, t, d) for t, d in pairs.values()]
    return common, np.mean(stacked, axis=0)


def paper_figures(results: dict[str, list[Result]], directory: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    from swarmnav.plots import figure4, figure5, series

    first = results["coaware"][0]
    per_drone = series(first.trajectory)
    title = f" (coaware, seed {first.seed})"
    paths = [directory / f"fig{k}.png" for k in (4, 5, 6, 7)]
    figure4(per_drone, first.scenario, paths[0], title)
    figure5(per_drone, paths[1], title)
    spacing = first.scenario.formation.spacing
    for path, getter, label, caption in (
        (paths[2], lambda r: leader_distance_series(r, 2), "distance 21 (m)", "Distance kept from UAV 2 to UAV 1"),
        (
            paths[3],
            average_distance_series,
            "mean distance to leader (m)",
            "Average distance between UAVs and their leaders",
        ),
    ):
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for controller, runs in results.items():
            t, d = getter(runs[0])
            ax.plot(t, d, lw=1.2, label=f"{controller} (seed {runs[0].seed})")
        ax.axhline(spacing, color="k", ls="--", lw=0.8, label="spacing")
        ax.set_ylim(0, 4 * spacing)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
        ax.set_title(caption)
        ax.legend()
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return paths


def paper_report(
    results: dict[str, list[Result]], rows2: list[dict[str, object]], comparison: list[dict[str, object]]
) -> str:
    """The plain-language report: where our numbers agree with the paper and where not."""
    seeds = [r.seed for r in results["coaware"]]
    by = {row["measure"]: row for row in comparison}
    lines = [
        "# The paper's experiment, reproduced",
        "",
        f"Scenario `paper` (700 × 500 m, 5 drones, a single obstacle, a passable gap, a too narrow gap and a wall "
        f"wider than the sensor's view), controllers {', '.join(results)}, seeds {seeds[0]}–{seeds[-1]} "
        f"({len(seeds)} runs each). Every number below is measured from these runs.",
        "",
        "## Table 2: σ1 and σ2",
        "",
    ]
    ok_each = []
    for row in rows2:
        s1, s2 = row["coaware_sigma1_mean"], row["coaware_sigma2_mean"]
        ok_each.append(s1 is not None and s2 is not None and s2 < s1)
    per_seed = []
    for r in results["coaware"]:
        fs = [(v["sigma_before"], v["sigma_after"]) for k, v in r.metrics["per_drone"].items() if k != "1"]
        per_seed.append(all(a is not None and b is not None and b < a for a, b in fs))
    lines.append(
        f"- **σ2 < σ1 for every follower under coaware** (the paper's claim): "
        f"{'holds' if all(ok_each) else 'does not hold'} on the means over seeds for drones "
        f"{', '.join(str(row['drone']) for row, ok in zip(rows2, ok_each, strict=True) if ok) or 'none'}; "
        f"it holds for all four followers in {sum(per_seed)} of {len(per_seed)} seeds."
    )
    ours = [row["coaware_sigma2_mean"] for row in rows2]
    paper = [row["paper_sigma2"] for row in rows2]
    lines.append(
        "- **σ2 values**: ours "
        + ", ".join("—" if v is None else f"{v:.2f}" for v in ours)
        + " m against the paper's "
        + ", ".join(f"{v:.2f}" for v in paper)
        + " m for drones 2–5. "
        + (
            "Ours are smaller: our queue holds its spacing more tightly once formed than the paper's did. "
            "The paper does not give its gains, speed profile or dynamics, so the absolute values are not "
            "expected to match; the ordering σ2 < σ1 is what carries over."
            if all(v is not None and v < p for v, p in zip(ours, paper, strict=True))
            else "They differ from the paper's; the paper does not give its gains, speed profile or dynamics."
        )
    )
    s1 = [row["coaware_sigma1_mean"] for row in rows2]
    lines.append(
        "- **σ1 values**: ours "
        + ", ".join("—" if v is None else f"{v:.2f}" for v in s1)
        + " m against the paper's "
        + ", ".join(f"{row['paper_sigma1']:.2f}" for row in rows2)
        + " m. σ1 is dominated by how far apart the drones spawn, which is random and not given in the paper."
    )
    lines += [
        "",
        "## Figures 6 and 7: distance keeping, coaware against forcefield",
        "",
        "Here and below, ± is the 95 % confidence half-width of the mean over seeds (Student's t); in Table 2 "
        "it is the standard deviation over seeds.",
        "",
    ]
    if "forcefield" in results:
        whole = by["mean |d - spacing|"]
        after = by["mean |d - spacing| after formation"]
        e_c, e_f = after["coaware"], after["forcefield"]
        better = e_c.mean is not None and e_f.mean is not None and e_c.mean < e_f.mean
        lines.append(
            f"- **mean |d − spacing| after formation**, averaged over followers and seeds: coaware {e_c.text()} m, "
            f"forcefield {e_f.text()} m. "
            + (
                "coaware keeps the distance better, as the paper's Figures 6–7 say."
                if better
                else "coaware does **not** keep the distance better than forcefield on this measure."
            )
        )
        lines.append(
            f"- over the whole run (joining included): coaware {whole['coaware'].text()} m, forcefield "
            f"{whole['forcefield'].text()} m. This measure favours a swarm that stops: a run that stalls keeps "
            "its queue tight while it hovers until `duration`, and those long still stretches dilute the error "
            "of the joining phase. Compare it only together with arrivals and run length."
        )
        for measure in ("collisions", "arrived", "arrival time", "formation kept", "sigma2", "min clearance"):
            row = by[measure]
            unit = row["unit"] or "count"
            lines.append(
                f"- {measure} ({unit}): coaware {row['coaware'].text()}, forcefield {row['forcefield'].text()}"
            )
        ff_arrived = by["arrived"]["forcefield"].mean
        if ff_arrived is not None and ff_arrived < 1.0:
            lines.append(
                "- The force-field baseline does not always arrive: like [9] it reacts to an obstacle only once both "
                "its edges are in view and fills narrow gaps, so at the wall (wider than the view) its drones meet "
                "the obstacle late and can stall in the potential's local minimum despite the tangential term; "
                "those runs end at `duration` and their distances count until then."
            )
    lines += [
        "",
        "## What differs from the paper",
        "",
        "- The paper's simulator, gains and drone dynamics are not published; ours are documented parameters "
        "(`swarmnav run paper` writes them all into `scenario.yaml`). Absolute numbers are ours, not the paper's.",
        "- Drones spawn at random in a 120 × 160 m region, so that most start within neighbour range of their "
        "leader; the fail-safe handles those that do not.",
        "",
        "Files: `table2.csv`, `table2.md`, `compare.csv`, `compare.md`, `fig4.png` … `fig7.png`.",
    ]
    return "\n".join(lines) + "\n"
