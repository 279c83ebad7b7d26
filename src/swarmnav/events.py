"""The event log of a run: kept compact (one numpy array per field) while the run goes, read
as dictionaries on demand and written to ``events.jsonl`` in chunks, so that a 100,000-drone
run's millions of mode switches do not exhaust memory."""

from __future__ import annotations

import json
from collections.abc import Iterator

import numpy as np

from swarmnav.collisions import EV_DRONE_COLLISION, EV_OBSTACLE_COLLISION
from swarmnav.controllers.base import MODES
from swarmnav.faults import EV_FAULT, EV_FAULT_END, FAULT_KINDS
from swarmnav.stepping import EV_ARRIVAL, EV_LEADER, EV_MODE

FIELDS = ("step", "kind", "drone", "other", "value")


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

    def as_list(self) -> list[dict]:
        if self._list is None:
            self._list = list(self)
        return self._list

    def write_jsonl(self, handle) -> None:
        for chunk in self._chunks:
            handle.write(encode(chunk, self.dt))


def _number(value: float) -> str:
    return json.dumps(value)  # repr, or Infinity / NaN as json writes them


_MODE_NAMES = tuple(json.dumps(m) for m in MODES)
_FAULT_NAMES = tuple(json.dumps(k) for k in FAULT_KINDS)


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
