"""The compiled path and the pure-Python path (NUMBA_DISABLE_JIT=1) give the same results, bit for
bit: ``swarmnav run``'s interpreted first run (:mod:`swarmnav.cli.tiers`) relies on it."""

import json
import os
import subprocess
import sys

import pytest

from swarmnav.controllers import BUILTINS

RUN = """
import json, sys, swarmnav
scn = swarmnav.load_scenario("gap", ["swarm.count=3", "duration=4", "sensors.obstacle.beams=9",
                                     "swarm.spawn.region=[[250, 230], [300, 270]]"])
r = swarmnav.simulate(scn, controller=sys.argv[1], seed=5)
t = r.trajectory
timing = ("wall_time_s", "decision_us_mean", "decision_us_p99", "execution")
print(json.dumps({c: t.column(c).to_pylist() for c in t.column_names}
                 | {"events": r.events, "metrics": {k: v for k, v in r.metrics.items() if k not in timing}}))
"""


def run(controller: str, jit: bool) -> dict:
    env = dict(os.environ)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", RUN, controller], capture_output=True, text=True, env=env,
                          timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("controller", list(BUILTINS))
def test_same_results_with_and_without_jit(controller):
    compiled, python = run(controller, True), run(controller, False)
    assert compiled.keys() == python.keys()
    for key in compiled:
        assert compiled[key] == python[key], key
