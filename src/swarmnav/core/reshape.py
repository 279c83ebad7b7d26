"""Algorithm 3's new temporary formation: a shape that does not fit the opening ahead narrows, and
comes back once past it.

Each drone flies its shape at a *scale* ``σ`` (1: as designed) and a *fold* ``λ`` (0: the shape,
1: a column of the same drones at the spacing); its slot offset from the drone it follows is
``(1 - λ) σ (P_i - P_j) + λ (C_i - C_j)``, ``P`` the shape's places and ``C`` the column's
(core/shapes.py). The decision is each drone's own:

- A squad's **leader** (a drone that follows no one) reads its own scan. In its heading's frame,
  the returns ahead within ``lookahead`` and more than ``f_s + d_u/2`` to one side bound the room
  on that side, ``W_left`` and ``W_right``. An *opening* is room bounded on both sides: then the
  shape, whose places reach ``E_left`` and ``E_right`` to either side, needs
  ``σ = min((W_left - m) / E_left, (W_right - m) / E_right)``, ``m = f_s + d_u/2``. If that
  brings its nearest two places closer than ``min_spacing``, it folds into the column instead.
  Obstacles on one side only are not an opening: the followers bend round them (Algorithm 3).
- A narrower shape is taken at once; the designed shape comes back only once no opening has
  been seen for ``hold`` seconds (default: the time the column takes to pass at cruise speed).
- ``σ`` and ``λ`` move toward what is wanted at ``rate`` per second, so that slots glide.
- A **follower** flies the ``σ`` and ``λ`` of the drone it follows while it hears it, on the
  leader link with that link's range and faults, and passes them on; without it, it keeps its own.

Each change of what a leader wants is a ``reshape`` event: ``column``, ``scaled`` (with ``σ``) or
``restored``.
"""

from __future__ import annotations

import math

import numpy as np

from swarmnav.codes import ACTIVE, EV_RESHAPE, RESHAPE_COLUMN, RESHAPE_RESTORED, RESHAPE_SCALED
from swarmnav.core.events import raise_event
from swarmnav.core.jit import borrowing
from swarmnav.core.records import FormationState


@borrowing
def on_a_heard_drone(hx, hy, i, sensed, reach):
    """Whether the hit at ``(hx, hy)`` from drone ``i`` lies within ``reach`` of a drone it hears."""
    for k in range(sensed.neighbour_count[i]):
        dx = hx - sensed.neighbour_position[i, k, 0]
        dy = hy - sensed.neighbour_position[i, k, 1]
        if dx * dx + dy * dy < reach * reach:
            return True
    return False


@borrowing
def room_either_side(i, heading, sensed, beam_angles, reshape, reach):
    """(W_left, W_right) of drone ``i``: the least sideways distance of its returns ahead within
    ``lookahead`` and more than the margin to the left, and to the right (inf: none). A return on
    a drone it hears (within ``reach`` of one) is a squad-mate or a passer-by, not a wall."""
    left = np.inf
    right = np.inf
    ranges = sensed.ranges[i]
    for b in range(ranges.shape[0]):
        r = ranges[b]
        if not r < np.inf:
            continue
        ahead = r * math.cos(beam_angles[b])
        side = r * math.sin(beam_angles[b])
        if ahead <= 0.0 or ahead > reshape.lookahead or abs(side) <= reshape.margin:
            continue
        a = heading + beam_angles[b]
        if on_a_heard_drone(r * math.cos(a), r * math.sin(a), i, sensed, reach):
            continue
        if side > 0.0:
            left = min(left, side)
        else:
            right = min(right, -side)
    return left, right


@borrowing
def wanted_shape(i, heading, sensed, beam_angles, reshape, reach):
    """What squad head ``i`` wants of its shape from its returns: (fold, scale), ``reshape`` the
    :class:`~swarmnav.core.records.ReshapeParams`; (0, 1) when there is no opening."""
    margin = reshape.margin
    room_left, room_right = room_either_side(i, heading, sensed, beam_angles, reshape, reach)
    if room_left == np.inf or room_right == np.inf:
        return 0.0, 1.0
    need = 1.0
    if reshape.reach_left > 0.0:
        need = min(need, (room_left - margin) / reshape.reach_left)
    if reshape.reach_right > 0.0:
        need = min(need, (room_right - margin) / reshape.reach_right)
    if need >= 1.0:
        return 0.0, 1.0
    if need * reshape.nearest_pair < reshape.min_spacing:
        return 1.0, 1.0
    return 0.0, math.floor(max(need, 0.0) * 20.0) / 20.0  # in steps of 0.05: one event a step, not a glide


@borrowing
def toward(value, target, step):
    """``value`` moved toward ``target`` by at most ``step``."""
    return min(target, value + step) if target > value else max(target, value - step)


@borrowing
def reshape_formation(step, swarm, sensed, beam_angles, reshape, shape, events):
    """One step of every drone's reshaping (``shape``, a :class:`~swarmnav.core.records.FormationState`),
    in index order (a drone follows one before it), then the slot offset it flies."""
    rate = reshape.rate * reshape.dt
    for i in range(swarm.position.shape[0]):
        if swarm.status[i] != ACTIVE:
            continue
        j = swarm.followed[i]
        if j < 0:
            head_decides(step, i, swarm, sensed, beam_angles, reshape, shape, events)
            shape.fold[i] = toward(shape.fold[i], shape.want_fold[i], rate)
            shape.scale[i] = toward(shape.scale[i], shape.want_scale[i], rate)
        elif sensed.leader_visible[i]:  # what the leader flies comes over its link
            shape.fold[i] = shape.fold[j]
            shape.scale[i] = shape.scale[j]
        fold = shape.fold[i]
        scale = shape.scale[i]
        for c in range(2):
            shape.slot_offset[i, c] = (1.0 - fold) * scale * shape.place_offset[i, c] + fold * shape.column_offset[i, c]


@borrowing
def head_decides(step, i, swarm, sensed, beam_angles, reshape, shape, events):
    """Squad head ``i``'s wanted fold and scale: narrower at once, the designed shape back only
    ``hold`` after the last opening; each change is a ``reshape`` event."""
    t = step * reshape.dt
    fold, scale = wanted_shape(i, swarm.heading[i], sensed, beam_angles, reshape, reshape.body + 0.5)
    if fold > 0.0 or scale < 1.0:
        shape.narrow_since[i] = t
    narrower = fold > shape.want_fold[i] or (shape.want_fold[i] == 0.0 and scale < shape.want_scale[i])
    narrowed = shape.want_fold[i] > 0.0 or shape.want_scale[i] < 1.0
    if narrower:
        taken = RESHAPE_COLUMN if fold > 0.0 else RESHAPE_SCALED
    elif narrowed and t - shape.narrow_since[i] >= reshape.hold:
        fold, scale, taken = 0.0, 1.0, RESHAPE_RESTORED
    else:
        return
    shape.want_fold[i] = fold
    shape.want_scale[i] = scale
    raise_event(events, step, EV_RESHAPE, i, taken, scale)


def new_formation_state(n: int) -> FormationState:
    """Every drone in its designed shape (the offsets are filled by ``faults.shape_offsets``)."""
    return FormationState(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n),
                          np.ones(n), np.zeros(n), np.ones(n), np.full(n, -np.inf))  # fmt: skip
