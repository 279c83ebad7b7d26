"""compare and paper: the tables hold the runs' own numbers; every file is written."""

import csv

import numpy as np
import pytest

import swarmnav
from swarmnav.experiments import (
    comparison_table,
    estimate,
    paper_figures,
    paper_report,
    run_batch,
    table2,
    write_comparison,
    write_table2,
)


@pytest.fixture(scope="module")
def batch():
    scn = swarmnav.load_scenario("paper", ["duration=60"])
    return run_batch(scn, ["coaware", "forcefield"], [0, 1], workers=1)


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


def test_paper_outputs(batch, tmp_path):
    rows = table2(batch)
    sig = [r.metrics["per_drone"]["3"]["sigma_before"] for r in batch["coaware"]]
    assert rows[1]["drone"] == 3 and rows[1]["coaware_sigma1_mean"] == pytest.approx(np.mean(sig))
    files = write_table2(rows, ["coaware", "forcefield"], tmp_path) + paper_figures(batch, tmp_path)
    report = paper_report(batch, rows, comparison_table(batch))
    assert all(p.exists() and p.stat().st_size > 0 for p in files)
    assert {p.name for p in files} >= {"table2.csv", "table2.md", "fig4.png", "fig5.png", "fig6.png", "fig7.png"}
    assert "σ2 < σ1" in report and "mean |d − spacing|" in report
