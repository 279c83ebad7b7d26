"""Every measure a run reports, once: its key in ``metrics.json``, its label and unit, and what it
means. docs/outputs.md's tables are made from it (``python -m swarmnav.metrics.table``, checked by
``tests/test_metrics_table.py``), and compare, sweeps and the leaderboard take their labels and units
from it, so that a measure is named the same everywhere.
"""

from __future__ import annotations

import sys
from typing import NamedTuple


class Measure(NamedTuple):
    key: str
    label: str
    unit: str  # "" for a count, a flag or a name; "share" for a fraction in [0, 1]
    meaning: str


RUN = (
    Measure("scenario", "scenario", "", "the scenario's name"),
    Measure("controller", "controller", "", "the controller's name"),
    Measure("seed", "seed", "", "the run's seed"),
    Measure("status", "status", "", "`completed`, `error` (a controller error; `error` says what) or `interrupted` "
            "(Ctrl-C)"),
    Measure("steps", "steps", "", "steps taken"),
    Measure("sim_time_s", "simulated time", "s", "simulated time"),
    Measure("wall_time_s", "wall time", "s", "real time spent simulating (start-up, compilation and writing files "
            "not counted)"),
    Measure("execution", "execution", "", "`compiled` or `interpreted` (a first run while the kernels compile; "
            "same results, slower)"),
    Measure("drones", "drones", "", "how many drones"),
    Measure("obstacles", "obstacles", "", "how many obstacles (the obstacle field included)"),
    Measure("arrived", "arrived", "", "live drones that arrived (a landed drone is live and arrived; a crashed "
            "drone is live and never arrives)"),
    Measure("all_arrived", "all arrived", "share", "whether every live drone did (as a share over runs: of the "
            "runs in which every live drone did). A drone leading itself arrives within `arrival_radius` of its "
            "destination; a follower arrives when its leader has arrived and it holds its place within "
            "its distance in the shape (a queue's `spacing`) `+ tolerance` of that leader"),
    Measure("time_to_destination_s", "time to destination", "s", "when the last live drone arrived"),
    Measure("decision_us_mean", "decision time", "µs", "wall time of one drone's decision, sampled between "
            "chunks of steps: the mean"),
    Measure("decision_us_p99", "decision time, 99th percentile", "µs", "the same, its 99th percentile"),
    Measure("formation_time_s", "formation time", "s", "the start of the first stretch of at least one second in "
            "which every follower is within `tolerance` of its distance to its leader in the shape (a queue's "
            "`spacing`)"),
    Measure("formation_kept_fraction", "formation kept", "share", "the share of steps from `formation_time_s` to "
            "the end in which every follower is within that `tolerance`"),
    Measure("shape_formation_time_s", "shape formation time", "s", "the start of the first second in which the "
            "similarity error of the swarm's shape stays within `shape_band` (over squads: the last squad's)"),
    Measure("shape_kept_fraction", "shape kept", "share", "the share of steps from `shape_formation_time_s` on "
            "in which the similarity error is within the band, reshapes aside for as long as they may take "
            "(`hold` + 1 / `rate` of `formation.reshape`; over squads: their mean)"),
    Measure("shape_error_mean", "shape error", "", "the mean similarity error from `shape_formation_time_s` on, "
            "reshapes aside: "
            "the squared Frobenius distance of the normalized Laplacians of the drones and of the places they are "
            "to fly (metrics/shape.py), 0 for the shape itself, whatever its place, turn and size"),
    Measure("shape_band", "shape band", "", "the kept band of the similarity error: the most error of the shape "
            "with every drone `tolerance` off its place (`formation.shape_tolerance` sets it)"),
    Measure("reshapes", "reshapes", "", "the times a squad's head narrowed its shape to pass an opening "
            "(core/reshape.py)"),
    Measure("shape_reshaping_s", "reshaping", "s", "the time spent reshaping: from each change of what a head "
            "wants (narrower, or restored) until the squad flies it within the band (over squads: their mean)"),
    Measure("shape_restores", "shape restores", "", "the times a shape came back within its band after a head "
            "restored it"),
    Measure("shape_restore_max_s", "shape restore time", "s", "the longest time from a head's restore to its "
            "designed shape back within the band"),
    Measure("obstacle_collisions", "obstacle collisions", "", "contacts of a drone's body (a disc of diameter "
            "`width`) with an obstacle, counted once per entry"),
    Measure("drone_collisions", "drone collisions", "", "pairs of drones whose bodies touched, counted once per "
            "contact"),
    Measure("crashed_drones", "crashed", "", "drones that crashed (`collisions: crash`, the default): each stops "
            "where it hit, a body the others sense, and never arrives"),
    Measure("crashes", "crashes", "", "a list: each crash's `t`, `drone`, where it stays (`x`, `y`) and what it "
            "hit (`obstacle`, its index, or `other`, the drone)"),
    Measure("min_obstacle_clearance_m", "min obstacle clearance", "m", "the smallest gap ever seen, body edge to "
            "obstacle (negative: inside); searched up to twice the sensor range"),
    Measure("min_separation_m", "min separation", "m", "the smallest gap ever seen, body edge to body edge"),
    Measure("formation_recovery_s", "formation recovery", "s", "after each fault, the time until every follower "
            "is back within tolerance for a second; the worst over the faults"),
    Measure("formation_recovered", "formation recovered", "", "whether the formation recovered after the last "
            "fault (null without faults)"),
    Measure("stalled_time_s", "stalled", "drone-s", "the time live drones that had not arrived spent slower than "
            "0.5 m/s: where a controller's known failure leaves drones stuck short of their goal (ORCA's "
            "symmetric deadlock, a barrier filter with no way out, a drone that stops before a wall)"),
    Measure("longest_stall_s", "longest stall", "s", "the longest such stretch of one drone"),
    Measure("stalled_drones", "stalled drones", "", "drones with a stall of at least 5 s"),
    Measure("longest_jam_s", "longest jam", "s", "the longest stretch a follower short of its goal hovered "
            "(slower than 0.5 m/s) with no obstacle within `R_c` of it: held up by the swarm itself"),
    Measure("jammed_drones", "jammed drones", "", "followers with such a jam of more than 3 s"),
    Measure("energy_J", "energy", "J", "the total over all drones ([energy.md](energy.md))"),
    Measure("per_drone", "per drone", "", "an object keyed by drone id (`\"1\"` …), below"),
    Measure("squads", "squads", "", "runs of more than one squad only: an object keyed by squad (`\"1\"` …), below"),
    Measure("squad_summary", "squad summary", "", "runs of more than one squad only, below"),
    Measure("error", "error", "", "present when `status` is `error`"),
)

PER_DRONE = (
    Measure("sigma_before", "sigma1", "m", "σ1: the population standard deviation of the follower's distance to "
            "its leader over the whole run"),
    Measure("sigma_after", "sigma2", "m", "σ2: the same from `formation_time_s` to the end (with squads: from its "
            "own squad's `formation_time_s`)"),
    Measure("mean_leader_distance", "mean leader distance", "m", "the mean distance to the leader"),
    Measure("mean_spacing_error_m", "mean |d - spacing|", "m", "the mean of `|d − spacing|` over the run (`spacing`: "
            "its distance to its leader in the shape)"),
    Measure("mean_spacing_error_after_m", "mean |d - spacing| after formation", "m", "the same from "
            "`formation_time_s` on"),
    Measure("path_length_m", "path length", "m", "the distance flown"),
    Measure("energy_J", "energy", "J", "its energy"),
    Measure("stalled_s", "stalled", "s", "its time stalled short of its goal (slower than 0.5 m/s before "
            "arriving)"),
    Measure("longest_stall_s", "longest stall", "s", "its longest stretch stalled"),
    Measure("longest_jam_s", "longest jam", "s", "its longest jam (a follower hovering with no obstacle within "
            "`R_c`)"),
    Measure("mean_slot_error_m", "mean slot error", "m", "a follower's mean distance from its place in the shape, "
            "placed from its leader's position and heading"),
)

SQUAD = (
    Measure("drones", "drones", "", "the squad's drones, head first"),
    Measure("formation_time_s", "formation time", "s", "as above, over the squad's followers (null: never "
            "formed, or no followers)"),
    Measure("formation_kept_fraction", "formation kept", "share", "as above, over the squad's followers"),
    Measure("sigma_before", "sigma1", "m", "the mean of its followers' σ1"),
    Measure("sigma_after", "sigma2", "m", "the mean of its followers' σ2"),
    Measure("arrived", "arrived", "", "its live drones that arrived"),
    Measure("all_arrived", "all arrived", "", "whether all of them did"),
    Measure("time_to_destination_s", "time to destination", "s", "when its last live drone arrived (null unless "
            "all did)"),
    Measure("shape_formation_time_s", "shape formation time", "s", "as above, of the squad's shape (null: never "
            "formed)"),
    Measure("shape_kept_fraction", "shape kept", "share", "as above, of the squad's shape"),
)

# what a run measures of the machine, not of the flight: they differ between two runs of the same job
MACHINE = ("wall_time_s", "decision_us_mean", "decision_us_p99", "execution")

# what a sweep's or leaderboard's row adds to a run's measures
DERIVED = (Measure("collisions", "collisions", "", "`obstacle_collisions` + `drone_collisions`"),)

# the measures a sweep's summary.md and its figures show, in order
SWEEP_SUMMARY = ("collisions", "all_arrived", "formation_kept_fraction", "time_to_destination_s", "energy_J",
                 "min_obstacle_clearance_m", "stalled_time_s")  # fmt: skip

_BY_KEY = {m.key: m for m in (*DERIVED, *RUN)}


def measure(key: str) -> Measure:
    """The run-level (or derived) measure ``key``."""
    return _BY_KEY[key]


def markdown(table: tuple[Measure, ...], head: str = "key") -> str:
    """``table`` as docs/outputs.md shows it."""
    lines = [f"| {head} | unit | meaning |", "| --- | --- | --- |"]
    lines += [f"| `{m.key}` | {m.unit if m.unit != 'share' else ''} | {m.meaning} |" for m in table]
    return "\n".join(lines) + "\n"


TABLES = {"run": (RUN, "key"), "per_drone": (PER_DRONE, "`per_drone` key"), "squad": (SQUAD, '`squads["K"]` key')}


def main() -> None:
    """Print docs/outputs.md's tables: ``python -m swarmnav.metrics.table [run|per_drone|squad]``."""
    names = sys.argv[1:] or list(TABLES)
    for name in names:
        table, head = TABLES[name]
        print(markdown(table, head))


if __name__ == "__main__":
    main()
