"""The result of a run and its files (docs/outputs.md): ``metrics.json``, ``trajectory.parquet``,
``scenario.yaml`` and ``events.jsonl``."""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from swarmnav.core.events import EventLog
from swarmnav.core.world import World
from swarmnav.scenarios.model import Scenario


@dataclass
class Result:
    """What a run produced.

    Attributes:
        scenario: the fully resolved scenario that ran (seed set, defaults filled).
        controller: the controller's name.
        seed: the run's seed.
        metrics: the ``metrics.json`` mapping.
        trajectory: one row per drone per recorded step (``pyarrow.Table``).
        event_log: mode switches, faults, collisions, arrivals, in order (compact).
        world: the resolved world (obstacles, spawn, destinations), for plots.
        beams: the recorded drones' beam returns (``beams.parquet``), None unless the scenario's
            ``record_beams`` names drones.
    """

    scenario: Scenario
    controller: str
    seed: int
    metrics: dict
    trajectory: pa.Table
    event_log: EventLog
    world: World
    beams: pa.Table | None = None

    @property
    def events(self) -> list[dict]:
        """The events as dictionaries (as in ``events.jsonl``)."""
        return self.event_log.as_list()

    @property
    def status(self) -> str:
        return self.metrics["status"]

    def save(self, directory: str | Path) -> Path:
        """Write the four files (and ``beams.parquet`` when beams were recorded) into
        ``directory`` (created if needed); returns it. Each file is written whole under a
        temporary name, then moved into place, with the permissions the user's umask gives a new
        file."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write(out / "metrics.json", json.dumps(_json_safe(self.metrics), indent=2, allow_nan=False) + "\n")
        atomic_write(out / "scenario.yaml", scenario_text(self.scenario))
        fd, tmp = tempfile.mkstemp(dir=out, prefix=".events.")
        try:
            with os.fdopen(fd, "w") as handle:
                self.event_log.write_jsonl(handle)
            _publish(tmp, out / "events.jsonl")
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        _write_parquet(self.trajectory, out / "trajectory.parquet")
        if self.beams is not None:
            _write_parquet(self.beams, out / "beams.parquet")
        return out


def _write_parquet(table: pa.Table, path: Path) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".parquet")
    os.close(fd)
    try:
        pq.write_table(table, tmp, compression="zstd")
        _publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def scenario_text(scenario: Scenario) -> str:
    """The YAML of ``scenario`` as ``scenario.yaml`` holds it: every value that is set (defaults
    filled in), none of the keys left unset; it loads back to the same scenario."""
    return yaml.safe_dump(scenario.model_dump(mode="json", exclude_none=True), sort_keys=False)


def _file_mode() -> int:
    """The mode a new file gets under the process's umask (read without changing it for good)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _publish(tmp: str, path: Path) -> None:
    """Give the temporary file ``tmp`` a new file's permissions and move it to ``path``
    (``tempfile.mkstemp`` makes it readable by its owner only)."""
    os.chmod(tmp, _file_mode())
    os.replace(tmp, path)


def _json_safe(value):
    """The metrics with any non-finite number as null, so that writing them cannot fail and
    lose a run (NaN is not JSON)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (a temporary file moved into place), with a
    new file's permissions."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        _publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_run(directory: str | Path) -> Result:
    """A run folder read back as the :class:`Result` that :func:`swarmnav.simulate` gave: its
    metrics, trajectory, scenario, events and beams, and its world built again from the scenario
    and seed (the same world, bit for bit)."""
    from swarmnav.core.world import build_world

    d = Path(directory)
    metrics = json.loads((d / "metrics.json").read_text())
    trajectory = pq.read_table(d / "trajectory.parquet")
    scenario = Scenario.model_validate(yaml.safe_load((d / "scenario.yaml").read_text()))
    events = [json.loads(line) for line in (d / "events.jsonl").read_text().splitlines() if line]
    log = _EventsRead(events, scenario.dt)
    return Result(scenario, metrics["controller"], scenario.seed, metrics, trajectory, log,
                  build_world(scenario, scenario.seed), read_beams(d))  # fmt: skip


class _EventsRead(EventLog):
    """An :class:`EventLog` of events read back from ``events.jsonl``."""

    def __init__(self, events: list[dict], dt: float) -> None:
        super().__init__(dt)
        self._list = events

    def __len__(self) -> int:
        return len(self._list)

    def __iter__(self):
        return iter(self._list)

    def write_jsonl(self, handle) -> None:
        for event in self._list:
            handle.write(json.dumps(event) + "\n")


def read_beams(directory: str | Path) -> pa.Table | None:
    """A run directory's ``beams.parquet``, or None when it recorded no beams."""
    path = Path(directory) / "beams.parquet"
    return pq.read_table(path) if path.is_file() else None
