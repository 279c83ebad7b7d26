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
            handle.write("".join(json.dumps(e) + "\n" for e in decode(chunk, self.dt)))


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
