"""swarmnav's speed on this machine, printed as one table (``--json`` for machine reading).

- ``paper``: steps per second and the real-time factor (simulated seconds per wall second),
  median of ``--repeat`` warm runs, for each built-in controller;
- ``fleet`` at N drones and M obstacles: agent-steps per second, ms per step and the peak
  resident memory of a fresh process running it (the sizes with ``--sizes``);
- ``swarmnav run paper`` as whole processes: the first one in an empty numba cache (interpreted
  while the kernels compile in the background, ``swarmnav.tiers``), the time until that
  compilation is done, a warm run, and a first run with ``--jit always`` (compilation first).

``wall_time_s`` in ``metrics.json`` is what is timed for the in-process numbers: the simulation
itself, without start-up, compilation or writing files. Usage::

    python benchmarks/run.py                 # everything but N = 100,000
    python benchmarks/run.py --sizes 100,1000,10000,100000 --json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FLEET_CHILD = """
import json, resource, sys, swarmnav
n, m, steps, every = map(int, sys.argv[1:5])
controller = sys.argv[5] if len(sys.argv) > 5 else None
side = max(1000, int((n * 1600) ** 0.5))  # keeps the spawn strip's density the same at every N
scn = swarmnav.load_scenario("fleet", [f"swarm.count={n}", f"obstacle_field.count={m}", f"arena.width={side}",
                                       f"arena.height={side}", f"duration={steps * 0.05}", f"record_every={every}"])
if len(sys.argv) > 6:  # warm up first: the run's own compilation is not timed anyway, but its caches are
    swarmnav.simulate(scn, seed=1, controller=controller)
r = swarmnav.simulate(scn, seed=1, controller=controller)
m_ = r.metrics
# VmHWM is this process's own peak; getrusage's ru_maxrss also counts the parent's at the fork
hwm = [line for line in open("/proc/self/status") if line.startswith("VmHWM")]
rss = int(hwm[0].split()[1]) / 1024 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"steps": m_["steps"], "wall": m_["wall_time_s"], "rss_mb": rss}))
"""


def paper_speed(repeat: int) -> list[dict]:
    import swarmnav

    rows = []
    scn = swarmnav.load_scenario("paper")
    for controller in ("coaware", "forcefield", "direct"):
        swarmnav.simulate(scn, controller=controller, seed=0)  # compile / load the cache
        rates, rt = [], []
        for seed in range(repeat):
            m = swarmnav.simulate(scn, controller=controller, seed=seed).metrics
            rates.append(m["steps"] / m["wall_time_s"])
            rt.append(m["sim_time_s"] / m["wall_time_s"])
        rows.append(
            {
                "case": f"paper, {controller}",
                "steps_per_s": statistics.median(rates),
                "real_time_factor": statistics.median(rt),
                "runs": repeat,
            }
        )
    return rows


def fleet_speed(sizes: list[int], obstacles: list[int], steps: int) -> list[dict]:
    rows = []
    for n in sizes:
        for m in obstacles:
            every = 20
            done = subprocess.run(
                [sys.executable, "-c", FLEET_CHILD, str(n), str(m), str(steps), str(every)],
                capture_output=True,
                text=True,
                cwd=ROOT,
            )
            if done.returncode != 0:
                rows.append({"case": f"fleet N={n} M={m}", "error": done.stderr.strip().splitlines()[-1]})
                continue
            out = json.loads(done.stdout.strip().splitlines()[-1])
            rows.append(
                {
                    "case": f"fleet N={n} M={m}",
                    "agent_steps_per_s": out["steps"] * n / out["wall"],
                    "ms_per_step": 1000 * out["wall"] / out["steps"],
                    "peak_rss_mb": out["rss_mb"],
                    "steps": out["steps"],
                }
            )
    return rows


def process_times() -> list[dict]:
    """``swarmnav run paper`` as whole processes, each first run in an empty numba cache of its own
    (``NUMBA_CACHE_DIR``, which also holds swarmnav.tiers' stamps): the default first run
    (``--jit auto``: interpreted while the kernels compile in the background), when that
    compilation is done, a warm run after it, and a first run that compiles first (``--jit always``)."""
    exe = shutil.which("swarmnav") or "swarmnav"
    env = {k: v for k, v in os.environ.items() if k not in ("SWARMNAV_JIT", "NUMBA_DISABLE_JIT")}
    rows = []

    def run(label: str, out: str, *extra: str) -> float:
        t = time.perf_counter()
        subprocess.run([exe, "run", "paper", "--out", out, *extra], capture_output=True, check=True, env=env)
        rows.append({"case": f"swarmnav run paper, {label}", "seconds": time.perf_counter() - t})
        return t

    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env["NUMBA_CACHE_DIR"] = cache
        t = run("first run (auto: interpreted)", f"{out}/a")

        def compiled() -> bool:  # the stamp, not the lock beside it
            return any(not p.suffix for p in Path(cache).rglob("swarmnav-compiled-coaware-serial-*"))

        while not compiled() and time.perf_counter() - t < 900:
            time.sleep(0.1)
        rows.append({"case": "  ... its background compile done", "seconds": time.perf_counter() - t})
        run("warm", f"{out}/b")
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env["NUMBA_CACHE_DIR"] = cache
        run("first run, --jit always", out, "--jit", "always")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000")
    parser.add_argument("--obstacles", default="10,1000")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = paper_speed(args.repeat)
    rows += fleet_speed(
        [int(x) for x in args.sizes.split(",")], [int(x) for x in args.obstacles.split(",")], args.steps
    )
    rows += process_times()
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cores": os.cpu_count(),
        "processor": platform.processor() or platform.machine(),
    }
    if args.json:
        print(json.dumps({"machine": machine, "rows": rows}, indent=2))
        return
    print(f"machine: {machine}")
    print(
        f"{'case':46} {'steps/s':>12} {'x real time':>12} {'agent-steps/s':>14} {'ms/step':>9} {'peak MB':>9} {'s':>7}"
    )
    for r in rows:

        def f(key, fmt, r=r):
            return format(r[key], fmt) if key in r else ""

        print(
            f"{r['case']:46} {f('steps_per_s', ',.0f'):>12} {f('real_time_factor', ',.0f'):>12} "
            f"{f('agent_steps_per_s', ',.0f'):>14} {f('ms_per_step', '.2f'):>9} {f('peak_rss_mb', ',.0f'):>9} "
            f"{f('seconds', '.1f'):>7} {r.get('error', '')}"
        )


if __name__ == "__main__":
    main()
