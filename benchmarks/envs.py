"""The batched environment beside VMAS, on the same machine in one process: B worlds of 5 drones
with 31 range beams, random actions, in agent-steps per second (steps/s x worlds x agents), the
two alternating round by round after a warm-up, medians quoted; the PettingZoo API's env steps
per second at B = 1; and the memory of B worlds.

swarmnav flies ``open`` (five drones cross an empty arena: beams against the other drones, the
neighbour channel's 4 nearest, contacts, crashes, arrivals); VMAS flies ``navigation`` with 5
agents and 31 lidar rays, on the CPU with torch's two threads. VMAS is optional (the
``bench-vmas`` extra): without it only swarmnav's rows are printed.

    python benchmarks/envs.py --worlds 1,100,1000 --rounds 5
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
import tracemalloc

import numpy as np

from swarmnav.envs import BatchedEnv

AGENTS, RAYS = 5, 31


def swarmnav_rate(worlds: int, seconds: float, env: BatchedEnv | None = None) -> tuple[float, BatchedEnv]:
    env = env or BatchedEnv("open", worlds, duration=60.0)
    if env._worlds is None:
        env.reset(seed=0)
    rng = np.random.default_rng(0)
    limit = env.max_speed
    env.step(rng.uniform(-limit, limit, (worlds, AGENTS, 2)))
    steps, tick = 0, time.perf_counter()
    while time.perf_counter() - tick < seconds:
        env.step(rng.uniform(-limit, limit, (worlds, AGENTS, 2)))
        steps += 1
    return steps * worlds * AGENTS / (time.perf_counter() - tick), env


def vmas_env(worlds: int):
    import torch
    import vmas

    torch.set_num_threads(2)
    env = vmas.make_env("navigation", num_envs=worlds, device="cpu", continuous_actions=True, n_agents=AGENTS,
                        n_lidar_rays=RAYS, seed=0)  # fmt: skip
    env.reset()
    return env


def vmas_rate(worlds: int, seconds: float, env=None) -> tuple[float, object]:
    env = env or vmas_env(worlds)
    for _ in range(3):
        env.step([env.get_random_action(a) for a in env.agents])
    steps, tick = 0, time.perf_counter()
    while time.perf_counter() - tick < seconds:
        env.step([env.get_random_action(a) for a in env.agents])
        steps += 1
    return steps * worlds * AGENTS / (time.perf_counter() - tick), env


def pettingzoo_rate(seconds: float) -> float:
    from swarmnav.envs import parallel_env

    env = parallel_env("open", duration=60.0)
    env.reset(seed=0)
    action = np.array([3.0, 0.5], np.float32)
    steps, tick = 0, time.perf_counter()
    while time.perf_counter() - tick < seconds:
        env.step({a: action for a in env.agents})
        steps += 1
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - tick)


def memory_of(worlds: int) -> float:
    """MB the worlds' arrays hold, counted by tracemalloc from before they are built to after a step."""
    gc.collect()
    tracemalloc.start()
    env = BatchedEnv("open", worlds, duration=60.0)
    env.reset(seed=0)
    env.step(np.zeros((worlds, AGENTS, 2)))
    held = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    del env
    return held / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", default="1,100,1000", help="comma-separated B")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=3.0, help="timed per round and side")
    args = parser.parse_args()
    try:
        import vmas  # noqa: F401

        have_vmas = True
    except ImportError:
        have_vmas = False
        print("VMAS is not installed (pip install 'swarmnav[bench-vmas]'): swarmnav's rows only")
    print(f"{'B':>6} {'swarmnav':>14} {'VMAS':>14} {'ratio':>7}   rounds (agent-steps/s)")
    for worlds in [int(w) for w in args.worlds.split(",")]:
        ours, theirs = [], []
        env, peer = None, None
        for k in range(args.rounds):
            sides = ("swarmnav", "vmas") if k % 2 == 0 else ("vmas", "swarmnav")
            for side in sides:
                if side == "swarmnav":
                    rate, env = swarmnav_rate(worlds, args.seconds, env)
                    ours.append(rate)
                elif have_vmas:
                    rate, peer = vmas_rate(worlds, args.seconds, peer)
                    theirs.append(rate)
        mine = statistics.median(ours)
        other = statistics.median(theirs) if theirs else float("nan")
        print(f"{worlds:>6} {mine:>14,.0f} {other:>14,.0f} {mine / other:>6.2f}x   "
              f"{[round(r) for r in ours]} {[round(r) for r in theirs]}")  # fmt: skip
    rates = [pettingzoo_rate(args.seconds) for _ in range(args.rounds)]
    print(f"PettingZoo API, B = 1: median {statistics.median(rates):,.0f} env steps/s {[round(r) for r in rates]}")
    for worlds in (1000,):
        print(f"memory of {worlds:,} worlds: {memory_of(worlds):,.0f} MB")


if __name__ == "__main__":
    main()
