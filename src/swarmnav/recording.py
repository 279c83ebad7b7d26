"""Recording the trajectory: preallocated arrays filled every ``record_every`` steps (Mesa's
``DataCollector`` role), turned into one Arrow table at the end."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

from swarmnav.controllers.base import MODES
from swarmnav.drones import LOST

FIELDS = ("x", "y", "vx", "vy", "heading")


class Recorder:
    """Collects snapshots of every present drone.

    Args:
        n_drones: swarm size.
        capacity: snapshots to preallocate (grown by doubling if exceeded).
    """

    def __init__(self, n_drones: int, capacity: int) -> None:
        self.n = n_drones
        self.count = 0
        self._alloc(max(2, capacity))

    def _alloc(self, capacity: int) -> None:
        def grow(old, shape, dtype):
            new = np.zeros(shape, dtype)
            if old is not None:
                new[: old.shape[0]] = old
            return new

        self.t = grow(getattr(self, "t", None), (capacity,), np.float64)
        self.values = grow(getattr(self, "values", None), (capacity, len(FIELDS), self.n), np.float64)
        self.mode = grow(getattr(self, "mode", None), (capacity, self.n), np.int8)
        self.leader = grow(getattr(self, "leader", None), (capacity, self.n), np.int32)
        self.present = grow(getattr(self, "present", None), (capacity, self.n), np.bool_)
        self.capacity = capacity

    def record(self, t: float, state, world) -> None:
        """Snapshot the state at time ``t``."""
        if self.count == self.capacity:
            self._alloc(2 * self.capacity)
        k = self.count
        self.t[k] = t
        v = self.values[k]
        v[0] = state.position[:, 0]
        v[1] = state.position[:, 1]
        v[2] = state.velocity[:, 0]
        v[3] = state.velocity[:, 1]
        v[4] = np.degrees(state.heading)
        self.mode[k] = np.maximum(state.mode, 0)
        own = np.arange(1, self.n + 1, dtype=np.int32)
        self.leader[k] = np.where(state.following, state.followed + 1, own)
        self.present[k] = state.status != LOST
        self.count += 1

    def table(self) -> pa.Table:
        """One row per present drone per snapshot, ordered by time then drone."""
        k = self.count
        mask = self.present[:k].ravel()
        drone = np.tile(np.arange(1, self.n + 1, dtype=np.int32), k)[mask]
        t = np.repeat(self.t[:k], self.n)[mask]
        columns = {"t": t, "drone": drone}
        for f, name in enumerate(FIELDS):
            columns[name] = self.values[:k, f, :].ravel()[mask]
        codes = self.mode[:k].ravel()[mask]
        columns["mode"] = pa.DictionaryArray.from_arrays(pa.array(codes, pa.int8()), pa.array(list(MODES), pa.string()))
        columns["leader"] = self.leader[:k].ravel()[mask]
        columns["speed"] = np.hypot(columns["vx"], columns["vy"])
        return pa.table(columns)
