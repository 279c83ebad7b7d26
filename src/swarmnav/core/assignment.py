"""Which drone of a squad takes which place of its shape, so that each starts near its leader.

The paper assigns the drones' ids "before the mission is started" and does not say how. Drawn at
random, a queue's ids send each follower across the spawn region to a leader that may start on its
far side, and the drones behind it follow it there.
"""

from __future__ import annotations

import numpy as np

WINDOW = 32  # places apart (in order along the heading) that a move may span
SWEEPS = 20  # at most, of every move in the window; most squads settle in 2-4


def assign_places(spawn: np.ndarray, heading: np.ndarray, places: np.ndarray, ahead: np.ndarray) -> np.ndarray:
    """The spawn points reordered so that point ``k`` of the result takes place ``k``.

    ``places`` are ``(forward, left)`` in a frame whose forward axis is the unit ``heading``, and
    ``ahead[k]`` is the place that place ``k`` follows (-1 for the leader's). A follower pursues its
    leader, not a place in the shape, so the cost is the *link error*: how far each follower starts
    from where it should stand from its leader, summed. The points first take the places by the
    least summed squared distance, the shape put anywhere (moving it changes the sum by a term the
    same for every matching); for places on one line, that is the same order along it. Then, while
    a move lowers the cost, two places swap their points, or a run of a chain (each place following
    the one before) takes its points in reverse: the 2-opt move of a path, which uncrosses two links.
    """
    left = np.array([-heading[1], heading[0]])
    where = places[:, :1] * heading + places[:, 1:2] * left
    order = np.argsort(-places[:, 0], kind="stable")
    if np.any(places[:, 1]):
        taken = least_cost_matching(((where[:, None, :] - spawn[None, :, :]) ** 2).sum(axis=2))
    else:
        taken = np.empty(len(places), np.int64)
        taken[order] = np.argsort(-(spawn @ heading), kind="stable")
    k = np.flatnonzero(ahead >= 0)
    link = where[k] - where[ahead[k]]

    def cost(t: np.ndarray) -> float:
        r = spawn[t[k]] - spawn[t[ahead[k]]] - link
        return float(np.hypot(r[:, 0], r[:, 1]).sum())

    chained = np.zeros(len(places), bool)  # chained[j]: place j follows place j - 1
    chained[1:] = ahead[1:] == np.arange(len(places) - 1)
    best = cost(taken)
    for _ in range(SWEEPS):
        moved = False
        for x in range(len(order)):
            for y in range(x + 1, min(len(order), x + 1 + WINDOW)):
                for trial in _moves(taken, order[x], order[y], chained):
                    c = cost(trial)
                    if c < best - 1e-9:
                        taken, best, moved = trial, c, True
                        break
        if not moved:
            break
    return spawn[taken]


def _moves(taken: np.ndarray, a: int, b: int, chained: np.ndarray):
    """The assignments one move from ``taken`` between places ``a`` and ``b``, in the order tried:
    the run between them reversed, where it is a chain, then the two swapped."""
    lo, hi = min(a, b), max(a, b)
    if hi - lo > 1 and chained[lo + 1 : hi + 1].all():
        reversed_run = taken.copy()
        reversed_run[lo : hi + 1] = taken[lo : hi + 1][::-1]
        yield reversed_run
    swapped = taken.copy()
    swapped[a], swapped[b] = taken[b], taken[a]
    yield swapped


def least_cost_matching(cost: np.ndarray) -> np.ndarray:
    """The column each row takes in the matching of least summed ``cost`` (square, finite).

    The Hungarian method by shortest augmenting paths (Kuhn, Munkres; Jonker and Volgenant's
    form), O(n³): row by row, grow a tree of tight edges from the new row while lowering the dual
    potentials ``u`` and ``v``, until it reaches a free column, then flip the path found.
    """
    n = cost.shape[0]
    u = np.zeros(n + 1)
    v = np.zeros(n + 1)
    owner = np.zeros(n + 1, np.int64)  # owner[j]: the row (1-based) holding column j; column 0 is the root
    way = np.zeros(n + 1, np.int64)
    for row in range(1, n + 1):
        owner[0] = row
        j0 = 0
        reach = np.full(n + 1, np.inf)
        used = np.zeros(n + 1, bool)
        while True:
            used[j0] = True
            i0 = owner[j0]
            reduced = cost[i0 - 1] - u[i0] - v[1:]
            closer = ~used[1:] & (reduced < reach[1:])
            reach[1:][closer] = reduced[closer]
            way[1:][closer] = j0
            free_reach = np.where(used[1:], np.inf, reach[1:])
            j1 = int(np.argmin(free_reach)) + 1
            delta = free_reach[j1 - 1]
            u[owner[used]] += delta
            v[used] -= delta
            reach[~used] -= delta
            j0 = j1
            if owner[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            owner[j0] = owner[j1]
            j0 = j1
    column = np.empty(n, np.int64)
    column[owner[1:] - 1] = np.arange(n)
    return column
