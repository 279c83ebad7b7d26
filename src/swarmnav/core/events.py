"""Events: raised in compiled code into an :class:`~swarmnav.core.records.EventBuffer`
(:func:`raise_event`), then kept compact in Python (one numpy array per field) while the run
goes, read as dictionaries on demand and written to ``events.jsonl`` in chunks, so that a
100,000-drone run's millions of mode switches do not exhaust memory.

The kinds (:mod:`swarmnav.codes`) and what ``other`` and ``value`` hold for each:

- ``EV_MODE``: the mode before (-1: none) and the mode after, as a float;
- ``EV_FAULT``: the fault kind and its duration in steps; ``EV_FAULT_END``: the fault kind;
- ``EV_OBSTACLE_COLLISION``: the obstacle and the clearance (m, negative: inside);
- ``EV_DRONE_COLLISION``: the other drone and the separation (m);
- ``EV_ARRIVAL``: the leader measured against (-1: none);
- ``EV_LEADER``: the drone followed (its own index when it leads itself), 1.0 following or 0.0;
- ``EV_RESHAPE``: what a squad's head took (``codes.RESHAPE_TAKEN``) and the scale;
- ``EV_CRASH``: the obstacle it hit (its index) or the drone (``-2 - index``), and the clearance
  or separation (m).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator

import numpy as np
from numba import njit

from swarmnav.codes import (
    EV_ARRIVAL,
    EV_CRASH,
    EV_DRONE_COLLISION,
    EV_FAULT,
    EV_FAULT_END,
    EV_LEADER,
    EV_MODE,
    EV_OBSTACLE_COLLISION,
    EV_RESHAPE,
    FAULT_KINDS,
    MODES,
    RESHAPE_TAKEN,
)
from swarmnav.core.records import EventBuffer

FIELDS = ("step", "kind", "drone", "other", "value")


def new_event_buffer(capacity: int) -> EventBuffer:
    """An empty buffer of ``capacity`` events."""
    return EventBuffer(np.zeros(capacity, np.int64), np.zeros(capacity, np.int64), np.zeros(capacity, np.int64),
                       np.zeros(capacity, np.int64), np.zeros(capacity), np.zeros(1, np.int64))  # fmt: skip


@njit(cache=True, _nrt=False, inline="always")  # inlined: a call per literal event kind compiled it three times
def raise_event(events, step, kind, drone, other, value):
    """Append an event to ``events``; beyond its capacity only the count grows (the caller drains
    the buffer long before, so that is a bug it reports)."""
    e = events.count[0]
    if e < events.step.shape[0]:
        events.step[e] = step
        events.kind[e] = kind
        events.drone[e] = drone
        events.other[e] = other
        events.value[e] = value
    events.count[0] = e + 1


class EventLog:
    """Events as arrays; ``len``, iteration (dicts) and :meth:`write_jsonl`."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self._chunks: list[tuple[np.ndarray, ...]] = []
        self._list: list[dict] | None = None

    def append(self, arrays: tuple[np.ndarray, ...], count: int) -> None:
        """Copy the first ``count`` entries of the buffer ``arrays`` (step, kind, drone, other, value)."""
        if count:
            self._chunks.append(tuple(a[:count].copy() for a in arrays[:5]))
            self._list = None

    def __len__(self) -> int:
        return sum(c[0].shape[0] for c in self._chunks)

    def __iter__(self) -> Iterator[dict]:
        for chunk in self._chunks:
            yield from decode(chunk, self.dt)

    def of_kind(self, kind: int) -> tuple[np.ndarray, ...]:
        """The (step, drone, other, value) arrays of the events of one ``kind``, in order: a
        numpy pass over the chunks, not a dictionary an event."""
        picked = [tuple(a[c[1] == kind] for a in (c[0], c[2], c[3], c[4])) for c in self._chunks]
        if not picked:
            return tuple(np.zeros(0, dtype) for dtype in (np.int64, np.int64, np.int64, np.float64))
        return tuple(np.concatenate([p[f] for p in picked]) for f in range(4))

    def as_list(self) -> list[dict]:
        if self._list is None:
            self._list = list(self)
        return self._list

    def write_jsonl(self, handle) -> None:
        for chunk in self._chunks:
            handle.write(encode(chunk, self.dt))


def _number(value: float) -> str:
    # json.dumps writes a finite float as its repr; calling repr directly is 3x quicker
    return repr(value) if math.isfinite(value) else json.dumps(value)  # Infinity / NaN as json writes them


_MODE_NAMES = tuple(json.dumps(m) for m in MODES)
_FAULT_NAMES = tuple(json.dumps(k) for k in FAULT_KINDS)
_RESHAPE_NAMES = tuple(json.dumps(k) for k in RESHAPE_TAKEN)


def encode(chunk: tuple[np.ndarray, ...], dt: float) -> str:
    """The lines of ``events.jsonl`` for one chunk: ``json.dumps`` of each of :func:`decode`'s
    dictionaries, character for character, written out directly (building a dictionary and
    dumping it took 8 µs an event: 74 s for the 8.9 million events of a 10,000-drone fleet's
    300 s)."""
    steps, kinds, drones, others, values = (a.tolist() for a in chunk)
    lines = []
    last_step, t = None, ""
    for step, kind, i, other, value in zip(steps, kinds, drones, others, values, strict=True):
        if step != last_step:
            last_step, t = step, _number(round(step * dt, 9))
        if kind == EV_MODE:
            before = _MODE_NAMES[other] if other >= 0 else "null"
            lines.append(
                f'{{"t": {t}, "event": "mode", "drone": {i + 1}, "from": {before}, "to": {_MODE_NAMES[int(value)]}}}'
            )
        elif kind == EV_FAULT:
            duration = round(value * dt, 9)
            lines.append(
                f'{{"t": {t}, "event": "fault", "drone": {i + 1}, "kind": {_FAULT_NAMES[other]}, '
                f'"duration_s": {_number(duration) if duration else "null"}}}'
            )
        elif kind == EV_FAULT_END:
            lines.append(f'{{"t": {t}, "event": "fault_end", "drone": {i + 1}, "kind": {_FAULT_NAMES[other]}}}')
        elif kind == EV_OBSTACLE_COLLISION:
            lines.append(
                f'{{"t": {t}, "event": "obstacle_collision", "drone": {i + 1}, "obstacle": {other}, '
                f'"clearance_m": {_number(value)}}}'
            )
        elif kind == EV_DRONE_COLLISION:
            lines.append(f'{{"t": {t}, "event": "drone_collision", "drone": {i + 1}, "other": {other + 1}}}')
        elif kind == EV_ARRIVAL:
            lines.append(f'{{"t": {t}, "event": "arrival", "drone": {i + 1}}}')
        elif kind == EV_LEADER:
            following = "true" if value else "false"
            lines.append(
                f'{{"t": {t}, "event": "leader", "drone": {i + 1}, "leader": {other + 1}, "following": {following}}}'
            )
        elif kind == EV_CRASH:
            into = f'"obstacle": {other}' if other >= 0 else f'"other": {-1 - other}'
            lines.append(f'{{"t": {t}, "event": "crash", "drone": {i + 1}, {into}}}')
        elif kind == EV_RESHAPE:
            lines.append(
                f'{{"t": {t}, "event": "reshape", "drone": {i + 1}, "shape": {_RESHAPE_NAMES[other]}, '
                f'"scale": {_number(value)}}}'
            )
    return "".join(line + "\n" for line in lines)


def decode(chunk: tuple[np.ndarray, ...], dt: float) -> Iterator[dict]:
    """The events of one chunk as the dictionaries of ``events.jsonl``."""
    steps, kinds, drones, others, values = (a.tolist() for a in chunk)
    for step, kind, i, other, value in zip(steps, kinds, drones, others, values, strict=True):
        t = round(step * dt, 9)
        if kind == EV_MODE:
            yield {
                "t": t,
                "event": "mode",
                "drone": i + 1,
                "from": MODES[other] if other >= 0 else None,
                "to": MODES[int(value)],
            }
        elif kind == EV_FAULT:
            yield {
                "t": t,
                "event": "fault",
                "drone": i + 1,
                "kind": FAULT_KINDS[other],
                "duration_s": round(value * dt, 9) or None,
            }
        elif kind == EV_FAULT_END:
            yield {"t": t, "event": "fault_end", "drone": i + 1, "kind": FAULT_KINDS[other]}
        elif kind == EV_OBSTACLE_COLLISION:
            yield {"t": t, "event": "obstacle_collision", "drone": i + 1, "obstacle": other, "clearance_m": value}
        elif kind == EV_DRONE_COLLISION:
            yield {"t": t, "event": "drone_collision", "drone": i + 1, "other": other + 1}
        elif kind == EV_ARRIVAL:
            yield {"t": t, "event": "arrival", "drone": i + 1}
        elif kind == EV_LEADER:
            yield {"t": t, "event": "leader", "drone": i + 1, "leader": other + 1, "following": bool(value)}
        elif kind == EV_CRASH:
            into = {"obstacle": other} if other >= 0 else {"other": -1 - other}
            yield {"t": t, "event": "crash", "drone": i + 1, **into}
        elif kind == EV_RESHAPE:
            yield {"t": t, "event": "reshape", "drone": i + 1, "shape": RESHAPE_TAKEN[other], "scale": float(value)}
