"""Shape: how far a squad's formation is from the shape it flies, whatever its place, turn or size.

The *similarity error* is Swarm-Formation's (Quan et al., ICRA 2022; ``swarm_graph.cpp``): the
squared Frobenius distance ``||L - L*||²`` between the symmetric normalized Laplacians of the
complete graphs of the drones' positions and of their places in the shape, each edge weighted by
its squared length (``A_ij = |p_i - p_j|²``, ``L = I - D^-1/2 A D^-1/2``). It does not change
when the formation moves, turns or scales; it does when drones swap places.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


@njit(cache=True)
def laplacian(points, out):
    """The symmetric normalized Laplacian of the complete graph on ``points`` (n, 2), edges
    weighted by squared length, into ``out`` (n, n)."""
    n = points.shape[0]
    for i in range(n):
        degree = 0.0
        for j in range(n):
            dx = points[i, 0] - points[j, 0]
            dy = points[i, 1] - points[j, 1]
            out[i, j] = dx * dx + dy * dy
            degree += out[i, j]
        out[i, i] = degree  # kept on the diagonal until every degree is known
    for i in range(n):
        for j in range(n):
            if i != j:
                out[i, j] = -out[i, j] / math.sqrt(out[i, i] * out[j, j]) if out[i, i] * out[j, j] > 0.0 else 0.0
    for i in range(n):
        out[i, i] = 1.0


@njit(cache=True)
def similarity_error(points, want, scratch):
    """``||L(points) - want||²``, ``want`` the Laplacian of the places (:func:`laplacian`);
    ``scratch`` (n, n) is worked in."""
    laplacian(points, scratch)
    n = points.shape[0]
    total = 0.0
    for i in range(n):
        for j in range(n):
            d = scratch[i, j] - want[i, j]
            total += d * d
    return total


def shape_tolerance(points: np.ndarray, tolerance: float) -> float:
    """The kept band of :func:`similarity_error` for ``points``: the most
    error of the shape with every drone ``tolerance`` off its place, over eight turns of a fixed
    pattern of directions (the golden angle apart). The error is scale-free, so one band in
    metres would be loose for a wide shape and tight for a small one; this one is a drone's
    ``tolerance`` for every shape."""
    n = len(points)
    if n < 3:
        return 0.0  # two points have one distance: every pair is the same shape
    want = np.empty((n, n))
    laplacian(points, want)
    golden = math.pi * (3.0 - math.sqrt(5.0))
    worst = 0.0
    got = np.empty((n, n))
    for turn in range(8):
        theta = golden * np.arange(n) + turn * math.pi / 4.0
        moved = points + tolerance * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        worst = max(worst, similarity_error(moved, want, got))
    return worst


# Squads larger than this have no shape error: its cost grows with the square of the size.
MAX_SHAPE = 64
# columns of each squad's shape window
(FIRST, SIZE, BAND_SHAPE, BAND_COLUMN, STREAK, FORMED, WINDOW, KEPT, ERROR_AFTER, WANT_FOLD, WANT_SCALE,
 CHANGE_FROM, RESTORING, RESTORES, RESTORE_MAX, RESHAPES, RESHAPING, SETTLE) = range(18)  # fmt: skip
COLUMNS = 18
# columns of each drone's: the slot error's sum and count, and this step's slot and shape errors
SLOT_SUM, SLOT_N, SLOT_NOW, SHAPE_NOW = range(4)
DRONE_COLUMNS = 4


class ShapeAccumulator(NamedTuple):
    """The shape family's accumulator (:func:`fold_shape`)."""

    squads: np.ndarray  # (S, COLUMNS) float64
    drones: np.ndarray  # (N, DRONE_COLUMNS) float64
    places: np.ndarray  # (N, 2) float64: each drone's place in its squad's shape (Fleet.places)
    column: np.ndarray  # (N, 2) float64: and in the column
    points: np.ndarray  # (MAX_SHAPE, 2) scratch: a squad's positions
    wanted: np.ndarray  # (MAX_SHAPE, 2) scratch: the places it is to fly
    want: np.ndarray  # (MAX_SHAPE, MAX_SHAPE) scratch: their Laplacian
    got: np.ndarray  # (MAX_SHAPE, MAX_SHAPE) scratch


def new_shape(squad: np.ndarray, places: np.ndarray, column: np.ndarray, tolerance: float,
              band: float | None = None, settle: float = 0.0) -> ShapeAccumulator:  # fmt: skip
    """The accumulator for drones in squads ``squad`` (N,) (consecutive runs) at ``places`` and
    ``column`` (N, 2); ``band``: the kept band of the shape error (None: from ``tolerance``,
    :func:`shape_tolerance`); ``settle`` (s): how long a reshape may take
    before its steps count against the kept fraction."""
    n_squads = int(squad.max()) + 1 if squad.size else 0
    cells = np.zeros((max(n_squads, 1), COLUMNS))
    cells[:, STREAK] = cells[:, FORMED] = cells[:, CHANGE_FROM] = -1
    cells[:, WANT_SCALE] = 1.0
    cells[:, SETTLE] = settle
    for s in range(n_squads):
        members = np.flatnonzero(squad == s)
        cells[s, FIRST], cells[s, SIZE] = members[0], members.size
        cells[s, BAND_SHAPE] = band if band is not None else shape_tolerance(places[members], tolerance)
        cells[s, BAND_COLUMN] = band if band is not None else shape_tolerance(column[members], tolerance)
    drones = np.zeros((squad.shape[0], DRONE_COLUMNS))
    drones[:, SLOT_NOW] = drones[:, SHAPE_NOW] = np.nan
    return ShapeAccumulator(cells, drones, np.ascontiguousarray(places, dtype=np.float64),
                            np.ascontiguousarray(column, dtype=np.float64), np.zeros((MAX_SHAPE, 2)),
                            np.zeros((MAX_SHAPE, 2)), np.zeros((MAX_SHAPE, MAX_SHAPE)),
                            np.zeros((MAX_SHAPE, MAX_SHAPE)))  # fmt: skip


@njit(cache=True, inline="always")
def measured(i, active, with_squads, arrived):
    """Whether drone ``i`` is measured this step: flying, and with squads not yet arrived (a
    squad that arrived hovers in formation, which is no formation kept)."""
    return active[i] and not (with_squads and arrived[i])


@njit(cache=True)
def fold_slots(swarm, active, with_squads, shape, acc):
    """Each follower's slot error this step: its distance from its place in the shape, from its
    metric leader's position and heading (``shape.metric_offset``)."""
    pos, heading = swarm.position, swarm.heading
    drones = acc.drones
    for i in range(pos.shape[0]):
        drones[i, SLOT_NOW] = np.nan
        j = swarm.metric_leader[i]
        if j < 0 or not measured(i, active, with_squads, swarm.arrived):
            continue
        c, s = math.cos(heading[j]), math.sin(heading[j])
        f, left = shape.metric_offset[i, 0], shape.metric_offset[i, 1]
        dx = pos[j, 0] + f * c - left * s - pos[i, 0]
        dy = pos[j, 1] + f * s + left * c - pos[i, 1]
        e = math.sqrt(dx * dx + dy * dy)
        drones[i, SLOT_NOW] = e
        drones[i, SLOT_SUM] += e
        drones[i, SLOT_N] += 1.0


@njit(cache=True)
def fold_shape(k, dt, swarm, active, with_squads, shape, acc):
    """Each squad's similarity error this step against the places its head has it fly (the
    designed shape, scaled or folded: core/reshape.py), and its window: formed at the first
    second within the band; then each step kept or not, but for the first ``SETTLE`` seconds of a
    *reshape*, from a head's change of what it wants until the squad flies it within the band,
    which are counted apart (``shape_reshaping_s``; a restore's, ``shape_restore_max_s``)."""
    fold_slots(swarm, active, with_squads, shape, acc)
    cells, drones = acc.squads, acc.drones
    for q in range(cells.shape[0]):
        first, size = int(cells[q, FIRST]), int(cells[q, SIZE])
        head = -1
        fold = scale = 0.0
        m = 0
        for i in range(first, first + size):
            drones[i, SHAPE_NOW] = np.nan
            if not measured(i, active, with_squads, swarm.arrived):
                continue
            if head < 0:  # the squad's first drone still measured: its fold and scale are the squad's
                head = i
                fold, scale = shape.fold[head], shape.scale[head]
            if size <= MAX_SHAPE:
                acc.points[m, 0], acc.points[m, 1] = swarm.position[i, 0], swarm.position[i, 1]
                for c in range(2):
                    acc.wanted[m, c] = (1.0 - fold) * scale * acc.places[i, c] + fold * acc.column[i, c]
                m += 1
        if head < 0:
            continue
        want_fold, want_scale = shape.want_fold[head], shape.want_scale[head]
        if want_fold != cells[q, WANT_FOLD] or want_scale != cells[q, WANT_SCALE]:
            restoring = want_fold == 0.0 and want_scale == 1.0
            if not restoring and cells[q, WANT_FOLD] == 0.0 and cells[q, WANT_SCALE] == 1.0:
                cells[q, RESHAPES] += 1.0
            cells[q, WANT_FOLD], cells[q, WANT_SCALE] = want_fold, want_scale
            cells[q, CHANGE_FROM] = k
            cells[q, RESTORING] = 1.0 if restoring else 0.0
        if m < 3:
            continue  # two drones are always in shape: one distance, no shape
        points, wanted = acc.points[:m], acc.wanted[:m]
        laplacian(wanted, acc.want[:m, :m])
        error = similarity_error(points, acc.want[:m, :m], acc.got[:m, :m])
        for i in range(first, first + size):
            if measured(i, active, with_squads, swarm.arrived):
                drones[i, SHAPE_NOW] = error
        within = error <= (1.0 - fold) * cells[q, BAND_SHAPE] + fold * cells[q, BAND_COLUMN]
        if cells[q, FORMED] < 0:
            if not within:
                cells[q, STREAK] = -1
                continue
            if cells[q, STREAK] < 0:
                cells[q, STREAK] = k
            if (k - cells[q, STREAK]) * dt < 1.0 - 1e-9:
                continue
            cells[q, FORMED] = cells[q, STREAK]
        if cells[q, CHANGE_FROM] >= 0:  # reshaping
            since = (k - cells[q, CHANGE_FROM]) * dt
            if not (within and fold == want_fold and scale == want_scale):
                cells[q, RESHAPING] += 1.0
                if since < cells[q, SETTLE]:
                    continue
            else:
                if cells[q, RESTORING] == 1.0:
                    cells[q, RESTORES] += 1.0
                    cells[q, RESTORE_MAX] = max(cells[q, RESTORE_MAX], since)
                cells[q, CHANGE_FROM] = -1.0
        cells[q, WINDOW] += 1.0
        cells[q, ERROR_AFTER] += error
        if within:
            cells[q, KEPT] += 1.0


def squad_shape(cells: np.ndarray, q: int, dt: float) -> dict:
    """Squad ``q``'s shape measures."""
    row = cells[q]
    formed = row[FORMED] >= 0
    return {
        "shape_formation_time_s": float(row[FORMED] * dt) if formed else None,
        "shape_kept_fraction": float(row[KEPT] / row[WINDOW]) if formed and row[WINDOW] else None,
        "shape_error_mean": float(row[ERROR_AFTER] / row[WINDOW]) if formed and row[WINDOW] else None,
        "shape_band": float(row[BAND_SHAPE]),
        "reshapes": int(row[RESHAPES]),
        "shape_reshaping_s": float(row[RESHAPING] * dt),
        "shape_restores": int(row[RESTORES]),
        "shape_restore_max_s": float(row[RESTORE_MAX]) if row[RESTORES] else None,
    }


def finalize_shape(acc: ShapeAccumulator, dt: float) -> dict:
    """The run's shape measures: one squad's own; over squads, the last to form, the mean kept
    fraction and error of those formed, every reshape, and the longest restore."""
    per = [squad_shape(acc.squads, q, dt) for q in range(acc.squads.shape[0])]
    if len(per) == 1:
        return per[0]
    formed = [p for p in per if p["shape_formation_time_s"] is not None]
    times = [p["shape_formation_time_s"] for p in per]
    restores = [p["shape_restore_max_s"] for p in per if p["shape_restore_max_s"] is not None]
    return {
        "shape_formation_time_s": None if None in times else max(times),
        "shape_kept_fraction": float(np.mean([p["shape_kept_fraction"] for p in formed])) if formed else None,
        "shape_error_mean": float(np.mean([p["shape_error_mean"] for p in formed])) if formed else None,
        "shape_band": float(np.mean([p["shape_band"] for p in per])),
        "reshapes": sum(p["reshapes"] for p in per),
        "shape_reshaping_s": float(np.mean([p["shape_reshaping_s"] for p in per])),
        "shape_restores": sum(p["shape_restores"] for p in per),
        "shape_restore_max_s": max(restores) if restores else None,
    }


def drone_shape(acc: ShapeAccumulator, i: int) -> dict:
    n = acc.drones[i, SLOT_N]
    return {"mean_slot_error_m": float(acc.drones[i, SLOT_SUM] / n) if n else None}
