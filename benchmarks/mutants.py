"""Deliberate bugs, each applied to a copy of the package, and whether a behaviour test catches it.

Every mutant is one exact text replacement in one module: the decision rules, the slot tracker,
geometry, sensing, the neighbour channel, contacts, the drone's motion and the metrics. Each is
run against :data:`BEHAVIOUR`, the tests that say what good behaviour is (the golden digests are
left out: they record whatever the code does). The tests run interpreted (``NUMBA_DISABLE_JIT=1``),
so that no mutant waits for a compilation; the interpreted path gives the compiled path's results
bit for bit (tests/test_compiled_vs_python.py).

    python benchmarks/mutants.py                 # every mutant, two at a time
    python benchmarks/mutants.py --only gap-edge-plus,slot-ahead
    python benchmarks/mutants.py --list

A mutant is *killed* when a test fails, *survives* when all pass. :data:`EQUIVALENT` lists the
mutants shown to change no behaviour, each with the reason. The report ends with the kill rate
over the mutants that are not equivalent.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "swarmnav"

# the behaviour tests: constructed scans and small worlds, fast when interpreted
BEHAVIOUR = (
    "tests/test_rules.py",
    "tests/test_geometry.py",
    "tests/test_sensors.py",
    "tests/test_dynamics.py",
    "tests/test_metrics.py",
    "tests/test_events.py",
    "tests/test_behaviour.py",
    "tests/test_coaware.py",
    "tests/test_literal.py",
    "tests/test_orca.py",
    "tests/test_forcefield.py",
    "tests/test_olfati.py",
    "tests/test_neighbours.py",
)


class Mutant(NamedTuple):
    name: str
    module: str  # under src/swarmnav
    old: str  # must occur exactly once in the module
    new: str
    what: str


MUTANTS: tuple[Mutant, ...] = (
    # --- geometry
    Mutant(
        "ray-circle-far-side",
        "core/geometry.py",
        "return -b - math.sqrt(disc)",
        "return -b + math.sqrt(disc)",
        "a beam meets a circle at its far side",
    ),
    Mutant(
        "ray-segment-too-long",
        "core/geometry.py",
        "u < 0.0 or u > 1.0",
        "u < 0.0 or u > 1.5",
        "a segment hit half its length beyond its end",
    ),
    Mutant(
        "segment-distance-unclamped",
        "core/geometry.py",
        "u = min(1.0, max(0.0, u))",
        "u = max(0.0, u)",
        "the distance to a segment measured to its line beyond the end",
    ),
    Mutant(
        "polygon-always-inside",
        "core/geometry.py",
        "inside = not inside",
        "inside = True",
        "one crossing makes a point inside a polygon",
    ),
    Mutant(
        "wrap-below-range", "core/geometry.py", "wrapped = x + turn", "wrapped = x", "an angle below -pi is not wrapped"
    ),
    Mutant(
        "cell-clamped-short",
        "core/geometry.py",
        "ix = min(grid.nx - 1, max(0, ix))",
        "ix = min(grid.nx - 2, max(0, ix))",
        "the grid's last column is never used",
    ),
    # --- sensing
    Mutant(
        "noise-past-range-kept",
        "sensors/range.py",
        "row[b] = np.inf if r > sensor.range else max(0.0, r)",
        "row[b] = r",
        "noise pushes a return past the range, or below zero, and it is kept",
    ),
    Mutant(
        "dropout-inverted",
        "sensors/range.py",
        "hash_uniform(seed, step, i, 2 * nb + b) < dropout",
        "hash_uniform(seed, step, i, 2 * nb + b) > dropout",
        "a beam drops out with 1 - dropout",
    ),
    Mutant(
        "leader-heard-too-far",
        "sensors/range.py",
        "<= neighbour_range * neighbour_range",
        "<= 4.0 * neighbour_range * neighbour_range",
        "the leader is heard at twice the neighbour range",
    ),
    Mutant(
        "leader-velocity-absolute",
        "sensors/range.py",
        "sensed.leader_velocity[i, 0] = vel[j, 0] - vel[i, 0]",
        "sensed.leader_velocity[i, 0] = vel[j, 0]",
        "the leader's velocity is not relative",
    ),
    Mutant(
        "beams-leftmost-first",
        "sensors/range.py",
        "return np.linspace(-half, half, beams)",
        "return np.linspace(half, -half, beams)",
        "beam 0 is the leftmost",
    ),
    # --- the neighbour channel
    Mutant(
        "heard-farthest-first",
        "sensors/neighbours.py",
        "while m > 0 and (d < dist[m - 1]",
        "while m > 0 and (d > dist[m - 1]",
        "the channel keeps the farthest, not the nearest",
    ),
    Mutant(
        "heard-ring-short",
        "sensors/neighbours.py",
        "for ring in range(hearing.cells + 1):",
        "for ring in range(hearing.cells):",
        "the search stops one ring early",
    ),
    # --- contacts
    Mutant(
        "drone-contact-deeper",
        "core/collisions.py",
        "math.sqrt(d_sq) - body_width < 0.0",
        "math.sqrt(d_sq) - body_width < -0.1",
        "two drones touch only 10 cm into each other",
    ),
    Mutant(
        "clearance-from-centre",
        "core/collisions.py",
        "memory.clearance[i] = d - body_width / 2.0",
        "memory.clearance[i] = d",
        "the clearance is measured from the drone's centre",
    ),
    Mutant(
        "obstacle-contact-at-centre",
        "core/collisions.py",
        "if d < touch:",
        "if d < 0.0:",
        "an obstacle contact needs the drone's centre inside",
    ),
    # --- motion and energy
    Mutant(
        "fly-the-command-sideways",
        "core/drones.py",
        "target = wanted * max(0.0, math.cos(error - turn))",
        "target = wanted",
        "the whole command is flown along a heading still turning",
    ),
    Mutant(
        "turn-unlimited",
        "core/drones.py",
        "turn = min(turn_limit, max(-turn_limit, error))",
        "turn = error",
        "the heading turns at any rate",
    ),
    Mutant(
        "accel-unlimited",
        "core/drones.py",
        "speed + min(accel_limit, max(-accel_limit, target - speed))",
        "speed + (target - speed)",
        "the speed changes at any rate",
    ),
    Mutant(
        "parasite-power-squared",
        "core/drones.py",
        "parasite = 0.5 * d0 * rho * s * A * v2 * v",
        "parasite = 0.5 * d0 * rho * s * A * v2",
        "the parasite power grows with v², not v³",
    ),
    # --- metrics
    Mutant(
        "spacing-error-one-sided",
        "metrics/formation.py",
        "if abs(e) > tolerance:",
        "if e > tolerance:",
        "a follower too close counts as in formation",
    ),
    Mutant(
        "formed-at-once",
        "metrics/formation.py",
        "(k - cells[STREAK_START]) * dt >= 1.0 - 1e-9",
        "(k - cells[STREAK_START]) * dt >= 0.0",
        "one step within tolerance counts as formed",
    ),
    Mutant(
        "clearance-max",
        "metrics/clearance.py",
        "cells[MIN_CLEAR] = min(cells[MIN_CLEAR], min_clear)",
        "cells[MIN_CLEAR] = min_clear",
        "the run's clearance is the last step's",
    ),
    # --- the slot tracker
    Mutant(
        "slot-ahead",
        "controllers/shared/slots.py",
        "return leader_x - spacing * c - shift * s",
        "return leader_x + spacing * c - shift * s",
        "the slot is ahead of the leader in x",
    ),
    Mutant(
        "lead-time-backward",
        "controllers/shared/slots.py",
        "slot[0] + params.lead_time * leader_velocity[0]",
        "slot[0] - params.lead_time * leader_velocity[0]",
        "the slot is led backward in time",
    ),
    Mutant(
        "no-feedforward",
        "controllers/shared/slots.py",
        "vx = slot.leader_vx + gain * (slot.target_x - px)",
        "vx = gain * (slot.target_x - px)",
        "a follower's preferred velocity omits its leader's",
    ),
    # --- coaware's rules
    Mutant(
        "hysteresis-flipped",
        "controllers/coaware/course.py",
        "dev_left > dev_right + hysteresis",
        "dev_left > dev_right - hysteresis",
        "a side taken on the left is left too easily",
    ),
    Mutant(
        "critical-late",
        "controllers/coaware/decision.py",
        "if E_collision > 0.0:",
        "if E_collision > 1.0:",
        "collision avoidance begins a metre inside R_c",
    ),
    Mutant(
        "aware-dwell-inverted",
        "controllers/coaware/decision.py",
        "s.t - memory.last_sensed[s.i] < params.aware_dwell",
        "s.t - memory.last_sensed[s.i] > params.aware_dwell",
        "an obstacle is probable long after it was sensed, not just after",
    ),
    Mutant(
        "eq1-gain-sign",
        "controllers/coaware/decision.py",
        "speed = s.slot.leader_speed + params.formation_gain * s.distance_error\n    # back_off",
        "speed = s.slot.leader_speed - params.formation_gain * s.distance_error\n    # back_off",
        "eq. 1 slows a follower that is too far",
    ),
    Mutant(
        "angular-error-ignored",
        "controllers/coaware/decision.py",
        "return max(E_distance, E_angular), distance_error",
        "return E_distance, distance_error",
        "E_formation ignores the angular error",
    ),
    Mutant(
        "stopping-limit-to-contact",
        "controllers/coaware/guards.py",
        "max(0.0, ahead - margin)",
        "max(0.0, ahead)",
        "the stopping limit lets a drone stop only at the obstacle itself",
    ),
    Mutant(
        "cruise-pull-away",
        "controllers/coaware/decision.py",
        "out_velocity[i, 0] = s.slot.leader_vx + params.cruise_gain * (s.slot.slot_x - s.x)",
        "out_velocity[i, 0] = s.slot.leader_vx - params.cruise_gain * (s.slot.slot_x - s.x)",
        "cruising pushes a follower away from its slot",
    ),
    Mutant(
        "tangent-line-flipped",
        "controllers/coaware/course.py",
        "return LEFT if wrap_angle(toward_destination - beta[b_near]) >= 0.0 else RIGHT",
        "return RIGHT if wrap_angle(toward_destination - beta[b_near]) >= 0.0 else LEFT",
        "an obstacle with no visible edge is passed away from the destination's side",
    ),
    Mutant(
        "leader-not-masked",
        "controllers/shared/edges.py",
        "if hx * hx + hy * hy < reach * reach:",
        "if hx * hx + hy * hy < 0.0:",
        "the returns on the leader's body are obstacles",
    ),
    Mutant(
        "keep-off-to-contact",
        "controllers/shared/common.py",
        "uy + math.sqrt(2.0 * brake * max(0.0, d - gap))",
        "uy + math.sqrt(2.0 * brake * max(0.0, d))",
        "a drone brakes to a stop only at the drone it keeps off",
    ),
    Mutant(
        "merge-seen-gaps-only",
        "controllers/shared/edges.py",
        "D_fs = norm(xb - xa, yb - ya)\n",
        "D_fs = 2.0 * norm(xb - xa, yb - ya)\n",
        "every gap is measured twice as wide",
    ),
    Mutant(
        "turn-guard-margin-zero",
        "controllers/coaware/guards.py",
        "    own = turn_clearance(rr, W.directions, turn, speed, rate, stop, margin)\n    if own >= margin:",
        "    own = turn_clearance(rr, W.directions, turn, speed, rate, stop, margin)\n    if own >= 0.0:",
        "the turn guard passes any turn that does not touch a return",
    ),
    Mutant(
        "side-never-forgotten",
        "controllers/coaware/course.py",
        "if s.t - memory.last_blocked[s.i] > params.side_memory:",
        "if s.t - memory.last_blocked[s.i] > 1e9:",
        "the side taken round an obstacle is kept for good",
    ),
    Mutant(
        "turn-one-way-never",
        "controllers/coaware/guards.py",
        "if abs(turn) <= 0.5 * math.pi or not on_the_spot(s, params):",
        "if True:",
        "a turn on the spot may reverse every step",
    ),
    # --- the baselines
    Mutant(
        "orca-full-responsibility",
        "controllers/shared/orca_core.py",
        "vx + 0.5 * u_x, vy + 0.5 * u_y",
        "vx + u_x, vy + u_y",
        "each agent takes the whole avoidance, not half",
    ),
)

# mutants shown to change no behaviour, and why (none so far)
EQUIVALENT: dict[str, str] = {}


def apply(mutant: Mutant, src: Path) -> None:
    """Write ``mutant`` into the package copy under ``src``; refuses one whose text is not there once."""
    path = src / "swarmnav" / mutant.module
    text = path.read_text()
    count = text.count(mutant.old)
    if mutant.name == "none":
        return
    if count != 1:
        raise SystemExit(f"mutant {mutant.name}: its text occurs {count} times in {mutant.module}, not once")
    path.write_text(text.replace(mutant.old, mutant.new))


def run_mutant(
    mutant: Mutant, tests: tuple[str, ...], timeout: float, package: Path = PACKAGE
) -> tuple[str, str, float]:
    """(outcome, the first failing test or a reason, seconds): outcome ``killed``, ``survived`` or
    ``timeout`` (counted as killed: the mutant hung a behaviour test). ``package``: the sources
    to mutate a copy of."""
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        src = Path(tmp) / "src"
        shutil.copytree(package, src / "swarmnav", ignore=shutil.ignore_patterns("__pycache__"))
        apply(mutant, src)
        env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_DISABLE_JIT": "1", "NUMBA_CACHE_DIR": str(Path(tmp) / "nc")}
        command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-W", "ignore", *tests]
        try:
            done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return "timeout", f"no result within {timeout:.0f} s", time.perf_counter() - started
    seconds = time.perf_counter() - started
    if done.returncode == 0:
        return "survived", "", seconds
    failed = [line.split(" ", 1)[1] for line in done.stdout.splitlines() if line.startswith(("FAILED ", "ERROR "))]
    return "killed", failed[0] if failed else done.stdout.strip().splitlines()[-1], seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="", help="comma-separated mutant names")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per mutant")
    parser.add_argument("--tests", default=",".join(BEHAVIOUR), help="comma-separated test paths")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    args = parser.parse_args(argv)
    chosen = MUTANTS
    if args.only:
        names = set(args.only.split(","))
        unknown = names - {m.name for m in MUTANTS}
        if unknown:
            parser.error(f"--only: no mutant named {', '.join(sorted(unknown))}")
        chosen = tuple(m for m in MUTANTS if m.name in names)
    if args.list:
        for m in chosen:
            print(f"{m.name:28s} {m.module:36s} {m.what}")
        return 0
    tests = tuple(args.tests.split(","))
    missing = [t for t in tests if not (ROOT / t.split("::")[0]).exists()]
    if missing:
        parser.error(f"--tests: no such test file {', '.join(missing)}")
    with tempfile.TemporaryDirectory(prefix="mutants-") as tmp:
        # the package as it is now, so that editing the sources while the mutants run changes nothing
        package = Path(tmp) / "swarmnav"
        shutil.copytree(PACKAGE, package, ignore=shutil.ignore_patterns("__pycache__"))
        return report(chosen, tests, args, package)


def report(chosen: tuple[Mutant, ...], tests: tuple[str, ...], args: argparse.Namespace, package: Path) -> int:
    outcome, reason, seconds = run_mutant(Mutant("none", "__init__.py", "", "", "the package as it is"), tests,
                                          args.timeout, package)  # fmt: skip
    if outcome != "survived":
        raise SystemExit(f"the behaviour tests fail without a mutant ({reason}): fix them first")
    print(f"{'baseline':9s} {'(no mutant)':28s} {seconds:6.1f} s  every behaviour test passes", flush=True)
    killed = survived = 0
    with ThreadPoolExecutor(args.jobs) as pool:
        outcomes = pool.map(lambda m: (m, *run_mutant(m, tests, args.timeout, package)), chosen)
        for m, outcome, reason, seconds in outcomes:
            if m.name in EQUIVALENT:
                print(f"{'equivalent':9s} {m.name:28s} {seconds:6.1f} s  {EQUIVALENT[m.name]}", flush=True)
                continue
            killed += outcome != "survived"
            survived += outcome == "survived"
            print(f"{outcome:9s} {m.name:28s} {seconds:6.1f} s  {reason or m.what}", flush=True)
    total = killed + survived
    print(f"\n{killed} of {total} killed ({100 * killed / max(total, 1):.0f} %), {len(EQUIVALENT)} equivalent")
    return 0 if survived == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
