"""Recording the trajectory: preallocated arrays filled every ``record_every`` steps by the
compiled :func:`swarmnav.stepping.record` (Mesa's ``DataCollector`` role), turned into one
Arrow table at the end."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from swarmnav.codes import MODES
from swarmnav.records import Recording

FIELDS = ("x", "y", "vx", "vy", "heading")


class Recorder:
    """Buffers for ``capacity`` snapshots of ``n_drones`` drones.

    Args:
        n_drones: swarm size.
        capacity: snapshots to hold (:meth:`grow` doubles it).
    """

    def __init__(self, n_drones: int, capacity: int) -> None:
        self.n = n_drones
        capacity = max(2, capacity)
        self.t = np.zeros(capacity)
        self.values = np.zeros((capacity, len(FIELDS), n_drones))
        self.mode = np.zeros((capacity, n_drones), np.int64)
        self.leader = np.zeros((capacity, n_drones), np.int64)
        self.present = np.zeros((capacity, n_drones), np.bool_)
        self.count = np.zeros(1, np.int64)

    def buffers(self) -> Recording:
        """The record the compiled recorder writes into (made anew after :meth:`grow`)."""
        return Recording(self.t, self.values, self.mode, self.leader, self.present, self.count)

    @property
    def full(self) -> bool:
        return int(self.count[0]) >= self.t.shape[0]

    def grow(self) -> None:
        capacity = 2 * self.t.shape[0]
        for name in ("t", "values", "mode", "leader", "present"):
            old = getattr(self, name)
            new = np.zeros((capacity, *old.shape[1:]), old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)

    def table(self) -> pa.Table:
        """One row per present drone per snapshot, ordered by time then drone."""
        k = min(int(self.count[0]), self.t.shape[0])
        mask = self.present[:k].ravel()
        drone = np.tile(np.arange(1, self.n + 1, dtype=np.int32), k)[mask]
        t = np.repeat(self.t[:k], self.n)[mask]
        columns = {"t": t, "drone": drone}
        for f, name in enumerate(FIELDS):
            columns[name] = self.values[:k, f, :].ravel()[mask]
        codes = self.mode[:k].ravel()[mask]
        columns["mode"] = pa.DictionaryArray.from_arrays(
            pa.array(codes.astype(np.int8), pa.int8()), pa.array(list(MODES), pa.string())
        )
        columns["leader"] = self.leader[:k].ravel()[mask].astype(np.int32)
        columns["speed"] = np.hypot(columns["vx"], columns["vy"])
        return pa.table(columns)
