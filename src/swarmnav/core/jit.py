"""numba's switches, in one place: how swarmnav's kernels are compiled, and when the per-drone
loops run on every core. Each switch says why, with the number that justifies it."""

from __future__ import annotations

import types

import numba
from numba import njit
from numba.core import cgutils
from numba.core import types as nbtypes
from numba.extending import intrinsic
from numba.typed.listobject import _list_getitem_borrowed

from swarmnav.core.records import Parallel, Serial

# The decorator of the hot path's functions that only read and write arrays they are handed:
# they never allocate an array and never return one (numba refuses the first at compile time;
# the second would free an array its caller still holds, so keep to it), and call no numpy
# function or method (numba compiles those with the caller's settings, and some, such as
# ``a.min()``, then fail to compile, depending on what was compiled first). Compiled without
# numba's reference counting, which otherwise increments and decrements the count of every
# array argument on each call: that was a third of `paper`'s run time (benchmarks/RESULTS.md).
# No C-callable wrapper either (only `cfunc` users need one): a third of a second of the first run.
borrowing = njit(cache=True, _nrt=False, no_cfunc_wrapper=True)
# The same rules, for small helpers inlined where they are used (no compilation of their own, and
# no call): they take their caller's settings.
borrowing_inline = njit(cache=True, _nrt=False, no_cfunc_wrapper=True, inline="always")


# For the functions that only compiled code calls: no CPython wrapper either. A wrapper unboxes every
# array of every record argument, and compiling those wrappers cost the cold compile seconds for
# nothing; calling such a function from Python crashes, so only kernels call them.
compiled_only = njit(cache=True, _nrt=False, no_cfunc_wrapper=True, no_cpython_wrapper=True)


@intrinsic
def borrowed_item(typingctx, items, index):
    """Item ``index`` of the typed list ``items``, with no reference counting, for a
    ``compiled_only`` loop over many records (the batched worlds of swarmnav.envs): a typed list's
    getitem counts a reference up and down on every array of its item, 107 ns for a record of five
    arrays against 2.5 ns borrowed, and a world holds 114. The list must outlive the loop."""
    item_type = items.item_type
    signature = item_type(items, nbtypes.intp)

    def codegen(context, builder, sig, args):
        getitem_sig, getitem = _list_getitem_borrowed._defn(typingctx, items, nbtypes.intp)
        _, optional = cgutils.unpack_tuple(builder, getitem(context, builder, getitem_sig, args))
        return context.make_helper(builder, nbtypes.Optional(item_type), value=optional).data

    return signature, codegen


if numba.config.DISABLE_JIT:

    def borrowed_item(items, index):  # noqa: F811 - interpreted, the list is a Python list
        return items[index]


def _twin(function, suffix: str):
    """The Python function behind ``function`` under another name: numba's cache keys a compiled
    function on its name (not on how it was compiled), so a twin of the same name would load the
    other's machine code, without the wrapper Python needs to call it (a crash)."""
    source = getattr(function, "py_func", function)
    twin = types.FunctionType(source.__code__, source.__globals__, source.__name__ + suffix, source.__defaults__,
                              source.__closure__)  # fmt: skip
    twin.__qualname__ = source.__qualname__ + suffix
    twin.__doc__ = source.__doc__
    twin.__module__ = source.__module__
    return twin


def callable_copy(function):
    """A twin of the ``compiled_only`` ``function`` that Python can call too (for the engine's
    step-by-step path around a Python controller), compiled only if Python calls it."""
    if numba.config.DISABLE_JIT:
        return function
    return borrowing(_twin(function, "_from_python"))


def uncached_copy(function):
    """A twin of the borrowing ``function`` that numba compiles in each process and never caches
    (for a loop that inlines a user's kernel: the package's cache is keyed on swarmnav's sources
    only, so it would serve a stale loop after the user's kernel changed)."""
    if numba.config.DISABLE_JIT:
        return function
    return njit(_nrt=False, no_cfunc_wrapper=True)(_twin(function, "_uncached"))


def inlined_copy(function):
    """An inlined twin of the borrowing ``function``, for the one-thread loops (a call per drone
    costs; inlining the whole chunk into its one caller does not).

    The parallel loops call the function itself, never an inlined twin, and never touch a
    record's fields in their body: numba 0.68 loses what a parallel loop's body writes into an
    array reached through a record (a field of a tuple argument, or of a tuple built in the
    body), while a function called from the body writes through the same record as it should."""
    if numba.config.DISABLE_JIT:
        return function  # a plain function
    return borrowing_inline(_twin(function, "_inline"))


# Whether the per-drone loops (sensing, decisions) may run on all cores. Results do not depend
# on it: every drone's row is written by one iteration only, and noise is keyed, not drawn.
PARALLEL = True
# Swarms smaller than this stay on one thread: starting numba's threads costs some
# microseconds per loop, more than a few drones' work (`paper` ran 36k steps/s on one thread,
# 26k on two; fleet N = 10,000 208k agent-steps/s on one, 352k on two).
PARALLEL_FROM = 256


def drone_split(n: int) -> Serial | Parallel:
    """How the per-drone loops over ``n`` drones run.

    The compiled step is specialised on the class of the answer, so a run of a small swarm never
    compiles the parallel kernels (numba's parallel lowering is its slowest compilation).
    """
    threads = numba.get_num_threads()
    if not PARALLEL or n < PARALLEL_FROM or threads < 2:
        return Serial()
    return Parallel(min(n, threads))
