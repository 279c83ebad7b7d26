"""The compiled path and the pure-Python path (NUMBA_DISABLE_JIT=1) give the same trajectory."""

import json
import os
import subprocess
import sys

import numpy as np

RUN = """
import json, sys, swarmnav
scn = swarmnav.load_scenario("gap", ["swarm.count=3", "duration=4", "sensors.obstacle.beams=9",
                                     "swarm.spawn.region=[[250, 230], [300, 270]]"])
r = swarmnav.simulate(scn, seed=5)
t = r.trajectory
print(json.dumps({c: t.column(c).to_pylist() for c in ("t", "drone", "x", "y", "heading", "mode", "leader")}
                 | {"events": r.events}))
"""


def run(jit: bool) -> dict:
    env = dict(os.environ)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", RUN], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_same_trajectory_with_and_without_jit():
    compiled, python = run(True), run(False)
    assert compiled["drone"] == python["drone"] and compiled["mode"] == python["mode"]
    assert compiled["leader"] == python["leader"]
    for column in ("t", "x", "y", "heading"):
        assert np.allclose(compiled[column], python[column], rtol=0, atol=1e-9), column
    assert compiled["events"] == python["events"]
