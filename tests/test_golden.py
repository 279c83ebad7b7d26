"""Golden digests: the trajectories, events and metrics of a fixed set of runs, stored in
``tests/golden.json``, must not change. A change meant to alter behaviour records new digests in
the same commit (``python tests/test_golden.py --update``) and says why in its message.

The runs: every built-in scenario × coaware, forcefield, direct, orca, cbf, vasarhelyi, olfati × seeds
0 and 1, but those that would repeat another; the paths no such run takes (coaware-literal, a Python
controller, the safety filter, landing squads, a lossy and delayed neighbour channel); a 300-drone
fleet (the all-threads kernels); and 12 random stress worlds with faults (half with range noise).
Every measure of metrics.json is hashed but the machine's timings (swarmnav.testing.run_digests).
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


# runs that would repeat another bit for bit: crossing's spawn is a fixed circle and it has no
# noise, so its seed changes nothing; direct ignores obstacles, so forest flies as paper does
REPEATS = {("crossing", 1), ("forest", "direct")}
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "my_controllers.py"


def _paths_no_builtin_runs() -> list[tuple[str, object, str, int]]:
    """The paths of the engine that no built-in with a built-in controller takes."""
    load = swarmnav.load_scenario
    return [
        ("paper/coaware-literal/0", "paper", "coaware-literal", 0),
        ("crossing/coaware-literal/0", "crossing", "coaware-literal", 0),
        # a Python controller, stepped from Python every step
        ("paper/python-pursuit/2", "paper", f"{EXAMPLE}:Pursuit", 2),
        ("gap/direct-with-cbf-filter/0", load("gap", ["controller.safety_filter=cbf"]), "direct", 0),
        ("fleet-land/coaware/1", load("fleet", ["swarm.count=20", "duration=120", "on_arrival=land"]), "coaware", 1),
        ("paper-lossy-channel/coaware/3",
         load("paper", ["sensors.neighbour.loss=0.3", "sensors.neighbour.delay=4"]), "coaware", 3),
    ]  # fmt: skip


def cases() -> list[tuple[str, object, str, int]]:
    """(case name, scenario, controller, seed) of every golden run."""
    out = []
    for name in swarmnav.builtin_names():
        for controller in CONTROLLERS:
            for seed in SEEDS:
                if (name, seed) not in REPEATS and (name, controller) not in REPEATS:
                    out.append((f"{name}/{controller}/{seed}", name, controller, seed))
    out += _paths_no_builtin_runs()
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
