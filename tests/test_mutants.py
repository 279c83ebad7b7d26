"""The mutation harness (benchmarks/mutants.py) itself: every mutant still applies to today's code,
and a mutant run against a behaviour test is killed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("mutants", ROOT / "benchmarks" / "mutants.py")
mutants = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mutants)


@pytest.mark.parametrize("mutant", mutants.MUTANTS, ids=lambda m: m.name)
def test_every_mutant_applies_to_the_code_as_it_is(mutant, tmp_path):
    source = mutants.PACKAGE / mutant.module
    (tmp_path / "swarmnav" / mutant.module).parent.mkdir(parents=True)
    (tmp_path / "swarmnav" / mutant.module).write_text(source.read_text())
    mutants.apply(mutant, tmp_path)
    assert (tmp_path / "swarmnav" / mutant.module).read_text() != source.read_text()


def test_the_behaviour_tests_named_exist():
    assert all((ROOT / t).exists() for t in mutants.BEHAVIOUR)
    assert len(mutants.MUTANTS) >= 25 and len({m.name for m in mutants.MUTANTS}) == len(mutants.MUTANTS)


def test_a_mutant_is_killed_and_the_unmutated_package_survives():
    by_name = {m.name: m for m in mutants.MUTANTS}
    tests = ("tests/test_rules.py",)
    outcome, reason, _ = mutants.run_mutant(by_name["merge-seen-gaps-only"], tests, 300)
    assert outcome == "killed" and "test_the_gap_rule" in reason
    assert mutants.run_mutant(mutants.Mutant("none", "__init__.py", "", "", ""), tests, 300)[0] == "survived"
