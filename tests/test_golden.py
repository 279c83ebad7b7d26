"""Golden digests: the trajectories, events and metrics of a fixed set of runs, stored in
``tests/golden.json``, must not change. A change meant to alter behaviour records new digests in
the same commit (``python tests/test_golden.py --update``) and says why in its message.

The runs: every built-in scenario × coaware, forcefield, direct, orca, cbf, vasarhelyi, olfati × seeds
0 and 1; a 300-drone fleet (the all-threads kernels); and 12 random stress worlds with faults (half
with range noise).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import swarmnav
from swarmnav.experiments.stress import random_world
from swarmnav.testing import run_digests

GOLDEN = Path(__file__).with_name("golden.json")
CONTROLLERS = ("coaware", "forcefield", "direct", "orca", "cbf", "vasarhelyi", "olfati")
SEEDS = (0, 1)
FLEET = ["swarm.count=300", "obstacle_field.count=100", "duration=40"]
FLEET_CONTROLLERS = ("coaware", "direct", "orca")
STRESS_SEEDS = (3, 5, 8, 11, 13, 21, 34, 55, 89, 144, 233, 377)


def cases() -> list[tuple[str, object, str, int]]:
    """(case name, scenario, controller, seed) of every golden run."""
    out = []
    for name in swarmnav.builtin_names():
        for controller in CONTROLLERS:
            for seed in SEEDS:
                out.append((f"{name}/{controller}/{seed}", name, controller, seed))
    fleet = swarmnav.load_scenario("fleet", FLEET)
    for controller in FLEET_CONTROLLERS:
        out.append((f"fleet300/{controller}/2", fleet, controller, 2))
    for k, seed in enumerate(STRESS_SEEDS):
        noise = 0.3 if k % 2 else 0.0
        world = random_world(seed, noise)
        if not world.faults:  # every stress case has a fault: take the next seed that draws one
            world = next(w for s in range(seed * 1000, seed * 1000 + 50) if (w := random_world(s, noise)).faults)
        out.append((f"stress/{world.name}/noise{noise:g}", world, "coaware", world.seed))
    return out


def compute() -> dict[str, dict[str, str]]:
    results = {}
    for name, scenario, controller, seed in cases():
        results[name] = run_digests(swarmnav.simulate(scenario, controller=controller, seed=seed))
    return results


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())


def test_every_golden_case_is_recorded(golden):
    assert sorted(golden["digests"]) == sorted(name for name, *_ in cases())


@pytest.mark.parametrize(("name", "scenario", "controller", "seed"), cases(), ids=[c[0] for c in cases()])
def test_run_matches_its_golden_digests(golden, name, scenario, controller, seed):
    result = swarmnav.simulate(scenario, controller=controller, seed=seed)
    assert run_digests(result) == golden["digests"][name]


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit("usage: python tests/test_golden.py --update   (records the digests of the current code)")
    GOLDEN.write_text(json.dumps({"digests": compute()}, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}")
