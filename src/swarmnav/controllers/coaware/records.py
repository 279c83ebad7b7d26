"""The records only ``coaware`` passes around: its working state, what it has worked out this
step (:class:`Situation`, :class:`Aim`, :class:`Course`), and its per-drone memory."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np


class CoawareWorkspace(NamedTuple):
    """Scratch for one ``coaware`` drone's decision, made once per kernel call (or once per
    compiled loop) and reused for every drone: allocating it per drone and step cost more than
    the decision itself."""

    beam_angles: np.ndarray  # (B,) float64, rad
    directions: np.ndarray  # (2, B) float64: cos and sin of the beam angles
    valid: np.ndarray  # (B,) bool: returns, on neither the leader nor (reciprocal) a drone heard
    returns: np.ndarray  # (B,) float64, m: the valid returns, inf elsewhere (Algorithm 4 reads these)
    points: np.ndarray  # (2, B) float64, m: the hits relative to the drone (edges.hit_points)
    groups: Groups  # the returns grouped into obstacles
    clusters: Groups  # the groups after the gap rule
    cluster_cones: np.ndarray  # (3, G) float64: each cluster's right and left passing headings (rad), nearest (m)
    order: np.ndarray  # (G,) int64: the clusters by their right passing heading
    joined: Cones  # the clusters' cones, those that overlap joined
    still_returns: np.ndarray  # (B,) float64, m: the returns on no drone the drone hears, inf elsewhere
    still_valid: np.ndarray  # (B,) bool
    keep_off: OrcaLines  # the keep-offs' half-planes of velocity (coaware.keep_off), KEEP_OFF_LINES at most
    keep_off_result: np.ndarray  # (2,) float64, m/s: their linear program's answer


class Situation(NamedTuple):
    """What one ``coaware`` drone has worked out this step before it decides (Algorithm 1, line 4,
    and the fail-safe); positions and velocities absolute, bearings relative to its heading."""

    i: int  # the drone's row
    t: float  # s
    x: float  # m, its position
    y: float  # m
    heading: float  # rad
    vx: float  # m/s, its velocity
    vy: float  # m/s
    following: bool  # it sees its leader (else the fail-safe: it leads itself)
    leader_x: float  # m, the leader relative to the drone (0 when not following)
    leader_y: float  # m
    distance_error: float  # m, its distance to the leader less the spacing
    E_formation: float  # m, the formation error beyond tolerance (line 4)
    slot: Slot  # its slot; leading itself, its own position, and its target the destination
    goal: float  # rad, the bearing of the slot's target point
    toward_destination: float  # rad, the bearing the tangent-line rule looks at (the goal's, for a follower)
    dest_x: float  # m, its destination
    dest_y: float  # m
    pursuit: bool  # it pursues its leader (eqs. 1-3 as written), else it steers to its slot
    lead_speed: float  # m/s, the cruise of its own lead: max_speed while it catches up (catch_up), else cruise_speed


class Aim(NamedTuple):
    """What Algorithm 4 steers for (bearings relative to the heading)."""

    goal: float  # rad, the way it would fly if nothing were in it
    toward_destination: float  # rad, the bearing the tangent-line rule looks at


class Course(NamedTuple):
    """Algorithm 4's answer."""

    heading: float  # rad, the course, relative to the drone's heading
    distance: float  # m, the nearest return of the obstacle in the way (inf: none)
    side: float  # +1 it is passed on its left, -1 on its right, 0 nothing is in the way
    no_edge: bool  # the obstacle in the way shows no visible edge


class CoawareMemory(NamedTuple):
    """What a ``coaware`` drone remembers from step to step."""

    side: np.ndarray  # (N,) float64: the side it passes the blocking obstacle on, +1 left, -1 right, 0 none
    side_time: np.ndarray  # (N,) float64, s: when it took that side
    side_guessed: np.ndarray  # (N,) bool: that side is the tangent line's, taken with no edge in view
    last_blocked: np.ndarray  # (N,) float64, s: when an obstacle last blocked its way (-inf: never)
    last_sensed: np.ndarray  # (N,) float64, s: when it last sensed a usable return (-inf: never)
    leader_heading: np.ndarray  # (N,) float64, rad: its smoothed estimate of its leader's heading (nan: none)
    leader_seen: np.ndarray  # (N,) float64, s: when it last saw its leader (-inf: never)
    leader_gap: np.ndarray  # (N,) float64, m: how far its leader was then
    turn_sign: np.ndarray  # (N,) float64: the way its last turn on the spot went, +1 left, -1 right, 0 none

if TYPE_CHECKING:
    from swarmnav.controllers.shared.edges import Cones, Groups
    from swarmnav.controllers.shared.orca_core import OrcaLines
    from swarmnav.controllers.shared.slots import Slot
