"""compare and paper: the tables hold the runs' own numbers; every file is written."""

import csv

import numpy as np
import pytest

import swarmnav
from swarmnav.experiments.batches import Variant, comparison_table, estimate, run_batch, run_variants, write_comparison
from swarmnav.experiments.paper import (
    PaperRuns,
    ablation_rows,
    outcome,
    paper_figures,
    paper_report,
    table2,
    write_ablation,
    write_table2,
)

SEEDS = [0, 1]


@pytest.fixture(scope="module")
def batch():
    scn = swarmnav.load_scenario("paper", ["duration=60"])
    return run_batch(scn, ["coaware", "forcefield"], SEEDS, workers=1)


@pytest.fixture(scope="module")
def paper_runs():
    scn = swarmnav.load_scenario("paper", ["duration=60"])
    variants = [Variant("coaware", "coaware"), Variant("forcefield", "forcefield"),
                Variant("no cruise", "coaware", (("cruise", False),))]  # fmt: skip
    runs = run_variants(scn, variants, SEEDS, workers=1, keep_results=lambda v: v.label != "no cruise")
    return PaperRuns(scn, SEEDS, runs)


def test_estimate_is_mean_and_t_interval():
    e = estimate([1.0, 2.0, 3.0, None])
    assert e.mean == pytest.approx(2.0) and e.n == 3
    assert e.half_width == pytest.approx(4.303 * 1.0 / np.sqrt(3))


def test_compare_table_equals_the_runs(batch, tmp_path):
    rows = comparison_table(batch)
    by = {r["measure"]: r for r in rows}
    runs = batch["coaware"]
    assert by["collisions"]["coaware"].mean == pytest.approx(
        np.mean([r.metrics["obstacle_collisions"] + r.metrics["drone_collisions"] for r in runs])
    )
    assert by["energy"]["forcefield"].mean == pytest.approx(
        np.mean([r.metrics["energy_J"] / 1000 for r in batch["forcefield"]])
    )
    paths = write_comparison(rows, ["coaware", "forcefield"], tmp_path, "compare")
    assert all(p.exists() for p in paths)
    with paths[0].open() as f:
        table = {row["measure"]: row for row in csv.DictReader(f)}
    assert float(table["energy"]["coaware_mean"]) == pytest.approx(by["energy"]["coaware"].mean)
    md = paths[1].read_text()
    header = next(line for line in md.splitlines() if line.startswith("| measure"))
    separator = md.splitlines()[md.splitlines().index(header) + 1]
    assert header.replace("\\|", "").count("|") == separator.count("|"), "an unescaped | breaks the table"


def test_a_variant_runs_its_parameters(paper_runs):
    # the same seeds without the cruise mode fly differently once the queue has formed
    with_cruise = [r.metrics["per_drone"]["2"]["sigma_after"] for r in paper_runs.runs["coaware"]]
    without = [r.metrics["per_drone"]["2"]["sigma_after"] for r in paper_runs.runs["no cruise"]]
    assert with_cruise != without
    assert all(r.result is not None for r in paper_runs.runs["coaware"])
    assert all(r.result is None for r in paper_runs.runs["no cruise"])  # summaries only, as asked


def test_table2_and_ablation_hold_the_runs_numbers(paper_runs, tmp_path):
    rows = table2(paper_runs.controllers)
    sig = [r.metrics["per_drone"]["3"]["sigma_before"] for r in paper_runs.runs["coaware"]]
    assert rows[1]["drone"] == 3 and rows[1]["coaware_sigma1_mean"] == pytest.approx(np.mean(sig))
    assert rows[1]["coaware_sigma1_sd"] == pytest.approx(np.std(sig, ddof=1))
    ablation = ablation_rows(paper_runs)
    assert [row["label"] for row in ablation][1:] == ["no cruise"]
    o = outcome(paper_runs.runs["forcefield"])
    assert o.runs == len(SEEDS)
    assert o.obstacle_collisions == sum(r.metrics["obstacle_collisions"] for r in paper_runs.runs["forcefield"])
    files = write_table2(rows, list(paper_runs.controllers), tmp_path, len(SEEDS))
    files += write_ablation(ablation, tmp_path, len(SEEDS)) + paper_figures(paper_runs, tmp_path)
    assert all(p.exists() and p.stat().st_size > 0 for p in files)
    assert {p.name for p in files} >= {"table2.csv", "table2.md", "ablation.csv", "ablation.md",
                                       "fig4.png", "fig5.png", "fig6.png", "fig7.png"}  # fmt: skip
    with (tmp_path / "ablation.csv").open() as f:
        by = {row["variant"]: row for row in csv.DictReader(f)}
    assert int(by["no cruise"]["drone_collisions"]) == outcome(paper_runs.runs["no cruise"]).drone_collisions


def test_report_says_what_it_measured(paper_runs):
    rows = table2(paper_runs.controllers)
    report = paper_report(paper_runs, rows, ablation_rows(paper_runs))
    assert "σ2 < σ1" in report and "mean \\|d − spacing\\|" in report
    assert "standard deviation (SD)" in report and "95 % confidence" in report
    assert "(`cruise`): without it" in report
    arrived = sum(bool(r.metrics["all_arrived"]) for r in paper_runs.runs["forcefield"])
    assert f"| forcefield | {arrived} of {len(SEEDS)} |" in report
