"""Decision captures: what chosen drones observed, remembered and commanded, step by step, in a
compiled run, and those decisions made again from the capture.

A drone's decision depends only on its own observations and memory (decentralized by
construction), so the captured rows are enough to make it again, in compiled code or in Python
(``NUMBA_DISABLE_JIT=1``), where each rule of a controller can be wrapped and printed. This is how
the deadlocks and contacts of the 10,000-drone fleets were found: a run of
minutes is captured once around the moment that matters, then each decision is replayed in
seconds. docs/architecture.md shows the method.

Only the built-in compiled controllers run in the compiled loop; a capture needs one of them.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from swarmnav.controllers import make_controller
from swarmnav.controllers.base import CompiledController
from swarmnav.core.engine import Simulation
from swarmnav.core.records import Commands, DroneConfig, Observations, Sensed
from swarmnav.scenarios.model import Scenario

# the fields of a step's swarm state an observation is made of
_SWARM_FIELDS = ("position", "velocity", "heading", "speed", "status", "mode", "arrived")


@dataclass
class CapturedStep:
    """One step of the captured drones (each array's first axis: the captured drones, in order).

    Attributes:
        step: the step's number (its time is ``step * dt``).
        swarm: the drones' state before the step (``SwarmState`` fields of ``_SWARM_FIELDS``), and
            ``active``: whether each was active at the step, after the step's faults.
        sensed: what their sensors and the neighbour channel returned at the step (``Sensed`` fields).
        memory: the controller's memory of each before its decision (its memory record's fields;
            ``{"memory": array}`` for a controller whose memory is one array).
        commands: what each was commanded (``Commands`` fields).
    """

    step: int
    swarm: dict[str, np.ndarray]
    sensed: dict[str, np.ndarray]
    memory: dict[str, np.ndarray]
    commands: dict[str, np.ndarray]


@dataclass
class DecisionCapture:
    """The captured decisions of ``drones`` (0-based) over ``steps``, with what a replay needs.

    Attributes:
        controller: the run's controller name, and ``params`` its parameters (a mapping).
        drones: (D,) int64, 0-based ids of the captured drones.
        dt: the step, s.
        config: the drones' :class:`~swarmnav.core.records.DroneConfig`, as a mapping.
        beam_angles: (B,) float64, rad.
        destination: (D, 2) float64, m: each captured drone's destination.
        surroundings: every drone's position (N, 2), speed (N,), arrived (N,) and mode (N,) just
            after the first captured step, to see what was around the captured drones.
        steps: the :class:`CapturedStep` records, in order.
    """

    controller: str
    params: dict[str, Any]
    drones: np.ndarray
    dt: float
    config: dict[str, float]
    beam_angles: np.ndarray
    destination: np.ndarray
    surroundings: dict[str, np.ndarray] = field(default_factory=dict)
    steps: list[CapturedStep] = field(default_factory=list)

    def save(self, path: str | Path) -> None:
        """Write the capture (plain arrays and mappings: it loads with another version's records)."""
        with open(path, "wb") as out:
            pickle.dump(self, out)

    @staticmethod
    def load(path: str | Path) -> DecisionCapture:
        with open(path, "rb") as source:
            return pickle.load(source)


def _rows(record: Any, drones: np.ndarray, names: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """The ``drones`` rows of every (N, ...) array field of a record (indexing by an id array copies)."""
    if isinstance(record, np.ndarray):
        return {"memory": record[drones]}
    return {name: getattr(record, name)[drones] for name in names or record._fields}


class _CapturingRun(Simulation):
    """A run that steps one at a time from step ``first`` on and records the chosen drones."""

    def __init__(self, scenario: Scenario, seed: int | None, first: int, drones: np.ndarray) -> None:
        super().__init__(scenario, seed=seed)
        self.first = first
        self.drones = drones
        self.capture: DecisionCapture | None = None

    def _chunk_end(self, step: int, chunk: int, total: int) -> int:
        return min(total, step + 1 if step >= self.first else min(self.first, step + chunk))

    def _advance(self, split, first, last, records, output) -> tuple[int, int]:
        if first < self.first:
            return super()._advance(split, first, last, records, output)
        system, state, control, scratch = records
        drones = self.drones
        swarm_rows, memory_rows = _rows(state.swarm, drones, _SWARM_FIELDS), _rows(control.memory, drones)
        done, why = super()._advance(split, first, last, records, output)
        if done:
            swarm_rows["active"] = scratch.step.active[drones]
            if self.capture is None:
                self.capture = self._new_capture(system, state)
            sensed_rows = _rows(state.sensed, drones)
            sensed_rows["slot_offset"] = state.formation.slot_offset[drones].copy()  # the slot it was given
            self.capture.steps.append(
                CapturedStep(first, swarm_rows, sensed_rows, memory_rows, _rows(control.commands, drones))
            )
        return done, why

    def _new_capture(self, system, state) -> DecisionCapture:
        swarm, drones = state.swarm, self.drones
        return DecisionCapture(
            controller=self.controller.name,
            params=self.controller.params.model_dump(),
            drones=drones,
            dt=self.scenario.dt,
            config=dict(system.config._asdict()),
            beam_angles=np.array(system.params.sensor.beam_angles),
            destination=system.fleet.destination[drones],
            surroundings={name: np.array(getattr(swarm, name)) for name in ("position", "speed", "arrived", "mode")},
        )


def capture(
    scenario: Scenario, seed: int | None, first_time: float, last_time: float, drones: list[int]
) -> DecisionCapture:
    """Run ``scenario`` compiled up to ``last_time`` and capture the decisions of ``drones``
    (1-based ids, as in ``metrics.json``) at every step from ``first_time`` on.

    The run is the engine's own, bit for bit (the steps before ``first_time`` in chunks, then one
    at a time). Raises ValueError for a controller that does not run compiled, ids out of range, or
    a run the engine ended at a command that cannot be flown.
    """
    n = scenario.swarm.count
    ids = np.array(sorted(set(int(d) for d in drones)), dtype=np.int64)
    if ids.size == 0 or ids[0] < 1 or ids[-1] > n:
        raise ValueError(f"drones: ids must be 1 .. {n}, got {list(drones)}")
    # the run ends at last_time: a scenario that lasts that long
    window = scenario.model_copy(update={"duration": min(scenario.duration, last_time)})
    run = _CapturingRun(window, seed, int(round(first_time / scenario.dt)), ids - 1)
    if not isinstance(run.controller, CompiledController) or type(run.controller).kernel is None:
        raise ValueError(f"controller: {run.controller.name} does not run compiled; capture needs a built-in one")
    metrics = run.run().metrics
    if metrics["status"] == "error":  # the engine ended the run at a command that cannot be flown
        raise ValueError(f"controller: {metrics['error']}")
    if run.capture is None:
        raise ValueError(f"first_time: the run ended before {first_time:g} s (its duration, or every drone arrived)")
    return run.capture


def observations_at(captured: DecisionCapture, k: int) -> Observations:
    """The captured drones' :class:`~swarmnav.core.records.Observations` at captured step ``k`` (row
    ``j``: drone ``captured.drones[j]``)."""
    step = captured.steps[k]
    swarm, sensed = step.swarm, step.sensed
    return Observations(t=step.step * captured.dt, position=swarm["position"], velocity=swarm["velocity"],
                        heading=swarm["heading"], destination=captured.destination, active=swarm["active"],
                        beam_angles=captured.beam_angles, config=DroneConfig(**captured.config),
                        slot_offset=sensed["slot_offset"],
                        **{name: sensed[name] for name in Sensed._fields})  # fmt: skip


def replay(captured: DecisionCapture, **params: Any) -> tuple[list[Commands], int]:
    """Make every captured decision again, each from its own step's observations and memory, with
    the run's controller and parameters (``params`` override some: what would the drone have
    commanded then with this rule off?).

    The replay's commands are the controller's own: with the scenario's ``safety_filter`` on, the
    run's passed through the barrier filter after the decision, and differ where it changed them.

    Returns:
        (the commands of each captured step, how many active drones' decisions differ from the
        run's: 0 with no override, in compiled code and in Python alike).
    """
    controller = make_controller(captured.controller, {**captured.params, **params})
    kernel = type(controller).kernel
    controller.reset(len(captured.drones), DroneConfig(**captured.config))
    template = controller.memory
    out_all: list[Commands] = []
    differ = 0
    for k, step in enumerate(captured.steps):
        obs = observations_at(captured, k)
        if isinstance(template, np.ndarray):
            memory = step.memory["memory"].copy()
        else:
            memory = type(template)(**{name: value.copy() for name, value in step.memory.items()})
        out = Commands.empty(len(captured.drones))
        kernel(obs, controller.kernel_params, memory, out)
        out_all.append(out)
        run = step.commands
        for j in np.nonzero(obs.active)[0]:
            if not np.array_equal(out.velocity[j], run["velocity"][j]) or out.mode[j] != run["mode"][j]:
                differ += 1
    return out_all, differ
