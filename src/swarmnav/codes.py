"""The integer codes the kernels use, and their names: controller modes, drone statuses, fault
kinds and event kinds. The names are what users see (``trajectory.parquet``'s ``mode``,
``events.jsonl``); a new code goes at the end of its list, so that codes already written stay."""

from __future__ import annotations

MODES: tuple[str, ...] = (
    "cruise",  # a follower within tolerance of its slot: keeps the leader's velocity
    "formation",  # Algorithm 2: steering to the slot behind the leader
    "collision_aware",  # Algorithm 3: obstacle sensed, slot shifted away from it
    "avoidance",  # Algorithm 4: obstacle within the collision radius, formation ignored
    "self_lead",  # leading itself to the destination (drone 1, or the fail-safe)
    "lost",  # set by the engine: the drone is gone
    "stuck",  # set by the engine: the drone stopped and became an obstacle
    "hold",  # set by the engine: the range sensor is down, the drone hovers (DroneSpec.sensor_failsafe)
    "landed",  # set by the engine: its squad arrived and landed (Scenario.on_arrival "land")
    "crashed",  # set by the engine: it hit an obstacle or a drone and stays where it hit (Scenario.collisions)
)
(CRUISE, FORMATION, COLLISION_AWARE, AVOIDANCE, SELF_LEAD, LOST_MODE, STUCK_MODE, HOLD_MODE, LANDED_MODE,
 CRASHED_MODE) = range(len(MODES))  # fmt: skip
# each mode's colour in the figures, the replay and the animations
MODE_COLOURS = {
    "cruise": "#2ca02c",
    "formation": "#1f77b4",
    "collision_aware": "#ff7f0e",
    "avoidance": "#d62728",
    "self_lead": "#9467bd",
    "lost": "#e377c2",  # pink: the obstacles are grey
    "stuck": "#000000",
    "hold": "#bcbd22",
    "landed": "#17becf",
    "crashed": "#8c564b",
}

# a drone's status: LANDED is on the ground at its destination, out of the airspace (no beam
# returns, no messages, no contacts), and counts as live and arrived; CRASHED hit something and
# stays where it hit, a body the others sense and touch, live and never arrived
ACTIVE, LOST, STUCK, LANDED, CRASHED = range(5)

FAULT_KINDS: tuple[str, ...] = ("lost", "sensor_dropout", "sensor_noise", "comm_loss", "stuck")
F_LOST, F_SENSOR_DROPOUT, F_SENSOR_NOISE, F_COMM_LOSS, F_STUCK = range(len(FAULT_KINDS))

# event kinds (events.encode writes each)
EV_MODE, EV_FAULT, EV_OBSTACLE_COLLISION, EV_DRONE_COLLISION, EV_ARRIVAL, EV_LEADER, EV_FAULT_END = range(7)
EV_RESHAPE = 7  # a squad's head takes a temporary formation or restores its shape (core/reshape.py)
EV_CRASH = 8  # a drone crashed: into an obstacle (other: its index) or a drone (other: -2 - its index)

# what a reshape event says the head took
RESHAPE_TAKEN: tuple[str, ...] = ("column", "scaled", "restored")
RESHAPE_COLUMN, RESHAPE_SCALED, RESHAPE_RESTORED = range(len(RESHAPE_TAKEN))
