"""The one table of measures (swarmnav.metrics.table) against what a run writes and what the docs say."""

from pathlib import Path

import pytest

import swarmnav
from swarmnav.metrics.table import PER_DRONE, RUN, SQUAD, TABLES, markdown

DOCS = Path(__file__).resolve().parents[1] / "docs" / "outputs.md"


@pytest.fixture(scope="module")
def runs():
    squads = swarmnav.simulate(swarmnav.load_scenario("fleet", ["swarm.count=15", "duration=20"]), "direct", seed=2)
    faults = swarmnav.simulate("leader-loss", "direct", seed=1)
    return squads.metrics, faults.metrics


def test_every_key_a_run_writes_is_in_the_table_and_every_key_of_the_table_is_written(runs):
    squads, faults = runs
    run_keys = {m.key for m in RUN}
    assert set(squads) <= run_keys and set(faults) <= run_keys
    assert run_keys - {"error", "squads", "squad_summary"} <= set(faults)
    assert {"squads", "squad_summary"} <= set(squads)
    for metrics in runs:
        for entry in metrics["per_drone"].values():
            assert list(entry) == [m.key for m in PER_DRONE]
    for entry in squads["squads"].values():
        assert list(entry) == [m.key for m in SQUAD]


@pytest.mark.parametrize("name", list(TABLES))
def test_the_docs_show_the_table_as_it_is(name):
    table, head = TABLES[name]
    made = f"<!-- made by python -m swarmnav.metrics.table {name} -->\n" + markdown(table, head)
    assert made in DOCS.read_text(), f"docs/outputs.md: run `python -m swarmnav.metrics.table {name}` and paste it"
