"""swarmnav's speed on this machine, printed as one table (``--json`` for machine reading).

- ``paper``: steps per second and the real-time factor (simulated seconds per wall second),
  median of ``--repeat`` warm runs, for each built-in controller;
- ``fleet`` at N drones and M obstacles: agent-steps per second, ms per step and the peak
  resident memory of a fresh process running it (the sizes with ``--sizes``);
- ``swarmnav run paper`` as whole processes: the first one in an empty numba cache (interpreted
  while the kernels compile in the background, ``swarmnav.cli.tiers``), the time until that
  compilation is done, a warm run, and a first run with ``--jit always`` (compilation first).

``wall_time_s`` in ``metrics.json`` is what is timed for the in-process numbers: the simulation
itself, without start-up, compilation or writing files. Usage::

    python benchmarks/run.py                 # everything but N = 100,000
    python benchmarks/run.py --sizes 100,1000,10000,100000 --json
    python benchmarks/run.py --fleet-only --sizes 10000     # swarmnav and RVO2 at N = 10,000
    python benchmarks/run.py --fleet-only --sizes 10000 --obstacles 10,1000 --controllers orca-exact,orca,direct,coaware

Each fleet row is followed by RVO2's at the same N and M and the ratio of the two, measured in the
same run (``--no-rvo2`` leaves them out): the ``pyrvo`` wheel (``pip install -e '.[bench]'``),
which runs on one thread, and, once ``python benchmarks/build_rvo2.py`` has built it, RVO2 at its
best: the same source compiled here with its own OpenMP, on one thread and on every core.
``--controllers coaware,orca`` times swarmnav's ``orca`` beside it, ORCA against ORCA, and
``orca-exact`` the same ``orca`` on RVO2's own work (:func:`same_work`).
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
extra = json.loads(sys.argv[6]) if len(sys.argv) > 6 else []
side = max(1000, int((n * 1600) ** 0.5))  # keeps the spawn strip's density the same at every N
scn = swarmnav.load_scenario("fleet", [f"swarm.count={n}", f"obstacle_field.count={m}", f"arena.width={side}",
                                       f"arena.height={side}", f"duration={steps * 0.05}", f"record_every={every}",
                                       *extra])
if len(sys.argv) > 7:  # warm up first: the run's own compilation is not timed anyway, but its caches are
    swarmnav.simulate(scn, seed=1, controller=controller)
r = swarmnav.simulate(scn, seed=1, controller=controller)
m_ = r.metrics
# VmHWM is this process's own peak; getrusage's ru_maxrss also counts the parent's at the fork
hwm = [line for line in open("/proc/self/status") if line.startswith("VmHWM")]
rss = int(hwm[0].split()[1]) / 1024 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"steps": m_["steps"], "wall": m_["wall_time_s"], "rss_mb": rss}))
"""


# RVO2 itself (pyrvo, a binding of RVO2 2.0.3: the `bench` extra) on the same fleet world: the same
# spawn, each agent flying to its squad's destination, the field's circles as circumscribed regular
# polygons of --rvo2-sides sides (RVO2 knows only polygons), swarmnav orca's parameters (controllers/orca.py: tau 5 s,
# tau_obst 2 s, neighbour distance 60 m, 10 neighbours, radius width/2 + f_s). Only doStep is timed:
# setting each agent's preferred velocity from Python is left out, which favours RVO2.
RVO2_CHILD = """
import json, math, sys, time, numpy as np, pyrvo, swarmnav
from swarmnav.core.world import build_world, circumscribed
n, m, steps, sides = map(int, sys.argv[1:5])
side = max(1000, int((n * 1600) ** 0.5))
scn = swarmnav.load_scenario("fleet", [f"swarm.count={n}", f"obstacle_field.count={m}", f"arena.width={side}",
                                       f"arena.height={side}", f"duration={steps * 0.05}"])
world = build_world(scn, 1)
drone = scn.swarm.drone
sim = pyrvo.RVOSimulator()
sim.set_time_step(scn.dt)
sim.set_agent_defaults(60.0, 10, 5.0, 2.0, drone.width / 2 + scn.safety.safe_distance, drone.max_speed)
for x, y in world.spawn:
    sim.add_agent((float(x), float(y)))
for circle in world.field_circles:
    sim.add_obstacle(circumscribed(circle, sides))
sim.process_obstacles()
goal = world.destination
cruise = drone.cruise_speed
spent = cpu = 0.0
for _ in range(steps):
    for i in range(n):
        p = sim.get_agent_position(i)
        px, py = (p.x, p.y) if hasattr(p, "x") else p
        gx, gy = goal[i, 0] - px, goal[i, 1] - py
        d = math.hypot(gx, gy)
        k = cruise / d if d > cruise * scn.dt else 0.0
        sim.set_agent_pref_velocity(i, (gx * k, gy * k))
    tick, cpu_tick = time.perf_counter(), time.process_time()
    sim.do_step()
    spent += time.perf_counter() - tick
    cpu += time.process_time() - cpu_tick  # every thread's: OpenMP's too
print(json.dumps({"steps": steps, "wall": spent, "cpu": cpu, "module": pyrvo.__file__}))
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


# RVO2 three ways: the wheel, and the build of build_rvo2.py (when there) on one thread and on all
RVO2_OPENMP = Path(__file__).resolve().parent / ".rvo2-openmp"


def rvo2_builds(openmp: Path) -> list[tuple[str, Path | None, int | None]]:
    """(label, the directory its pyrvo is imported from, its OpenMP threads) of each RVO2 to time:
    the environment's wheel (None: as installed), and build_rvo2.py's build in ``openmp`` if it is
    there, on one thread and on every core (None: OpenMP's default)."""
    builds: list[tuple[str, Path | None, int | None]] = [("RVO2 (pyrvo wheel, 1 thread)", None, None)]
    if (openmp / "pyrvo").is_dir():
        builds += [("RVO2 (built here, OpenMP, 1 thread)", openmp, 1),
                   (f"RVO2 (built here, OpenMP, {os.cpu_count()} threads)", openmp, None)]  # fmt: skip
    return builds


def fleet_speed(
    sizes: list[int],
    obstacles: list[int],
    steps: int,
    controllers: tuple[str, ...] = ("coaware",),
    rvo2: Path | None = RVO2_OPENMP,
    sides: int = 16,
) -> list[dict]:
    """swarmnav's ``controllers`` on fleet N, M for every size and obstacle count, each (N, M)
    followed by RVO2's rows (``rvo2``: where build_rvo2.py put its OpenMP build; None: no RVO2)."""
    rows = []
    for n in sizes:
        for m in obstacles:
            ours = {}
            for controller in controllers:
                row = swarmnav_speed(n, m, steps, controller, sides)
                rows.append(row)
                if "agent_steps_per_s" in row:
                    ours[controller] = row["agent_steps_per_s"]
            if rvo2 is not None:
                rows += [rvo2_speed(n, m, steps, ours, sides, build) for build in rvo2_builds(rvo2)]
    return rows


# ``--controllers orca-exact``: orca on RVO2's work, RVO2's own perception and none of our limits.
# The obstacles within RVO2's reach (tau_obst * max_speed + radius: orca's 2 s, 14 m/s, 0.25 + 2 m),
# as they are (sensors.obstacle.model: exact), the field's circles as RVO2's polygons; its 10
# neighbours within 60 m; acceleration and turns unlimited, as RVO2's agents take their new
# velocity at once. swarmnav still checks contacts, arrivals and metrics at every step.
def same_work(sides: int) -> list[str]:
    return ["sensors.obstacle.model=exact", f"obstacle_field.sides={sides}", "sensors.obstacle.range=30.25",
            "sensors.neighbour.range=60", "sensors.neighbour.max_neighbours=10", "swarm.drone.max_accel=1e9",
            "swarm.drone.max_turn_rate=1e9"]  # fmt: skip


def swarmnav_speed(n: int, m: int, steps: int, controller: str, sides: int = 16) -> dict:
    """One fleet row: ``controller`` on fleet N, M in a fresh process (FLEET_CHILD); a name ending
    in ``-exact`` is that controller on :func:`same_work`."""
    case = f"fleet N={n} M={m}" + ("" if controller == "coaware" else f", {controller}")
    name, exact = (controller[: -len("-exact")], True) if controller.endswith("-exact") else (controller, False)
    extra = json.dumps(same_work(sides) if exact else [])
    done = subprocess.run([sys.executable, "-c", FLEET_CHILD, str(n), str(m), str(steps), "20", name, extra],
                          capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    if done.returncode != 0:
        return {"case": case, "error": done.stderr.strip().splitlines()[-1]}
    out = json.loads(done.stdout.strip().splitlines()[-1])
    return {"case": case, "controller": controller, "agent_steps_per_s": out["steps"] * n / out["wall"],
            "ms_per_step": 1000 * out["wall"] / out["steps"], "peak_rss_mb": out["rss_mb"],
            "steps": out["steps"]}  # fmt: skip


def rvo2_speed(n: int, m: int, steps: int, ours: dict, sides: int = 16, build=("RVO2", None, None)) -> dict:
    """RVO2 on fleet N, M (RVO2_CHILD) as ``build`` (one of :func:`rvo2_builds`), and each of
    ``ours`` (controller: agent-steps/s) over RVO2's."""
    label, pyrvo_dir, threads = build
    case = f"  {label} N={n} M={m}"
    environment = dict(os.environ)
    if pyrvo_dir is not None:
        # in front of the caller's PYTHONPATH (a worktree's swarmnav, say), not in its place
        environment["PYTHONPATH"] = os.pathsep.join(p for p in (str(pyrvo_dir), os.environ.get("PYTHONPATH")) if p)
    if threads is not None:
        environment["OMP_NUM_THREADS"] = str(threads)
    done = subprocess.run([sys.executable, "-c", RVO2_CHILD, str(n), str(m), str(steps), str(sides)],
                          capture_output=True, text=True, cwd=ROOT, env=environment)  # fmt: skip
    if done.returncode != 0:
        return {"case": case, "error": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if pyrvo_dir is not None and not Path(out["module"]).resolve().is_relative_to(pyrvo_dir.resolve()):
        return {"case": case, "error": f"timed the pyrvo in {out['module']}, not the one in {pyrvo_dir}"}
    theirs = out["steps"] * n / out["wall"]
    return {"case": case, "agent_steps_per_s": theirs, "ms_per_step": 1000 * out["wall"] / out["steps"],
            "cores_busy": out["cpu"] / out["wall"], "ratio": {c: v / theirs for c, v in ours.items()}}  # fmt: skip


def process_times() -> list[dict]:
    """``swarmnav run paper`` as whole processes, each first run in an empty numba cache of its own
    (``NUMBA_CACHE_DIR``, which also holds swarmnav.cli.tiers' stamps): the default first run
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
    parser.add_argument("--no-rvo2", action="store_true", help="leave out RVO2's rows (pyrvo: the bench extra)")
    parser.add_argument("--controllers", default="coaware", help="swarmnav's controllers timed on the fleet")
    parser.add_argument("--rvo2-openmp", type=Path, default=RVO2_OPENMP, help="build_rvo2.py's RVO2 (if built)")
    parser.add_argument("--fleet-only", action="store_true", help="only the fleet rows (and RVO2's)")
    parser.add_argument("--rvo2-sides", type=int, default=16, help="RVO2's polygon for each circular obstacle")
    args = parser.parse_args()
    rows = [] if args.fleet_only else paper_speed(args.repeat)
    rows += fleet_speed(
        [int(x) for x in args.sizes.split(",")],
        [int(x) for x in args.obstacles.split(",")],
        args.steps,
        controllers=tuple(args.controllers.split(",")),
        rvo2=None if args.no_rvo2 else args.rvo2_openmp,
        sides=args.rvo2_sides,
    )
    if not args.fleet_only:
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
    if not args.no_rvo2 and not (args.rvo2_openmp / "pyrvo").is_dir():
        print(f"RVO2 with OpenMP is not built in {args.rvo2_openmp}: python benchmarks/build_rvo2.py adds its rows")
    print(
        f"{'case':56} {'steps/s':>12} {'x real time':>12} {'agent-steps/s':>14} {'ms/step':>9} {'peak MB':>9} {'s':>7}"
        f" {'cores busy':>10}  swarmnav / RVO2"
    )
    for r in rows:

        def f(key, fmt, r=r):
            return format(r[key], fmt) if key in r else ""

        ratios = ", ".join(f"{c} {v:.2f}" for c, v in r.get("ratio", {}).items())
        print(
            f"{r['case']:56} {f('steps_per_s', ',.0f'):>12} {f('real_time_factor', ',.0f'):>12} "
            f"{f('agent_steps_per_s', ',.0f'):>14} {f('ms_per_step', '.2f'):>9} {f('peak_rss_mb', ',.0f'):>9} "
            f"{f('seconds', '.1f'):>7} {f('cores_busy', '.1f'):>10}  {ratios}{r.get('error', '')}"
        )


if __name__ == "__main__":
    main()
