"""Recording the trajectory: preallocated arrays filled every ``record_every`` steps by the
compiled :func:`swarmnav.core.stepping.record` (Mesa's ``DataCollector`` role), turned into one
Arrow table at the end."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from swarmnav.codes import MODES
from swarmnav.core.records import Recording

FIELDS = ("x", "y", "vx", "vy", "heading", "slot_error", "shape_error")
MEASURED = ("slot_error", "shape_error")  # null for a drone they do not apply to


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
        values = {name: self.values[:k, f, :].ravel()[mask] for f, name in enumerate(FIELDS)}
        columns.update({name: values[name] for name in FIELDS if name not in MEASURED})
        codes = self.mode[:k].ravel()[mask]
        columns["mode"] = pa.DictionaryArray.from_arrays(
            pa.array(codes.astype(np.int8), pa.int8()), pa.array(list(MODES), pa.string())
        )
        columns["leader"] = self.leader[:k].ravel()[mask].astype(np.int32)
        columns["speed"] = np.hypot(columns["vx"], columns["vy"])
        # nan where a measure does not apply: null in the table, so that two runs compare equal
        columns.update({name: pa.array(values[name], mask=np.isnan(values[name])) for name in MEASURED})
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


@dataclass(frozen=True)
class Frames:
    """A run's trajectory (``trajectory.parquet``'s table) as dense per-frame arrays, column ``k``
    for drone ``k + 1``.

    Attributes:
        t: (F,) float64, s.
        x, y: (F, N) float64, m; nan where the drone is not present (lost, or never seen).
        heading: (F, N) float64, degrees; nan where absent.
        speed: (F, N) float64, m/s; nan where absent.
        mode: (F, N) int64, index into :data:`swarmnav.codes.MODES` (``lost`` where absent).
        leader: (F, N) int64, 1-based id of the drone followed (its own id when leading itself; 0
            where absent).
        drones: (N,) int64, the 1-based ids, 1 … N (N the highest id recorded).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    mode: np.ndarray
    leader: np.ndarray
    drones: np.ndarray


def dense_frames(trajectory: pa.Table) -> Frames:
    """The trajectory table (one row per present drone per recorded step) as :class:`Frames`."""
    times, frame = np.unique(trajectory.column("t").to_numpy(), return_inverse=True)
    col = trajectory.column("drone").to_numpy().astype(np.int64) - 1
    n = int(col.max()) + 1 if col.size else 0
    shape = (len(times), n)

    def dense(values, fill, dtype=np.float64):
        out = np.full(shape, fill, dtype)
        out[frame, col] = values
        return out

    mode_col = trajectory.column("mode").combine_chunks()
    names = mode_col.dictionary.to_pylist()
    codes = np.array([MODES.index(m) for m in names], np.int64)[mode_col.indices.to_numpy(zero_copy_only=False)]
    return Frames(
        t=times,
        x=dense(trajectory.column("x").to_numpy(), np.nan),
        y=dense(trajectory.column("y").to_numpy(), np.nan),
        heading=dense(trajectory.column("heading").to_numpy(), np.nan),
        speed=dense(trajectory.column("speed").to_numpy(), np.nan),
        mode=dense(codes, MODES.index("lost"), np.int64),
        leader=dense(trajectory.column("leader").to_numpy().astype(np.int64), 0, np.int64),
        drones=np.arange(1, n + 1, dtype=np.int64),
    )
