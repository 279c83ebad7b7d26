"""The compiled path and the pure-Python path (NUMBA_DISABLE_JIT=1) give the same results, bit for
bit: ``swarmnav run``'s interpreted first run (:mod:`swarmnav.cli.tiers`) relies on it."""

import json
import os
import subprocess
import sys

import pytest

from swarmnav.controllers import BUILTINS

# a world where every branch is taken within 20 s: the swarm starts just short of a circle, a gap
# between two rectangles and the paper's concave polygon; range noise and a lossy, delayed
# channel; one fault of every kind; contacts for the controllers that make them; arrival and landing.
# The ids are the drawn ones: the faults and contacts were placed for them
WORLD = [
    "swarm.spawn.region=[[196, 225], [226, 275]]", "swarm.spawn.assignment=drawn", "destination=[335, 240]",
    "duration=25",
    "sensors.obstacle.noise_std=0.3", "sensors.neighbour.loss=0.2", "sensors.neighbour.delay=2",
    "on_arrival=land", "wind={velocity: [0.8, -0.5], gusts: {intensity: 0.6, length_scale: 40}}",
    "obstacles.5={polygon: [[300, 150], [315, 150], [315, 200], [300, 200], [300, 185], [292, 175], [300, 165]]}",
    "faults=[{time: 2, drone: 3, kind: sensor_dropout, duration: 1}, "
    "{time: 3, drone: 4, kind: sensor_noise, duration: 2, noise_std: 0.8}, "
    "{time: 4, drone: 2, kind: comm_loss, duration: 2}, {time: 8, drone: 5, kind: stuck}, "
    "{time: 10, drone: 1, kind: lost}]",
]  # fmt: skip

RUN = """
import json, sys, swarmnav
from swarmnav.metrics.table import MACHINE
scn = swarmnav.load_scenario("paper", json.loads(sys.argv[2]))
r = swarmnav.simulate(scn, controller=sys.argv[1], seed=5)
t = r.trajectory
print(json.dumps({c: t.column(c).to_pylist() for c in t.column_names}
                 | {"events": r.events, "metrics": {k: v for k, v in r.metrics.items() if k not in MACHINE}}))
"""


def run(controller: str, jit: bool, extra: tuple[str, ...] = ()) -> dict:
    env = dict(os.environ)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", RUN, controller, json.dumps([*WORLD, *extra])], capture_output=True,
                          text=True, env=env, timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    ("controller", "extra"),
    [(name, ()) for name in BUILTINS] + [("direct", ("controller.safety_filter=cbf",))],
    ids=[*BUILTINS, "direct+cbf-filter"],
)
def test_same_results_with_and_without_jit(controller, extra):
    compiled, python = run(controller, True, extra), run(controller, False, extra)
    assert compiled.keys() == python.keys()
    for key in compiled:
        assert compiled[key] == python[key], key


def test_the_world_takes_the_branches_it_is_there_for():
    events = run("direct", True)["events"]
    assert {"fault", "obstacle_collision", "crash"} <= {e["event"] for e in events}
    events = run("direct", True, ("collisions.obstacle=pass", "collisions.drone=pass"))["events"]  # every fault
    assert {e["kind"] for e in events if e["event"] == "fault"} == {"lost", "stuck", "comm_loss", "sensor_dropout",
                                                                    "sensor_noise"}  # fmt: skip
    coaware = run("coaware", True)
    assert {"collision_aware", "avoidance", "hold", "stuck"} <= set(coaware["mode"])
    assert coaware["metrics"]["arrived"] > 0 and "arrival" in {e["event"] for e in coaware["events"]}
