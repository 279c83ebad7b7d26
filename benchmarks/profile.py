"""Run a scenario many times so that ``perf`` can profile swarmnav's compiled code.

perf cannot name JIT-compiled functions by itself; this script compiles them in-process (numba's
on-disk cache is bypassed, cached code is not visible) and, before it exits, writes every
compiled function's address range to ``/tmp/perf-<pid>.map``, where perf looks for them.
Usage (the delay skips the compilation, about a minute)::

    perf record -D 75000 -o /tmp/perf.data python benchmarks/profile.py paper --runs 500
    perf report -i /tmp/perf.data --no-children --sort symbol
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time

import numba

_njit = numba.njit


def _njit_uncached(*args, **kwargs):
    kwargs.pop("cache", None)
    return _njit(*args, **kwargs)


numba.njit = _njit_uncached  # before swarmnav is imported

from numba.core.registry import CPUDispatcher  # noqa: E402

import swarmnav  # noqa: E402


def write_perf_map() -> int:
    """Write ``/tmp/perf-<pid>.map`` for every function compiled so far; returns their number."""
    addresses: dict[int, str] = {}
    for obj in gc.get_objects():
        if not isinstance(obj, CPUDispatcher):
            continue
        for compiled in obj.overloads.values():
            library = compiled.library
            for function in library._final_module.functions:
                if function.is_declaration:
                    continue
                address = library.get_pointer_to_function(function.name)
                if address:
                    addresses[address] = function.name
    items = sorted(addresses.items())
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as out:
        for k, (address, name) in enumerate(items):
            size = items[k + 1][0] - address if k + 1 < len(items) else 4096
            out.write(f"{address:x} {min(size, 1 << 20):x} {name}\n")
    return len(items)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--controller", default=None)
    parser.add_argument("--set", action="append", default=[], help="scenario override, as for swarmnav run")
    args = parser.parse_args()
    scenario = swarmnav.load_scenario(args.scenario, args.set)
    swarmnav.simulate(scenario, seed=0, controller=args.controller)  # compiles
    start = time.perf_counter()
    for k in range(args.runs):
        swarmnav.simulate(scenario, seed=k % 10, controller=args.controller)
    print(f"{args.runs} runs in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    print(f"{write_perf_map()} functions mapped in /tmp/perf-{os.getpid()}.map", file=sys.stderr)


if __name__ == "__main__":
    main()
