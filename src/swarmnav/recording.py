"""Recording the trajectory: preallocated arrays filled every ``record_every`` steps by the
compiled :func:`swarmnav.stepping.record` (Mesa's ``DataCollector`` role), turned into one
Arrow table at the end."""

from __future__ import annotations

from collections.abc import Sequence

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
        beam_drones: 1-based ids of the drones whose beam returns are recorded too.
        beams: the sensor's beam count.
    """

    def __init__(self, n_drones: int, capacity: int, beam_drones: Sequence[int] = (), beams: int = 0) -> None:
        self.n = n_drones
        capacity = max(2, capacity)
        self.beam_drones = np.array([d - 1 for d in beam_drones], np.int64)
        self.beams = np.zeros((capacity, len(self.beam_drones), beams if len(self.beam_drones) else 0), np.float32)
        self.t = np.zeros(capacity)
        self.values = np.zeros((capacity, len(FIELDS), n_drones))
        self.mode = np.zeros((capacity, n_drones), np.int64)
        self.leader = np.zeros((capacity, n_drones), np.int64)
        self.present = np.zeros((capacity, n_drones), np.bool_)
        self.count = np.zeros(1, np.int64)

    def buffers(self) -> Recording:
        """The record the compiled recorder writes into (made anew after :meth:`grow`)."""
        return Recording(self.t, self.values, self.mode, self.leader, self.present, self.count, self.beam_drones,
                         self.beams)  # fmt: skip

    @property
    def full(self) -> bool:
        return int(self.count[0]) >= self.t.shape[0]

    def grow(self) -> None:
        capacity = 2 * self.t.shape[0]
        for name in ("t", "values", "mode", "leader", "present", "beams"):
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

    def beam_table(self) -> pa.Table | None:
        """``beams.parquet``: one row per recorded drone per snapshot while it is present, its
        returns beam by beam (rightmost first, inf for nothing); None when no drone records them."""
        if len(self.beam_drones) == 0:
            return None
        k = min(int(self.count[0]), self.t.shape[0])
        present = self.present[:k][:, self.beam_drones]  # (k, K)
        rows_t = np.repeat(self.t[:k], len(self.beam_drones))[present.ravel()]
        rows_drone = np.tile(self.beam_drones + 1, k).astype(np.int32)[present.ravel()]
        ranges = self.beams[:k].reshape(k * len(self.beam_drones), -1)[present.ravel()]
        width = ranges.shape[1]
        flat = pa.array(ranges.ravel(), pa.float32())
        return pa.table({"t": rows_t, "drone": rows_drone, "ranges": pa.FixedSizeListArray.from_arrays(flat, width)})
