"""``coaware``: the paper's formation/collision co-awareness (ISCSIC 2019), Algorithms 1-4, with
our documented extras, each a named helper behind a parameter whose "off" is the paper's rule.

Every drone runs :func:`formation_collision_coawareness` (Algorithm 1) on its own observation:

- line 4, :func:`situation`: ``E_formation``, the distance error ``|d - spacing| - tolerance``
  or the angular error of the leader's bearing from the leader's heading, whichever is larger;
  and the slot ``spacing`` behind the leader that Algorithm 2 steers to;
- line 5, :func:`obstacle_distance`: ``D_obstacle``, the nearest beam return (ignoring the
  returns that fall on the leader's body: the follower knows where its leader is and must not
  avoid the drone it follows), and ``E_collision = R_c - D_obstacle``;
- lines 6-13: :func:`collision_avoidance` (Algorithm 4) when ``E_collision > 0``, else
  :func:`collision_aware_formation` (Algorithm 3) when an obstacle is sensed, else
  :func:`formation` (Algorithm 2) when ``E_formation > 0``; with ``E_formation <= 0`` the
  algorithm "does not change the formation";
- lines 14-17, the fail-safe: a drone that does not see its leader leads itself to the
  destination (mode ``self_lead``) and follows again the step it sees it.

Algorithm 4 (:func:`choose_course`) reads the scan as :mod:`~swarmnav.controllers.edges` does:
it groups consecutive returns into obstacles and finds their visible edges (line 2), applies the
gap rule between neighbours (lines 4-10: through the gap, or one obstacle bypassed by its outer
edges θ11/θ22), and turns each obstacle into the cone of headings that would pass within
``f_s + d_u/2`` of one of its returns: the way ahead is blocked exactly when the heading to the
goal lies in a cone, which is the paper's ``a2 < d_u/2 + f_s`` test (exact with
``edge_margin_beams = 0``). One obstacle in the way is passed on the side deviating least from
the goal (lines 11-13); one with no visible edge on the side of the tangent line to the
destination (lines 14-16).

The extras, and the parameter that switches each off (``coaware-literal`` has them all off):

========================== ==================================================================
``cruise``                 a follower within tolerance keeps its leader's velocity (mode
                           ``cruise``); off: it keeps its own velocity (the paper's "does not
                           change the formation"), mode ``formation``
``lead_time``              the bearing of eq. 2 is taken to where the slot will be (0: the slot)
``heading_smoothing``      the leader's heading that places the slot is low-pass filtered (0: raw)
``leader_keepout``         a follower whose way to the slot passes near its leader goes round it
``leader_gap``             a follower approaches its leader no faster than it could stop short of it
``avoid_toward_slot``      collision avoidance keeps steering toward the slot at the formation's
                           speed; off: it is oblivious of the formation, as the paper says, and
                           heads for the destination
``slot_horizon``           a follower only avoids returns nearer than its slot plus R_c
``stopping_limit``         in every avoiding mode the speed lets the drone stop before the first
                           return in its way
``turn_guard``             a turn whose arc passes too close to a return gives way to the
                           nearest turn whose arc is clear
``heard_turn_guard``       a turn at speed whose path meets a heard drone waits while it brakes
``keep_off_jointly``       the keep-offs are one linear program, not one cap after another
``remember_side``          the side taken round an obstacle is kept (hysteresis, dwell, memory)
``out_of_view_rules``      an obstacle running out of the view hides how far it reaches: the
                           goal beyond it counts as blocked, and it is passed on the other side
``hold_hidden_goal``       a goal found blocked beyond the view's edge stays blocked while it
                           stays beyond that edge, though the obstacle slips out of view
``back_away_when_surrounded`` a drone whose every heading is blocked backs away from the nearest return
``paper_gap_rule``         off (default): go through a gap when ``D_fs >= 2 f_s + d_u`` (the width
                           a drone needs); on: Algorithm 4 line 6 as written, ``D_fs > R_c``
``gap_edge_uncertainty``   ``D_fs`` is measured less this much arc at each inner edge (0: as seen)
``edge_margin_beams``      a visible edge is cleared by this much more arc (0: ``f_s + d_u/2`` only)
``merge_unseen_gaps``      a gap whose inner edges were not both seen to end is closed
``track_movers``           drone-sized returns are tracked and avoided where they will be
``keep_off_tracks``        the speed of approach to tracked drones is capped (``track_keepout``)
========================== ==================================================================

Choices the paper leaves open are parameters too (:class:`CoawareParams`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from pydantic import Field, create_model

from swarmnav.controllers.base import (
    AVOIDANCE,
    COLLISION_AWARE,
    CRUISE,
    FORMATION,
    SELF_LEAD,
    CompiledController,
    ControllerParams,
)
from swarmnav.controllers.common import (
    approach_speed,
    beam_on_a_heard_drone,
    heard_clearance,
    keep_off_line,
    obey_in_turn,
    obey_together,
)
from swarmnav.controllers.edges import (
    detect_edges,
    free_way,
    hit_points,
    mask_leader,
    merge_close_obstacles,
    new_cones,
    new_groups,
    pass_headings,
    turn_clearance,
    unmark_near,
)
from swarmnav.controllers.orca_core import new_lines
from swarmnav.controllers.slots import head_for, no_leader_heading, slot_behind, track_slot
from swarmnav.controllers.tracking import LEFT, MAX_BLOBS, RIGHT, TRACKS, keep_off_tracks, new_tracks, track_movers
from swarmnav.geometry import (
    beam_directions,
    borrowing,
    borrowing_inline,
    compiled_only,
    inlined_copy,
    norm,
    wrap_angle,
)
from swarmnav.records import (
    Aim,
    CoawareMemory,
    CoawareWorkspace,
    Cones,
    Course,
    Groups,
    Observations,
    Scan,
    Situation,
    Slot,
)
from swarmnav.scenarios.model import MAX_NEIGHBOURS


class CoawareParams(ControllerParams):
    """Gains and choices of ``coaware`` that the paper leaves open, and the switches of our extras
    (the module's docstring lists them)."""

    # --- the paper's open choices -----------------------------------------------------------
    formation_gain: float = Field(
        0.8, gt=0, description="eq. 1: speed added per metre of distance error to the leader, 1/s"
    )
    angular_tolerance: float = Field(
        20.0,
        gt=0,
        le=180,
        description="angular part of E_formation: allowed bearing error behind the leader, deg",
    )
    max_shift: float = Field(
        6.0,
        ge=0,
        description="Algorithm 3: largest sideways shift of the slot, m, reached at D_obstacle = R_c",
    )
    aware_slowdown: float = Field(
        0.3,
        ge=0,
        lt=1,
        description="Algorithm 3: share of speed a drone leading itself gives up at "
        "D_obstacle = R_c (followers keep Algorithm 2's speed, so the queue does not stretch)",
    )
    avoid_speed: float = Field(0.6, gt=0, le=1, description="Algorithm 4: top speed as a share of max speed")
    min_speed: float = Field(0.5, ge=0, description="Algorithm 4: speed never braked below, m/s")
    brake_share: float = Field(
        0.5,
        gt=0,
        le=1,
        description="share of max_accel assumed for braking: Algorithm 4 brakes to the free way along its "
        "course, and the stopping-distance limit keeps v <= sqrt(2 b (D - f_s - d_u/2))",
    )
    collinear_tolerance: float = Field(
        0.5,
        ge=0,
        description="detect_edges: a return this close to the line of the two before it continues the same surface, m",
    )
    leader_mask: float = Field(
        1.0,
        ge=0,
        description="returns within width/2 + this of the tracked leader are the leader, m",
    )
    gap_middle_below: float = Field(
        60.0,
        ge=0,
        description="Algorithm 4: a free gap of headings narrower than this between two "
        "obstacles is flown through its middle, deg",
    )
    # --- our extras: formation keeping ------------------------------------------------------
    cruise: bool = Field(
        True,
        description="a follower within tolerance with nothing sensed keeps its leader's velocity and drifts back "
        "to the slot (mode cruise); off: it keeps its own velocity, as the paper's 'does not change the formation'",
    )
    cruise_gain: float = Field(
        0.3,
        ge=0,
        description="cruise: inside the tolerance the drone keeps its leader's velocity "
        "and drifts back to the slot with this weak gain, 1/s",
    )
    lead_time: float = Field(
        1.0,
        ge=0,
        description="eq. 2: the bearing is taken to where the slot will be after this "
        "long at the leader's velocity, which damps the queue's sideways swing (0: the slot itself), s",
    )
    heading_smoothing: float = Field(
        0.5,
        ge=0,
        description="time constant of the drone's estimate of its leader's heading, which places the slot "
        "(0: the heading as measured), s",
    )
    leader_keepout: float = Field(
        6.0,
        ge=0,
        description="Algorithm 2: a follower whose way to the slot passes closer than this "
        "to its leader goes round the leader (its own sensor ignores the leader; 0: off), m",
    )
    leader_gap: float = Field(
        3.0,
        ge=0,
        description="a follower approaches its leader no faster than it could brake to a stop this far "
        "from it (centre to centre; 0 turns the guard off), m",
    )
    # --- our extras: calm modes ------------------------------------------------------------
    mask_formation_mates: bool = Field(
        True,
        description="returns on the body of a drone heard on the neighbour channel that moves with this one "
        "(relative speed below mate_speed, closing no faster than mate_closing) and is farther than R_c are not "
        "obstacles: squad-mates flying in formation ahead are not to be bent around; off: every return is an "
        "obstacle, as in the paper",
    )
    neighbours: int = Field(
        8,
        ge=0,
        le=MAX_NEIGHBOURS,
        description="mask_formation_mates: how many of the nearest drones coaware asks to hear on the neighbour "
        "channel when the scenario's sensors.neighbour.max_neighbours is unset (8: on crossing, 4 let two of the 16 "
        "drones meeting in the middle touch)",
    )
    keep_off_heard: bool = Field(
        True,
        description="a drone caps its speed of approach to every drone it hears on the neighbour channel so that "
        "it could stop track_keepout from it (as keep_off_tracks does for tracked returns)",
    )
    mate_speed: float = Field(
        2.0, ge=0, description="mask_formation_mates: a heard drone moves with this one below this relative speed, m/s"
    )
    mate_closing: float = Field(
        0.5, ge=0, description="mask_formation_mates: a heard drone closing faster than this is an obstacle, m/s"
    )
    aware_dwell: float = Field(
        5.0,
        ge=0,
        description="Algorithm 1: a drone stays in collision-aware formation this long after it last sensed a "
        "return, so that a far obstacle flickering at the sensor's range does not switch its mode every step "
        "(entering is immediate; 0: it leaves the step nothing is sensed, the paper), s",
    )
    avoid_dwell: float = Field(
        0.5,
        ge=0,
        description="Algorithm 1: a drone in collision avoidance stays in it at least this long after E_collision "
        "was last positive (0: the paper), s",
    )
    avoid_release: float = Field(
        2.0,
        ge=0,
        description="Algorithm 1: a drone in collision avoidance leaves it only once D_obstacle exceeds "
        "R_c + this (entering at D_obstacle < R_c is immediate: safety is never delayed; 0: the paper), m",
    )
    # --- our extras: collision avoidance --------------------------------------------------
    avoid_toward_slot: bool = Field(
        True,
        description="Algorithm 4 steers a follower toward its slot at the formation's speed; off: avoidance is "
        "oblivious of the formation, as the paper says, and heads for the destination",
    )
    slot_horizon: bool = Field(
        True,
        description="a follower's course only avoids returns nearer than its way to the slot plus R_c (what lies "
        "well beyond the slot is its leader's to avoid); off: every return in range",
    )
    stopping_limit: bool = Field(
        True,
        description="in collision-aware formation and avoidance the speed is kept low enough to stop before the "
        "first return in the way, v <= sqrt(2 b (D - f_s - d_u/2))",
    )
    corridor_extra: float = Field(
        0.0,
        ge=0,
        description="the way checked for the stopping-distance limit is f_s + d_u/2 plus this on either side, m",
    )
    turn_one_way: bool = Field(
        False,
        description="a drone turning on the spot (slower than min_speed, its command more than 90 degrees off its "
        "heading) keeps turning the way it started until the command is within 90 degrees of its heading. Off by "
        "default: it ends the stress worlds' deadlocks, but the 10,000-drone fleets had more drone contacts with it "
        "(docs/method.md)",
    )
    turn_guard: bool = Field(
        True,
        description="in collision-aware formation and avoidance a turn whose arc (at the drone's speed and "
        "max_turn_rate, then its stopping distance straight on) passes within f_s + d_u/2 of a return on no drone "
        "it hears gives way to the nearest turn of a 15-degree fan whose arc is clear (none clear: the command "
        "stands)",
    )
    heard_turn_guard: bool = Field(
        True,
        description="at speed, a turn of more than 15 degrees whose path (flown as drones.py flies it, every drone "
        "heard flying straight on) comes within track_keepout of a heard drone waits: the drone brakes straight on "
        "first, if that keeps it farther from them and clear of every return",
    )
    keep_off_jointly: bool = Field(
        True,
        description="the keep-offs (leader_gap, keep_off_tracks, keep_off_heard) are one linear program: the "
        "command nearest to the chosen one within every cap (RVO2's linearProgram2; none: the one exceeding them "
        "least, linearProgram3). false: each cap in turn, and a later one can undo an earlier one",
    )
    squeeze_keepout: float = Field(
        1.5,
        ge=0,
        description="keep_off_jointly: a drone slower than min_speed whose every way forward the keep-offs close "
        "gets them again with each keep-out cut to this (centre to centre), m",
    )
    remember_side: bool = Field(
        True,
        description="Algorithm 4 keeps the side it took round an obstacle (side_hysteresis, side_memory, "
        "side_dwell, unblock_margin); off: each step takes the side of least deviation afresh",
    )
    side_hysteresis: float = Field(
        45.0,
        ge=0,
        description="Algorithm 4: keep the side chosen before unless the other deviates this much less, deg",
    )
    side_memory: float = Field(
        2.0,
        ge=0,
        description="seconds without a blocking obstacle before the chosen side is forgotten",
    )
    side_dwell: float = Field(
        0.5,
        ge=0,
        description="Algorithm 4: a side taken is kept at least this long before an obstacle running out "
        "of the view's edge may switch it, s",
    )
    unblock_margin: float = Field(
        10.0,
        ge=0,
        description="Algorithm 4: while passing an obstacle, the goal counts as clear only this far "
        "outside its cone, deg",
    )
    out_of_view_rules: bool = Field(
        True,
        description="an obstacle that runs out of the field of view hides how far it reaches: a goal beyond the "
        "view's edge past it counts as blocked, and it is passed on its other side",
    )
    hold_hidden_goal: bool = Field(
        True,
        description="out_of_view_rules: a goal found blocked beyond the view's edge stays blocked (by the nearest "
        "cone on that side) while it stays beyond that edge and anything is in view, though the obstacle that "
        "ran out of view there has slipped out of it",
    )
    back_away_when_surrounded: bool = Field(
        True,
        description="a drone whose every heading is blocked backs away from its nearest return (off: Algorithm 4 "
        "treats it as an obstacle with no visible edge)",
    )
    paper_gap_rule: bool = Field(
        False,
        description="Algorithm 4 line 6 as written: fly through a gap only when D_fs > R_c; off: when "
        "D_fs >= 2 f_s + d_u, the width a drone needs",
    )
    gap_edge_uncertainty: float = Field(
        0.5,
        ge=0,
        description="the gap rule measures D_fs less this many beam spacings of arc at each inner edge "
        "(a true edge lies between the last return and the first miss; 0 is the paper's rule as written)",
    )
    edge_margin_beams: float = Field(
        1.0,
        ge=0,
        description="extra clearance past a visible edge, in beam spacings (the edge lies "
        "somewhere between the last return and the first miss; 0: f_s + d_u/2 only, the paper's)",
    )
    merge_unseen_gaps: bool = Field(
        True,
        description="a gap whose inner edges were not both seen to end is closed, unless the free beams between "
        "them span the gap needed",
    )
    # --- our extras: other drones -----------------------------------------------------------
    track_movers: bool = Field(
        True,
        description="drone-sized returns are tracked from scan to scan, and a moving one is avoided where it "
        "will be (controllers.tracking)",
    )
    predict_horizon: float = Field(
        2.0,
        ge=0,
        description="a moving return (another drone) that will pass within twice the safety margin sooner "
        "than this is avoided where it will be, not where it is (0: off), s",
    )
    mover_size: float = Field(
        1.5, gt=0, description="only a return no wider than this (m) is tracked as a possible moving drone"
    )
    moving_speed: float = Field(1.0, ge=0, description="a track whose estimated speed is below this stands still, m/s")
    track_gap: float = Field(
        0.15,
        ge=0,
        description="a track not seen for longer than this is dropped; until then it coasts on its velocity "
        "and stays in the scan (a drone can sit between two beams for a few scans), s",
    )
    pass_bias: float = Field(
        0.5,
        ge=0,
        description="a mover is passed on the side that widens the miss, biased this far toward the left "
        "of the relative velocity (the drone's right when they meet), so that two drones meeting head-on "
        "both keep right, m",
    )
    track_confirm: float = Field(3.0, ge=1, description="observations of a track before its velocity is trusted")
    track_memory: float = Field(
        8.0,
        ge=2,
        description="the track filter fits a line over at most this many observations "
        "(more: steadier velocity, slower to follow a turn)",
    )
    keep_off_tracks: bool = Field(
        True,
        description="a drone caps its speed of approach to every confirmed track, relative to the track's "
        "velocity, so that it could stop track_keepout from it",
    )
    track_keepout: float = Field(
        3.0,
        ge=0,
        description="keep_off_tracks: the distance a drone could still stop at from a tracked drone (centre to "
        "centre; 0: off), m",
    )
    keep_off_movers_only: bool = Field(
        False,
        description="keep_off_tracks only for tracks moving faster than moving_speed (still ones are left "
        "to the stopping-distance rule)",
    )


MAX_GROUPS = 64
# guard_turn's fan of turns: every 15 degrees, to 165 either way
GUARD_STEP = math.radians(15.0)
GUARD_FAN = 11
# the keep-offs' half-planes: the leader, the tracks and every drone heard (sensors.neighbour)
KEEP_OFF_LINES = 1 + TRACKS + MAX_NEIGHBOURS
# guard_turn_from_heard looks at most this far ahead (s), and brakes only if that keeps it this much farther (m)
HEARD_HORIZON = 2.5
HEARD_GAIN = 0.25


def _constraints(name: str) -> dict:
    """The description and bounds of coaware's parameter ``name``, for a model that changes its default."""
    field = CoawareParams.model_fields[name]
    keep = {"description": field.description}
    for bound in field.metadata:
        keep.update({k: getattr(bound, k) for k in ("gt", "ge", "lt", "le") if getattr(bound, k, None) is not None})
    return keep


def workspace(beam_angles: np.ndarray) -> CoawareWorkspace:
    """A :class:`~swarmnav.records.CoawareWorkspace` for a sensor with these beam angles, made in
    Python for a run (:func:`new_workspace` makes the same in compiled code, for each thread of
    the parallel kernel; this one spares a compilation)."""
    beams = beam_angles.shape[0]

    def groups():
        return Groups(*(np.empty(MAX_GROUPS, dtype) for dtype in (np.int64, np.int64, np.bool_, np.bool_)))

    def cones():
        dtypes = (np.float64,) * 3 + (np.int64,) * 2 + (np.bool_,) * 2
        return Cones(*(np.empty(MAX_GROUPS, dtype) for dtype in dtypes))

    return CoawareWorkspace(
        beam_angles,
        beam_directions(beam_angles),  # the sensor's own, bit for bit (numpy's cos may round otherwise)
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty(beams),
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty((2, beams)),
        groups(),
        groups(),
        np.empty((3, MAX_GROUPS)),
        np.empty(MAX_GROUPS, np.int64),
        cones(),
        np.empty((2, MAX_BLOBS)),
        np.empty(MAX_BLOBS, np.bool_),
        np.empty(beams),
        np.empty(beams, np.bool_),
        new_lines(KEEP_OFF_LINES),
        np.empty(2),
        np.zeros(2, np.bool_),
    )


@njit(cache=True, inline="always")
def new_workspace(beam_angles):
    """A :class:`~swarmnav.records.CoawareWorkspace` for a sensor with these beam angles."""
    beams = beam_angles.shape[0]
    return CoawareWorkspace(
        beam_angles,
        beam_directions(beam_angles),
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty(beams),
        np.empty(beams),
        np.empty(beams, np.bool_),
        np.empty((2, beams)),
        new_groups(MAX_GROUPS),
        new_groups(MAX_GROUPS),
        np.empty((3, MAX_GROUPS)),
        np.empty(MAX_GROUPS, np.int64),
        new_cones(MAX_GROUPS),
        np.empty((2, MAX_BLOBS)),
        np.empty(MAX_BLOBS, np.bool_),
        np.empty(beams),
        np.empty(beams, np.bool_),
        new_lines(KEEP_OFF_LINES),
        np.empty(2),
        np.zeros(2, np.bool_),
    )


# --- small helpers -------------------------------------------------------------------------


@borrowing_inline
def usable_returns(r, valid, limit, out, out_valid):
    """``out`` = the returns that are valid and nearer than ``limit``, inf elsewhere;
    ``out_valid`` marks them."""
    for b in range(r.shape[0]):
        out_valid[b] = valid[b] and r[b] < limit
        out[b] = r[b] if out_valid[b] else np.inf


@borrowing_inline
def first_extreme(values, n, sign):
    """Index of the first largest (``sign`` 1) or smallest (-1) of ``values[:n]``, as
    ``np.argmax``/``np.argmin`` (which are not for functions compiled without reference counting)."""
    best = 0
    for q in range(1, n):
        if sign * values[q] > sign * values[best]:
            best = q
    return best


@borrowing_inline
def sort_by(keys, m, order):
    """``order[:m]`` = the indices of ``keys[:m]`` in increasing order (insertion sort: m is a
    handful of cones)."""
    for a in range(m):
        order[a] = a
        b = a
        while b > 0 and keys[order[b - 1]] > keys[a]:
            order[b] = order[b - 1]
            b -= 1
        order[b] = a


# --- Algorithm 1 ---------------------------------------------------------------------------


@compiled_only
def formation_collision_coawareness(i, obs, params, memory, W, out):
    """Algorithm 1 for drone ``i``: returns (mode, following) and writes its velocity into
    ``out.velocity``. ``W`` is the calling thread's :class:`~swarmnav.records.CoawareWorkspace`."""
    config = obs.config
    # line 4, and the fail-safe of lines 14-17: follow the leader while it is seen
    s = situation(i, obs, params, memory)
    # line 5
    D_obstacle = obstacle_distance(s, obs, params, memory, W)
    E_collision = config.collision_radius - D_obstacle
    # lines 6-13: STATE = (0 < E_formation, obstacle probable, 0 < E_collision)
    if critical(E_collision, i, s.t, params, memory):
        collision_avoidance(s, W, config, params, memory, out.velocity)
        mode = AVOIDANCE
    elif obstacle_probable(D_obstacle, s, params, memory):
        collision_aware_formation(s, W, config, params, memory, out.velocity)
        mode = COLLISION_AWARE
    else:
        forget_side(s, params, memory)
        if s.following:
            mode = keep_formation(s, config, params, out.velocity)
        else:
            lead_to(s, s.slot.target_x, s.slot.target_y, 1.0, 0.0, config, out.velocity)
            mode = SELF_LEAD
    keep_off(s, obs, params, memory, W, out.velocity)
    # last: a keep-off turns the command away from a drone, maybe toward an obstacle
    if mode == AVOIDANCE or mode == COLLISION_AWARE:
        turn_one_way(s, params, memory, out.velocity)
        guard_turn_from_heard(s, obs, W, params, out.velocity)
        guard_turn(s, obs, W, params, out.velocity)
        limit_to_stopping_distance(s, W, config, params, out.velocity)
    return mode, s.following


@borrowing_inline
def critical(E_collision, i, t, params, memory):
    """Algorithm 1's ``0 < E_collision``, entered at once. A drone already avoiding stays in
    avoidance while ``E_collision > -avoid_release`` or for ``avoid_dwell`` after E_collision was
    last positive: the nearest return of a drone between two beams comes and goes from scan to
    scan. Leaving is what waits, never entering."""
    if E_collision > 0.0:
        memory.last_critical[i] = t
        avoiding = True
    else:
        avoiding = memory.avoiding[i] and (
            E_collision > -params.avoid_release or t - memory.last_critical[i] < params.avoid_dwell
        )
    memory.avoiding[i] = avoiding
    return avoiding


@borrowing_inline
def obstacle_probable(D_obstacle, s, params, memory):
    """Algorithm 1's "obstacle probable": a return is sensed, or was within ``aware_dwell``
    (:func:`obstacle_distance` notes when)."""
    return D_obstacle < np.inf or s.t - memory.last_sensed[s.i] < params.aware_dwell


@borrowing_inline
def situation(i, obs, params, memory):
    """Algorithm 1, line 4, for drone ``i``: ``E_formation`` and where the drone heads for, as a
    :class:`~swarmnav.records.Situation`. Lines 14-17: without its leader in sight, the drone
    leads itself to its destination."""
    config = obs.config
    px = obs.position[i, 0]
    py = obs.position[i, 1]
    h = obs.heading[i]
    following = obs.leader_visible[i]
    lx = obs.leader_position[i, 0]
    ly = obs.leader_position[i, 1]
    dest_x, dest_y = obs.destination[i, 0], obs.destination[i, 1]
    if following:
        slot = track_slot(i, obs, memory.leader_heading, params)
        E_formation, distance_error = calculate_formation_error(lx, ly, slot.leader_heading, config, params)
    else:
        memory.leader_heading[i] = np.nan
        slot = Slot(px, py, 0.0, 0.0, 0.0, 0.0, px, py, dest_x, dest_y)  # no leader: the destination
        E_formation, distance_error = 0.0, 0.0
    goal = wrap_angle(math.atan2(slot.target_y - py, slot.target_x - px) - h)
    # the tangent-line rule looks at the destination; a follower's destination is its slot, so
    # that it passes a large obstacle on the side its leader took
    toward_destination = goal if following else wrap_angle(math.atan2(dest_y - py, dest_x - px) - h)
    return Situation(i, obs.t, px, py, h, obs.velocity[i, 0], obs.velocity[i, 1], following, lx, ly, distance_error,
                     E_formation, slot, goal, toward_destination, dest_x, dest_y)  # fmt: skip


@borrowing_inline
def obstacle_distance(s, obs, params, memory, W):
    """Algorithm 1, line 5: ``D_obstacle``, the nearest of the drone's usable returns (inf: none),
    which it leaves in ``W.returns`` for Algorithms 3 and 4. The leader's body is masked out
    (``leader_mask``), and with ``track_movers`` moving drones are added where they will be."""
    config = obs.config
    i = s.i
    r = obs.ranges[i]
    mask_leader(r, W.directions, s.heading, s.following, s.leader_x, s.leader_y,
                config.width / 2.0 + params.leader_mask, W.valid)  # fmt: skip
    if params.mask_formation_mates:
        mask_formation_mates(s, obs, params, W)
    memory.mover_beam[i], memory.mover_side[i] = track_movers(s, r, W, memory.tracks[i], config, params)
    usable_returns(W.scan, W.valid, np.inf, W.returns, W.valid)
    rr = W.returns
    D_obstacle = rr[first_extreme(rr, rr.shape[0], -1.0)]  # rr is inf wherever a return is not valid
    if D_obstacle < np.inf:
        memory.last_sensed[i] = s.t
    if params.hold_hidden_goal and params.out_of_view_rules:  # obstacle_in_the_way's only reader
        last = r.shape[0] - 1
        W.edge_on_heard[0] = math.isfinite(r[0]) and beam_on_a_heard_drone(i, obs, 0)
        W.edge_on_heard[1] = math.isfinite(r[last]) and beam_on_a_heard_drone(i, obs, last)
    return D_obstacle


@borrowing_inline
def mask_formation_mates(s, obs, params, W):
    """Unmark (in ``W.valid``) the returns on the body of every heard drone that flies with drone
    ``s.i``: relative speed below ``mate_speed``, closing no faster than ``mate_closing``, and
    farther than R_c (nearer, every return is an obstacle again). They are squad-mates holding
    formation, or drones keeping pace alongside: bending round them is what made the queue's
    last drones switch modes every step in open air (issue 19)."""
    i = s.i
    config = obs.config
    reach = config.width / 2.0 + params.leader_mask
    for k in range(obs.neighbour_count[i]):
        qx, qy = obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1]
        ux, uy = obs.neighbour_velocity[i, k, 0], obs.neighbour_velocity[i, k, 1]
        d = norm(qx, qy)
        if d <= config.collision_radius or norm(ux, uy) > params.mate_speed:
            continue
        if -(qx * ux + qy * uy) / d > params.mate_closing:
            continue
        unmark_near(obs.ranges[i], W.directions, s.heading, qx, qy, reach, W.valid)


@borrowing_inline
def keep_off(s, obs, params, memory, W, out_velocity):
    """Cap drone ``s.i``'s speed of approach to its leader (``leader_gap``), to every confirmed
    track (``keep_off_tracks``) and to every drone it hears on the neighbour channel
    (``keep_off_heard``), each relative to that drone's velocity, so that it could brake to a stop
    that far from it (``common.keep_off_line``). A 0.5 m body slips between 6° beams beyond about
    5 m and the tracks lose it; the channel says where it is.

    The caps go one after another unless ``keep_off_jointly``: then they are one linear program
    (``common.obey_together``), since one after another the last cap can turn a drone in a crowd
    straight at a drone it capped first (the 10,000-drone fleet, session 11). Jointly, a drone
    nearly still whose every way forward the caps close (two drones closer together than twice
    their keep-out on either side of its way) gets the program again with each keep-out cut to
    ``squeeze_keepout``: else it stays there for good."""
    i = s.i
    n = keep_off_lines(s, obs, params, memory, W, np.inf)
    if n == 0:
        return
    if not params.keep_off_jointly:
        obey_in_turn(W.keep_off, n, i, out_velocity)
        return
    wanted_x, wanted_y = out_velocity[i, 0], out_velocity[i, 1]
    wanted = norm(wanted_x, wanted_y)
    # a command faster than max_speed is the drone's to clip, not the program's
    radius = max(obs.config.max_speed, wanted)
    obey_together(W.keep_off, n, radius, W.keep_off_result, i, out_velocity)
    slow = params.min_speed
    if wanted <= slow or norm(out_velocity[i, 0], out_velocity[i, 1]) >= slow or norm(s.vx, s.vy) >= slow:
        return
    out_velocity[i, 0], out_velocity[i, 1] = wanted_x, wanted_y
    n = keep_off_lines(s, obs, params, memory, W, params.squeeze_keepout)
    obey_together(W.keep_off, n, radius, W.keep_off_result, i, out_velocity)


@borrowing_inline
def keep_off_lines(s, obs, params, memory, W, keepout_cap):
    """The keep-offs' half-planes for drone ``s.i`` in ``W.keep_off``, every keep-out at most
    ``keepout_cap`` m; returns how many."""
    i = s.i
    config = obs.config
    brake = params.brake_share * config.max_accel
    lines = W.keep_off
    n = 0
    if s.following:
        n = keep_off_line(lines, n, s.leader_x, s.leader_y, s.slot.leader_vx, s.slot.leader_vy,
                          min(params.leader_gap, keepout_cap), brake)  # fmt: skip
    n = keep_off_tracks(s, memory.tracks[i], params, min(params.track_keepout, keepout_cap), brake, lines, n)
    if params.keep_off_heard:
        vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
        gap = min(params.track_keepout, keepout_cap)
        for k in range(obs.neighbour_count[i]):
            n = keep_off_line(lines, n, obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1],
                              vx + obs.neighbour_velocity[i, k, 0], vy + obs.neighbour_velocity[i, k, 1], gap,
                              brake)  # fmt: skip
    return n


@borrowing_inline
def calculate_formation_error(lx, ly, leader_heading, config, params):
    """E_formation: distance error beyond tolerance, or the angular error beyond its
    tolerance expressed along the arc at the spacing, whichever is larger (m)."""
    d = norm(lx, ly)
    distance_error = d - config.spacing
    angular_error = abs(wrap_angle(math.atan2(ly, lx) - leader_heading)) if d > 1e-9 else 0.0
    E_distance = abs(distance_error) - config.tolerance
    E_angular = config.spacing * (angular_error - math.radians(params.angular_tolerance))
    return max(E_distance, E_angular), distance_error


# --- Algorithm 2 ---------------------------------------------------------------------------


@borrowing
def formation(s, target_x, target_y, config, params):
    """Algorithm 2: accelerate or decelerate from the distance error (eq. 1) and head along
    the bearing to the target, the slot (eq. 2, atan2), as the unit vector of eq. 3."""
    speed = s.slot.leader_speed + params.formation_gain * s.distance_error
    speed = min(config.max_speed, max(0.0, speed))
    x = target_x - s.x
    y = target_y - s.y
    angle = math.atan2(y, x)  # eq. 2
    dx, dy = math.cos(angle), math.sin(angle)  # eq. 3
    # do not overshoot a slot that is close: the leader's speed plus a gain on what is left
    speed = min(speed, s.slot.leader_speed + params.formation_gain * norm(x, y))
    return speed * dx, speed * dy


@borrowing_inline
def keep_formation(s, config, params, out_velocity):
    """No obstacle sensed: Algorithm 2 while ``E_formation > 0``; else the formation is not
    changed (with ``cruise``, the leader's velocity and a weak pull to the slot; without, the
    drone's own velocity). Returns the mode."""
    i = s.i
    if s.E_formation > 0.0:
        out_velocity[i, 0], out_velocity[i, 1] = formation(s, s.slot.target_x, s.slot.target_y, config, params)
        return FORMATION
    if not params.cruise:
        out_velocity[i, 0] = s.vx
        out_velocity[i, 1] = s.vy
        return FORMATION
    out_velocity[i, 0] = s.slot.leader_vx + params.cruise_gain * (s.slot.slot_x - s.x)
    out_velocity[i, 1] = s.slot.leader_vy + params.cruise_gain * (s.slot.slot_y - s.y)
    return CRUISE


@borrowing_inline
def lead_to(s, dest_x, dest_y, speed_factor, turn, config, out_velocity):
    """Fly drone ``s.i`` to ``(dest_x, dest_y)`` at cruise speed (scaled), stopping on it, the
    course turned by ``turn`` rad."""
    dist = norm(dest_x - s.x, dest_y - s.y)
    speed = speed_factor * approach_speed(dist, config.cruise_speed, config.max_accel, 0.5)
    angle = math.atan2(dest_y - s.y, dest_x - s.x) + turn
    out_velocity[s.i, 0] = speed * math.cos(angle)
    out_velocity[s.i, 1] = speed * math.sin(angle)


# --- Algorithm 3 ---------------------------------------------------------------------------


# Inlined into Algorithm 1 (its only caller): a call here, with the records passed field by field,
# cost coaware 4-7 % of its speed against the flat code before the records (benchmarks/RESULTS.md,
# session 9); inlined, the A/B is within 2 % and the cold compile no longer.
@borrowing_inline
def collision_aware_formation(s, W, config, params, memory, out_velocity):
    """Algorithm 3: an obstacle is sensed but not critical. If it lies on the way, shift the
    formation toward the side it will be passed on and slow down; the drone's followers follow
    the shifted drone, so the queue bends early. Nothing on the way: the reference formation."""
    aim = Aim(s.goal, s.toward_destination, course_horizon(s, config, params))
    # np.bool_, not a literal: numba would compile choose_course once per literal value
    course = choose_course(s, aim, np.bool_(False), W, config, params, memory)
    if course.side == 0.0:
        shift, factor, weight = 0.0, 1.0, 0.0
    else:
        shift, factor, weight = determine_new_formation(course.distance, course.side, config, params)
    if not s.following:
        lead_to(s, s.slot.target_x, s.slot.target_y, factor, weight * (course.heading - s.goal), config, out_velocity)
        return
    # newTemporaryFormation: the slot moved sideways by `shift`, fed to Formation (line 3)
    leader = (s.x + s.leader_x, s.y + s.leader_y)
    slot = slot_behind(leader[0], leader[1], s.slot.leader_heading, config.spacing, shift)
    target_x, target_y = head_for((s.x, s.y), leader, slot, (s.slot.leader_vx, s.slot.leader_vy), params)
    out_velocity[s.i, 0], out_velocity[s.i, 1] = formation(s, target_x, target_y, config, params)


@borrowing_inline
def determine_new_formation(D_obstacle, side, config, params):
    """Algorithm 3, line 2: the temporary formation is the slot shifted sideways toward the
    side the obstacle will be passed on (away from it), more as it gets closer, and a speed
    factor below one. Returns (shift, speed factor, weight)."""
    span = max(1e-9, config.sensor_range - config.collision_radius)
    weight = min(1.0, max(0.0, (config.sensor_range - D_obstacle) / span))
    return side * params.max_shift * weight, 1.0 - params.aware_slowdown * weight, weight


# --- Algorithm 4 ---------------------------------------------------------------------------


# Inlined into Algorithm 1 (its only caller): a call here, with the records passed field by field,
# cost coaware 4-7 % of its speed against the flat code before the records (benchmarks/RESULTS.md,
# session 9); inlined, the A/B is within 2 % and the cold compile no longer.
@borrowing_inline
def collision_avoidance(s, W, config, params, memory, out_velocity):
    """Algorithm 4: the obstacle is critically close. Take the course of :func:`choose_course`
    and brake to the free way along it. With ``avoid_toward_slot`` a follower keeps steering to
    its slot at the formation's speed; without, the drone is oblivious of the formation and
    heads for its destination, as the paper has it."""
    toward_slot = s.following and params.avoid_toward_slot
    if toward_slot or not s.following:
        aim = Aim(s.goal, s.toward_destination, course_horizon(s, config, params))
    else:
        to_destination = wrap_angle(math.atan2(s.dest_y - s.y, s.dest_x - s.x) - s.heading)
        aim = Aim(to_destination, to_destination, np.inf)
    # np.bool_, not a literal: numba would compile choose_course once per literal value
    course = choose_course(s, aim, np.bool_(True), W, config, params, memory).heading
    if toward_slot:
        speed = s.slot.leader_speed + params.formation_gain * s.distance_error
    elif s.following:
        speed = approach_speed(norm(s.dest_x - s.x, s.dest_y - s.y), config.cruise_speed, config.max_accel, 0.5)
    else:
        to_go = norm(s.slot.target_x - s.x, s.slot.target_y - s.y)
        speed = approach_speed(to_go, config.cruise_speed, config.max_accel, 0.5)
    speed = min(max(0.0, speed), params.avoid_speed * config.max_speed)
    ahead = free_way(W.returns, W.directions, course, config.width / 2.0 + 0.5 * config.safe_distance)
    margin = config.safe_distance + config.width / 2.0
    brake = params.brake_share * config.max_accel
    speed = min(speed, max(params.min_speed, math.sqrt(2.0 * brake * max(0.0, ahead - margin))))
    out_velocity[s.i, 0] = speed * math.cos(s.heading + course)
    out_velocity[s.i, 1] = speed * math.sin(s.heading + course)


@borrowing
def choose_course(s, aim, commit, W, config, params, memory):
    """Algorithm 4's choice of course, relative to the heading, as a
    :class:`~swarmnav.records.Course`: where to fly, the distance of the obstacle in the way,
    the side it is passed on (0: nothing is in the way) and whether it shows no visible edge.

    Obstacles (after the gap rule) become cones of headings that would pass within
    ``f_s + d_u/2`` of one of their returns; overlapping cones join, so a gap narrower than a
    drone plus two safe distances closes by itself, and the free headings between cones are the
    gaps one can fly through. The course is ``aim.goal`` when it is free. ``commit`` is set in
    collision avoidance: the side chosen then is kept (with ``remember_side``).
    """
    i = s.i
    m, k = obstacles_in_view(aim.horizon, W, config, params)  # lines 2 and 4-10
    hidden = memory.hidden_goal[i]
    q = obstacle_in_the_way(s, aim.goal, m, k, W, params, memory)  # a2 < d_u/2 + f_s
    if q < 0:
        forget_side(s, params, memory)
        return Course(aim.goal, np.inf, 0.0, False)
    memory.last_blocked[i] = s.t
    cones = W.joined
    # the side taken before: the tangent line's (lines 14-16: "the path is followed accordingly")
    # is kept while the obstacle blocks; the others only with remember_side
    side = memory.side[i]
    if params.back_away_when_surrounded and cones.right[q] <= -math.pi and cones.left[q] >= math.pi:
        rr = W.course_returns
        b_near = first_extreme(rr, rr.shape[0], -1.0)
        return Course(wrap_angle(W.beam_angles[b_near] + math.pi), cones.near[q], side, True)
    # lines 5-7: a gap beside it is flown through its middle
    left, right, gap_left, gap_right = passing_headings(q, k, cones, params)
    no_edge = not cones.left_visible[q] and not cones.right_visible[q]
    mover = int(memory.mover_beam[i])
    if cones.first[q] <= mover <= cones.last[q]:
        side = memory.mover_side[i]  # a moving drone: the side that widens the miss (tracking.py)
    elif gap_left != gap_right:
        # lines 4-7: more than one obstacle, and the gap beside this one is passable (the gap rule
        # kept them apart): "align the UAV to pass through the obstacles"
        side = LEFT if gap_left else RIGHT
    elif params.hold_hidden_goal and hidden != 0.0 and memory.hidden_goal[i] == hidden:
        side = -hidden  # the goal is still hidden beyond that edge: keep passing on the other side
    elif no_edge:
        if side == 0.0:  # lines 14-16
            side = tangent_line_side(aim.toward_destination, left, right, W, config)
    elif (
        params.out_of_view_rules
        and runs_out_of_view_on_one_side(q, W)
        and (side == 0.0 or s.t - memory.side_time[i] >= params.side_dwell)
    ):
        # how far it reaches there is unknown (its cone ends at the edge of the view, not at the
        # obstacle's), so the drone passes on the other side. Not within side_dwell of the last
        # switch: a drone turning on the spot brings an obstacle into and out of the view's edge
        # at every step, and switched sides at every step with it (a stress world where five
        # drones deadlocked)
        side = RIGHT if cones.last[q] == W.beam_angles.shape[0] - 1 else LEFT
    else:  # lines 11-13
        taken = side if params.remember_side else 0.0
        side = least_deviation_side(aim.goal, left, right, taken, commit and not (
            cones.left_visible[q] and cones.right_visible[q]), params)  # fmt: skip
    if side != memory.side[i]:
        memory.side[i] = side
        memory.side_time[i] = s.t
    heading = left if side == LEFT else right
    # a course past ±180° (turning away from a return closer than the margin) is the same turn
    # the short way round for the dynamics; keep it on the chosen side instead
    heading = min(math.pi - 1e-3, max(-math.pi + 1e-3, heading))
    return Course(heading, cones.near[q], side, no_edge)


@borrowing_inline
def obstacles_in_view(horizon, W, config, params):
    """Algorithm 4, line 2 and lines 4-10: the returns nearer than ``horizon``, grouped into
    obstacles with their visible edges, neighbours merged by the gap rule, and each cluster's
    cone of headings, overlapping cones joined (into ``W.joined``). Returns (clusters, cones)."""
    nb = W.beam_angles.shape[0]
    beta = W.beam_angles
    gap_needed = 2.0 * config.safe_distance + config.width
    beam_step = (beta[nb - 1] - beta[0]) / (nb - 1) if nb > 1 else 0.0
    usable_returns(W.scan, W.valid, horizon, W.course_returns, W.course_valid)
    rr = W.course_returns
    hit_points(rr, W.directions, W.points)
    scan = Scan(rr, beta, W.points, W.course_valid)
    n = detect_edges(scan, config.sensor_range, gap_needed, params.collinear_tolerance, W.groups)
    # merge when D_fs < the threshold: 2 f_s + d_u; or D_fs <= R_c, Algorithm 4 line 6 as written
    threshold = np.nextafter(config.collision_radius, np.inf) if params.paper_gap_rule else gap_needed
    m = merge_close_obstacles(scan, W.groups, n, threshold, params.gap_edge_uncertainty * beam_step,
                              params.merge_unseen_gaps, W.clusters)  # fmt: skip
    cones_of_clusters(m, rr, beam_step, W, config, params)
    return m, join_cones(m, W)


@borrowing_inline
def cones_of_clusters(m, rr, beam_step, W, config, params):
    """``W.cluster_cones``: for each of the ``m`` clusters, the headings that pass it by
    ``f_s + d_u/2`` (``edge_margin_beams`` more past a visible edge) and its nearest return."""
    margin = config.safe_distance + config.width / 2.0
    extra = params.edge_margin_beams * beam_step
    clusters, bounds = W.clusters, W.cluster_cones
    for c in range(m):
        first, last = clusters.first[c], clusters.last[c]
        bounds[0, c], bounds[1, c] = pass_headings(rr, W.beam_angles, first, last, margin,
                                                   extra if clusters.left_visible[c] else 0.0,
                                                   extra if clusters.right_visible[c] else 0.0)  # fmt: skip
        d = np.inf
        for b in range(first, last + 1):
            d = min(d, rr[b])
        bounds[2, c] = d


@borrowing_inline
def join_cones(m, W):
    """``W.joined``: the cones of the ``m`` clusters joined where they overlap (a sweep in order
    of their right bound); returns how many are left."""
    clusters, bounds, joined, order = W.clusters, W.cluster_cones, W.joined, W.order
    right, left, near = bounds[0], bounds[1], bounds[2]
    sort_by(right, m, order)
    k = 0 * m  # 0 * n, not 0: numba would compile the helpers it is passed to once more for a literal
    for q in range(m):
        c = order[q]
        if k > 0 and right[c] <= joined.left[k - 1]:
            if left[c] > joined.left[k - 1]:
                joined.left[k - 1] = left[c]
                joined.left_visible[k - 1] = clusters.left_visible[c]
            if near[c] < joined.near[k - 1]:
                joined.near[k - 1] = near[c]
            joined.first[k - 1] = min(joined.first[k - 1], clusters.first[c])
            joined.last[k - 1] = max(joined.last[k - 1], clusters.last[c])
            continue
        joined.right[k], joined.left[k], joined.near[k] = right[c], left[c], near[c]
        joined.left_visible[k], joined.right_visible[k] = clusters.left_visible[c], clusters.right_visible[c]
        joined.first[k], joined.last[k] = clusters.first[c], clusters.last[c]
        k += 1
    return k


@borrowing_inline
def obstacle_in_the_way(s, goal, m, k, W, params, memory):
    """The joined cone that holds the heading ``goal`` (the paper's ``a2 < d_u/2 + f_s``: flying
    that way would pass too close to one of its returns), or -1. A drone already going round
    something (``remember_side``) needs the goal clear by ``unblock_margin`` before it turns back
    to it, or it chatters on the cone's boundary. With ``out_of_view_rules``, a goal beyond the
    edge of the view, past an obstacle that runs out of view on that side, is taken as blocked
    by it: nothing says the obstacle ends before the goal's bearing.

    With ``hold_hidden_goal`` that goal stays blocked, by the nearest cone on its side, while it
    stays beyond that edge. A drone turning away from it brings the obstacle out of view at the
    edge within a step (4.5° at 90°/s); taken as free then, the goal turned the drone back, the
    obstacle came into view again, and the drone turned one step each way for 550 s (stress
    worlds 1580 and 7839, session 12). The hold ends when the goal comes into view or nothing is
    in view. A goal that goes from beyond one edge to beyond the other without coming into view
    has gone round behind the drone: it stays held, the same way round (a drone in a pocket whose
    goal lay behind it turned three steps each way for 560 s, stress world 14506). It does not
    begin on a return that lies on a drone the drone hears (``W.edge_on_heard``): a drone moves
    out of view by itself, and held on drones in the crowds of the 10,000-drone fleet, drones
    deadlocked."""
    cones, clusters, beta = W.joined, W.clusters, W.beam_angles
    i = s.i
    nb = beta.shape[0]
    remembering = params.remember_side and memory.side[i] != 0.0
    hold = math.radians(params.unblock_margin) if remembering else 0.0
    blocker = -1
    for q in range(k):
        if cones.right[q] - hold < goal < cones.left[q] + hold:
            blocker = q
    beyond = 1.0 if goal > beta[nb - 1] else (-1.0 if goal < beta[0] else 0.0)
    if params.hold_hidden_goal and beyond != 0.0 and beyond == -memory.hidden_goal[i]:
        # beyond the other edge without coming into view: the goal went round behind the drone
        # (from +179° to -179°), so it is still the same way round, past the edge it was held at
        beyond = memory.hidden_goal[i]
        goal += 2.0 * math.pi * beyond
    # nothing in view (k == 0) ends a hold too: no cone blocks then, and choose_course forgets it
    if beyond != memory.hidden_goal[i]:
        memory.hidden_goal[i] = 0.0
    if blocker < 0 and k > 0 and params.out_of_view_rules:
        top = first_extreme(cones.left, k, 1.0)
        bottom = first_extreme(cones.right, k, -1.0)
        held = params.hold_hidden_goal and memory.hidden_goal[i] == beyond
        if (
            beyond > 0.0
            and goal > cones.left[top]
            and (held or (clusters.last[m - 1] == nb - 1 and not clusters.left_visible[m - 1]))
        ):
            blocker = top
        elif (
            beyond < 0.0
            and goal < cones.right[bottom]
            and (held or (clusters.first[0] == 0 and not clusters.right_visible[0]))
        ):
            blocker = bottom
        # a drone at the edge moves on by itself: what slips out of view there says nothing
        if blocker >= 0 and (held or not W.edge_on_heard[1 if beyond > 0.0 else 0]):
            memory.hidden_goal[i] = beyond
    return blocker


@borrowing_inline
def passing_headings(q, k, cones, params):
    """The headings that pass cone ``q`` on its left and on its right, and whether a gap lies on
    either side: where a gap narrower than ``gap_middle_below`` separates it from the next cone,
    the heading goes through the middle of that gap (Algorithm 4, line 7: "align the UAV to pass
    through the obstacles")."""
    left = cones.left[q]
    right = cones.right[q]
    gap_width = math.radians(params.gap_middle_below)
    gap_left = q + 1 < k and cones.right[q + 1] - left < gap_width
    gap_right = q > 0 and right - cones.left[q - 1] < gap_width
    if gap_left:
        left = 0.5 * (left + cones.right[q + 1])
    if gap_right:
        right = 0.5 * (right + cones.left[q - 1])
    return left, right, gap_left, gap_right


@borrowing_inline
def tangent_line_side(toward_destination, left, right, W, config):
    """Algorithm 4, lines 14-16: an obstacle with no visible edge is passed on the side the
    tangent line to the destination points to, seen from its nearest return. (The nearest return
    is looked for within ``f_s + d_u/2`` *radians* of the cone: a wide window, kept as it was.)"""
    margin = config.safe_distance + config.width / 2.0
    rr, beta = W.course_returns, W.beam_angles
    b_near = W.clusters.first[0]
    best = np.inf
    for b in range(beta.shape[0]):
        if rr[b] < best and right - margin <= beta[b] <= left + margin:
            best = rr[b]
            b_near = b
    return LEFT if wrap_angle(toward_destination - beta[b_near]) >= 0.0 else RIGHT


@borrowing_inline
def runs_out_of_view_on_one_side(q, W):
    """Whether joined cone ``q``'s obstacle reaches the edge of the field of view on one side only."""
    return (W.joined.last[q] == W.beam_angles.shape[0] - 1) != (W.joined.first[q] == 0)


@borrowing_inline
def least_deviation_side(goal, left, right, side, commit, params):
    """Algorithm 4, lines 11-13: pass on the side whose heading deviates least from ``goal``. A
    side already taken (``side``) is kept unless the other deviates ``side_hysteresis`` less,
    and not switched at all while ``commit`` (close to an obstacle not wholly in view: a drone
    that changes its mind halfway ends up in front of the obstacle's middle)."""
    dev_left = abs(left - goal)
    dev_right = abs(right - goal)
    hysteresis = math.radians(params.side_hysteresis)
    if side == 0.0:
        return LEFT if dev_left <= dev_right else RIGHT
    if not commit:
        if side == LEFT and dev_left > dev_right + hysteresis:
            return RIGHT
        if side == RIGHT and dev_right > dev_left + hysteresis:
            return LEFT
    return side


@borrowing_inline
def forget_side(s, params, memory):
    """The side taken round an obstacle is forgotten ``side_memory`` after the last one blocked;
    a goal held blocked beyond the view's edge (``hold_hidden_goal``) as soon as nothing blocks."""
    memory.hidden_goal[s.i] = 0.0
    if s.t - memory.last_blocked[s.i] > params.side_memory:
        memory.side[s.i] = 0.0


@borrowing_inline
def course_horizon(s, config, params):
    """How far ahead obstacles matter for the course: the whole sensor range for a drone
    leading itself; for a follower (with ``slot_horizon``), the way to its slot plus R_c."""
    if not s.following or not params.slot_horizon:
        return np.inf
    return norm(s.slot.target_x - s.x, s.slot.target_y - s.y) + config.collision_radius


@borrowing_inline
def commanded_turn(s, out_velocity):
    """Drone ``s.i``'s commanded speed and the direction of its command relative to its heading
    (rad, in [-pi, pi)): what the last rules of Algorithm 1 (turn_one_way, guard_turn, the
    stopping limit) read before they change the command."""
    i = s.i
    speed = norm(out_velocity[i, 0], out_velocity[i, 1])
    return speed, wrap_angle(math.atan2(out_velocity[i, 1], out_velocity[i, 0]) - s.heading)


@borrowing_inline
def command_toward(s, speed, turn, out_velocity):
    """Command drone ``s.i`` to fly at ``speed`` along its heading turned by ``turn`` rad."""
    out_velocity[s.i, 0] = speed * math.cos(s.heading + turn)
    out_velocity[s.i, 1] = speed * math.sin(s.heading + turn)


@borrowing_inline
def turn_one_way(s, params, memory, out_velocity):
    """A command more than 90° off the heading makes the drone stop and turn on the spot (a drone
    flies only the part of its command along its heading, drones.py). Such a turn goes on the way
    the last one went: a drone whose course flipped between the two sides of it at every step
    turned back and forth by one step and stood still for 570 s (a stress world, issue 19). A
    command within 90° of the heading, or a speed above ``min_speed``, ends the turn: two drones
    side by side that each kept to the way they began a turn at 7 m/s turned into each other.
    Off without ``turn_one_way``."""
    if not params.turn_one_way:
        return
    i = s.i
    command, turn = commanded_turn(s, out_velocity)
    if command < 1e-12:
        return
    # only on the spot: at speed the heading sweeps an arc, and the turn guard watches that
    if abs(turn) <= 0.5 * math.pi or norm(s.vx, s.vy) > params.min_speed:
        memory.turn_sign[i] = 0.0
        return
    way = 1.0 if turn > 0.0 else -1.0
    if memory.turn_sign[i] == 0.0 or memory.turn_sign[i] == way:
        memory.turn_sign[i] = way
        return
    # the other way round: as far as the drone turns that way, short of the half turn
    command_toward(s, command, memory.turn_sign[i] * (math.pi - 1e-3), out_velocity)


@borrowing_inline
def guard_turn_from_heard(s, obs, W, params, out_velocity):
    """The turn guard for the drones it hears. A drone flies along its heading (drones.py), so a
    turn at speed sweeps its velocity through every bearing between the heading and the command,
    whatever speed is commanded: in the crowds of the 10,000-drone fleet two drones that each
    turned back from the other swept their headings through the other's bearing and met (session
    11). When the commanded turn, flown as drones.py flies it with every heard drone flying
    straight on (``common.heard_clearance``), comes within ``track_keepout`` of one, and braking
    straight on keeps the drone farther from them and clear of every return, it brakes straight
    on first: the slower it flies, the tighter the turn. Off without ``heard_turn_guard``."""
    if not params.heard_turn_guard:
        return
    i = s.i
    config = obs.config
    command, turn = commanded_turn(s, out_velocity)
    speed = norm(s.vx, s.vy)
    if command < 1e-12 or abs(turn) <= GUARD_STEP or speed <= params.min_speed or obs.neighbour_count[i] == 0:
        return
    # look as far as the drone takes to stop, and half a second more
    steps = int(min(HEARD_HORIZON, speed / config.max_accel + 0.5) / config.dt) + 1
    turning = heard_clearance(i, obs, turn, command, steps)
    if turning >= params.track_keepout or heard_clearance(i, obs, 0.0, 0.0, steps) <= turning + HEARD_GAIN:
        return
    if clear_of_every_return(s, obs, W, 0.0, speed):
        out_velocity[i, 0] = 0.0
        out_velocity[i, 1] = 0.0


@borrowing_inline
def guard_turn(s, obs, W, params, out_velocity):
    """Turn only along a path that stays f_s + d_u/2 clear of every obstacle. A drone turns at
    ``max_turn_rate`` along an arc of radius speed / turn rate and cannot brake faster than
    ``max_accel``: a course across an obstacle's front chosen 5 m from it at 8 m/s sweeps the
    drone into it, whatever speed is then commanded (issue 19). When the commanded turn's path
    (the arc, then the stopping distance straight on) is not clear, the command takes the
    nearest turn of a fan (every ``GUARD_STEP``) whose path is; if none is, it is left alone.

    Only returns on no drone it hears count (:func:`still_returns`): a drone flying alongside
    moves with the turning one, so its return now is not where the arc meets it, and two drones
    side by side that each refused to turn toward the other flew off the arena together. The
    keep-offs are what keeps drones apart. Off without ``turn_guard``."""
    if not params.turn_guard:
        return
    config = obs.config
    command, turn = commanded_turn(s, out_velocity)
    if command < 1e-12:
        return
    speed = norm(s.vx, s.vy)
    # clear of every usable return is clear of the still ones: the common case, and cheaper
    if clear_of_every_return(s, obs, W, turn, speed):
        return
    stop = speed * speed / (2.0 * config.max_accel)
    margin = config.safe_distance + config.width / 2.0
    rate = config.max_turn_rate
    rr = still_returns(s, obs, params, W)
    if turn_clearance(rr, W.directions, turn, speed, rate, stop, margin) >= margin:
        return
    best, best_off = turn, np.inf
    for k in range(-GUARD_FAN, GUARD_FAN + 1):
        candidate = k * GUARD_STEP
        off = abs(wrap_angle(candidate - turn))
        if off < best_off and turn_clearance(rr, W.directions, candidate, speed, rate, stop, margin) >= margin:
            best, best_off = candidate, off
    command_toward(s, command, best, out_velocity)


@borrowing_inline
def clear_of_every_return(s, obs, W, turn, speed):
    """Whether drone ``s.i``'s path for a turn of ``turn`` rad at ``speed`` (the arc, then its
    stopping distance straight on: ``edges.turn_clearance``) stays ``f_s + d_u/2`` clear of every
    usable return (``W.valid``), which it leaves in ``W.still_returns``."""
    config = obs.config
    margin = config.safe_distance + config.width / 2.0
    stop = speed * speed / (2.0 * config.max_accel)
    usable_returns(obs.ranges[s.i], W.valid, np.inf, W.still_returns, W.still_valid)
    return turn_clearance(W.still_returns, W.directions, turn, speed, config.max_turn_rate, stop, margin) >= margin


@borrowing_inline
def still_returns(s, obs, params, W):
    """The drone's usable returns (``W.valid``: not its leader) less those on the body of any
    drone it hears, in ``W.still_returns``, which it returns."""
    i = s.i
    r = obs.ranges[i]
    for b in range(r.shape[0]):
        W.still_valid[b] = W.valid[b]
    reach = obs.config.width / 2.0 + params.leader_mask
    for k in range(obs.neighbour_count[i]):
        unmark_near(r, W.directions, s.heading, obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1],
                    reach, W.still_valid)  # fmt: skip
    usable_returns(r, W.still_valid, np.inf, W.still_returns, W.still_valid)
    return W.still_returns


@borrowing_inline
def limit_to_stopping_distance(s, W, config, params, out_velocity):
    """Scale the command down so the drone could brake to a stop ``f_s + d_u/2`` short of the
    first return in its way (the paper's "starts to decelerate" as D_obstacle falls). The way
    is a corridor a little wider than the safety margin along the current heading and along
    the commanded direction (the drone sweeps between them while it turns); a command leading
    away from every return is left alone, so a drone that came too close can still leave.
    Off without ``stopping_limit``."""
    if not params.stopping_limit:
        return
    i = s.i
    speed, direction = commanded_turn(s, out_velocity)
    if speed < 1e-12:
        return
    margin = config.safe_distance + config.width / 2.0
    half_width = margin + params.corridor_extra
    rr, directions = W.returns, W.directions
    ahead = min(free_way(rr, directions, 0.0, half_width), free_way(rr, directions, direction, half_width))
    if ahead == np.inf:
        return
    limit = math.sqrt(2.0 * params.brake_share * config.max_accel * max(0.0, ahead - margin))
    limit = max(limit, min(params.min_speed, speed))
    if speed > limit:
        out_velocity[i, 0] *= limit / speed
        out_velocity[i, 1] *= limit / speed


# --- the kernels -----------------------------------------------------------------------------


@njit(cache=True, inline="always")
def coaware_kernel(obs, params, memory, out):
    coaware_kernel_in(new_workspace(obs.beam_angles), obs, params, memory, out)


@borrowing
def coaware_kernel_in(W, obs, params, memory, out):
    """:func:`coaware_kernel` in the :class:`~swarmnav.records.CoawareWorkspace` ``W`` (made once
    per run: making its arrays every step cost 5 % of `paper`'s run time). The compiled loop and
    the engine's timing of a decision call this one compiled function."""
    n = obs.position.shape[0]
    # 0 * n: numba would compile _decide_chunk once more for a literal 0
    _decide_chunk(W, 0 * n, n, obs, params, memory, out)


@njit(cache=True)
def coaware_kernel_parallel(chunks, obs, params, memory, out):
    """:func:`coaware_kernel` with the drones split into ``chunks`` chunks, one per thread."""
    _decide_threads(chunks, obs.t, obs.position, obs.velocity, obs.heading, obs.destination, obs.leader_visible,
                    obs.leader_position, obs.leader_velocity, obs.leader_heading, obs.ranges, obs.beam_angles,
                    obs.active, obs.config, obs.neighbour_count, obs.neighbour_id, obs.neighbour_position,
                    obs.neighbour_velocity, params, memory, out)  # fmt: skip


# Twenty-one parameters: numba's parallel loops take arrays, scalars and records of those, but not a
# record that holds a record (the observations hold the drones' config), so the observations come
# in field by field and are made into a record again inside the loop.
# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet makes each thread's workspace
@njit(cache=True, parallel=True, _nrt=True)
def _decide_threads(chunks, t, position, velocity, heading, destination, leader_visible, leader_position,
                    leader_velocity, leader_heading, ranges, beam_angles, active, config, neighbour_count,
                    neighbour_id, neighbour_position, neighbour_velocity, params, memory, out):  # fmt: skip
    n = position.shape[0]
    for c in prange(chunks):
        obs = Observations(t, position, velocity, heading, destination, leader_visible, leader_position,
                           leader_velocity, leader_heading, ranges, beam_angles, active, config, neighbour_count,
                           neighbour_id, neighbour_position, neighbour_velocity)  # fmt: skip
        decide_chunk(new_workspace(beam_angles), c * n // chunks, (c + 1) * n // chunks, obs, params, memory, out)


@compiled_only
def decide_chunk(W, first, last, obs, params, memory, out):
    """Algorithm 1 for drones ``first`` .. ``last - 1`` in the workspace ``W`` (one per thread)."""
    for i in range(first, last):
        if not obs.active[i]:
            continue
        mode, following = formation_collision_coawareness(i, obs, params, memory, W, out)
        out.mode[i] = mode
        out.following[i] = following


_decide_chunk = inlined_copy(decide_chunk)


class Coaware(CompiledController):
    """The paper's formation/collision co-awareness, with our documented extras."""

    name = "coaware"
    Params = CoawareParams
    kernel = coaware_kernel
    parallel_kernel = coaware_kernel_parallel
    new_scratch = workspace
    scratch_kernel = coaware_kernel_in

    @property
    def wanted_neighbours(self) -> int:
        heard = self.params.mask_formation_mates or self.params.keep_off_heard
        return int(self.params.neighbours) if heard else 0

    def new_memory(self, n_drones: int) -> CoawareMemory:
        return CoawareMemory(
            side=np.zeros(n_drones),
            side_time=np.zeros(n_drones),
            last_blocked=np.full(n_drones, -np.inf),
            last_sensed=np.full(n_drones, -np.inf),
            avoiding=np.zeros(n_drones, np.bool_),
            last_critical=np.full(n_drones, -np.inf),
            leader_heading=no_leader_heading(n_drones),
            mover_beam=np.zeros(n_drones),
            mover_side=np.zeros(n_drones),
            tracks=new_tracks(n_drones),
            turn_sign=np.zeros(n_drones),
            hidden_goal=np.zeros(n_drones),
        )


# The paper's rules: every extra of coaware off (docs/method.md lists them)
LITERAL = {
    "cruise": False,
    "lead_time": 0.0,
    "heading_smoothing": 0.0,
    "leader_keepout": 0.0,
    "leader_gap": 0.0,
    "avoid_toward_slot": False,
    "slot_horizon": False,
    "stopping_limit": False,
    "turn_guard": False,
    "heard_turn_guard": False,
    "keep_off_jointly": False,
    "remember_side": False,
    "out_of_view_rules": False,
    "hold_hidden_goal": False,
    "back_away_when_surrounded": False,
    "paper_gap_rule": True,
    "gap_edge_uncertainty": 0.0,
    "edge_margin_beams": 0.0,
    "merge_unseen_gaps": False,
    "track_movers": False,
    "keep_off_tracks": False,
    "mask_formation_mates": False,
    "keep_off_heard": False,
    "aware_dwell": 0.0,
    "avoid_release": 0.0,
    "avoid_dwell": 0.0,
}

CoawareLiteralParams = create_model(
    "CoawareLiteralParams",
    __base__=CoawareParams,
    __doc__="coaware's parameters with every extra off by default: the paper's Algorithms 1-4 as written.",
    **{
        name: (CoawareParams.model_fields[name].annotation, Field(value, **_constraints(name)))
        for name, value in LITERAL.items()
    },
)


class CoawareLiteral(Coaware):
    """The paper's Algorithms 1-4 as written: coaware with every extra off (the same compiled
    code; only the defaults of its parameters differ, and any can still be set)."""

    name = "coaware-literal"
    Params = CoawareLiteralParams


__all__ = ["LITERAL", "Coaware", "CoawareLiteral", "CoawareLiteralParams", "CoawareParams"]
