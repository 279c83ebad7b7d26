"""``coaware``'s parameters (:class:`CoawareParams`): the choices the paper leaves open, the
readings of what it leaves unsaid, and the switches of our extras, each "off" the paper's rule; and
:data:`LITERAL`, those switches all off, the defaults of ``coaware-literal``
(:class:`CoawareLiteralParams`), which reads the paper as its text supports (docs/method.md). The extras are listed
in :mod:`~swarmnav.controllers.coaware.decision`'s docstring and described in docs/method.md."""

from __future__ import annotations

from pydantic import Field, create_model

from swarmnav.controllers.base import ControllerParams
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
    back_off: bool = Field(
        False,
        description="eq. 1's deceleration goes on below zero: a follower nearer its leader than the spacing, "
        "with a leader too slow to open the gap, backs away along the bearing (at most cruise_speed)",
    )
    # --- readings of the paper: coaware-literal takes the one its text supports -------------
    avoid_aim_destination: bool = Field(
        False,
        description="Algorithm 4 without avoid_toward_slot: a follower aims its course at the swarm's "
        "destination; off (both controllers): at its leader, which the paper names as what a follower goes "
        "by ('the followers try to maintain the formation while following the leader')",
    )
    # --- our extras: formation keeping ------------------------------------------------------
    slot_steering: bool = Field(
        False,
        description="a queue follower steers to a slot spacing behind its leader along the leader's heading; off (both "
        "controllers): eqs. 1-3 as written, a pursuit of the leader along the bearing to it at v_L + k (d - "
        "spacing). A place beside the leader is a slot either way",
    )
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
        0.0,
        ge=0,
        description="a follower approaches its leader no faster than it could brake to a stop this far "
        "from it (centre to centre; 0 turns the guard off), m",
    )
    reciprocal: bool = Field(
        True,
        description="a drone heard on the neighbour channel is no obstacle: its returns are masked and it is "
        "avoided by ORCA's reciprocal half-plane (radius width/2 + f_s, horizon reciprocal_horizon) in the "
        "keep-offs' linear program; off: its returns are obstacles, as the paper's",
    )
    reciprocal_horizon: float = Field(
        3.0, gt=0, description="reciprocal: ORCA's time horizon tau for the drones heard, s"
    )
    keep_right: float = Field(
        60.0, ge=0, le=90, description="reciprocal: a drone the drones it hears slow below half its command "
        "asks again with its command turned this far right (0: off), deg"
    )
    # --- our extras: calm modes ------------------------------------------------------------
    mask_formation_mates: bool = Field(
        False,
        description="returns on the body of a drone heard on the neighbour channel that moves with this one "
        "(relative speed below mate_speed, closing no faster than mate_closing) and is farther than R_c are not "
        "obstacles: squad-mates flying in formation ahead are not to be bent around; off: every return is an "
        "obstacle, as in the paper",
    )
    neighbours: int = Field(
        16,
        ge=0,
        le=MAX_NEIGHBOURS,
        description="mask_formation_mates: how many of the nearest drones coaware asks to hear on the neighbour "
        "channel when the scenario's sensors.neighbour.max_neighbours is unset (8: on crossing, 4 let two of the 16 "
        "drones meeting in the middle touch)",
    )
    keep_off_heard: bool = Field(
        False,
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
        15.0,
        ge=0,
        description="Algorithm 1: a drone stays in collision-aware formation this long after it last sensed a return, "
        "so that an obstacle flickering at the sensor's range does not switch its mode every step (entering is "
        "immediate; 0: the paper). 15 s is three sensor ranges at paper's 8 m/s: 0.098 switches per drone-second on "
        "paper's seeds 0-9, against 0.135 at 5 s, s",
    )
    avoid_dwell: float = Field(
        0.0,
        ge=0,
        description="Algorithm 1: a drone in collision avoidance stays in it at least this long after E_collision "
        "was last positive (0: the paper), s",
    )
    avoid_release: float = Field(
        0.0,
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
        False,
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
        True,
        description="a drone turning on the spot (slower than min_speed, its command more than 90 degrees off its "
        "heading) keeps turning the way it started until the command is within 90 degrees of its heading: a course "
        "that flips with the heading as the view turns otherwise turns the drone back and forth for good "
        "(docs/method.md)",
    )
    turn_guard: bool = Field(
        True,
        description="in collision-aware formation and avoidance a turn whose arc (at the drone's speed and "
        "max_turn_rate, then its stopping distance straight on) passes within f_s + d_u/2 of a return on no drone "
        "it hears gives way to the nearest turn of a 15-degree fan whose arc is clear (none clear: the command "
        "stands)",
    )
    turn_guard_fallback: bool = Field(
        False,
        description="opt-in: when turn_guard finds no turn of its fan clear and the drone cannot stop "
        "within f_s + d_u/2, the command takes the turn that keeps the most clearance from the returns "
        "(off: the command stands). With it, 9 drones did not arrive on the 10,000-drone fleet's seeds 1-3, "
        "against 2 without",
    )
    heard_turn_guard: bool = Field(
        True,
        description="at speed, a turn of more than 15 degrees whose path (flown as drones.py flies it, every drone "
        "heard flying straight on) comes within track_keepout of a heard drone waits: the drone brakes straight on "
        "first, if that keeps it farther from them and clear of every return. Off, the 10,000-drone fleet's seeds 1 "
        "and 3 have 1 and 2 drone contacts by 330 s, in turns reciprocal asks for that a drone cannot fly at once",
    )
    heard_turn_side: bool = Field(
        False,
        description="at speed, a turn of more than 90 degrees whose sweep passes the bearing of the nearest "
        "drone heard goes the other way round, if that way is clear of every heard drone and every return: two drones "
        "sent back at once then turn away from each other. Only with heard_turn_guard",
    )
    leave_alongside: bool = Field(
        False,
        description="with drones taken as obstacles, a drone the keep-off holds straight on beside another that keeps "
        "pace, its destination behind it, turns away from that drone. Without it 8 of 400 ring-swap worlds "
        "lose such a pair that flies off together",
    )
    heard_guard_after_turn_guard: bool = Field(
        False,
        description="opt-in: heard_turn_guard checks the turn that turn_guard leaves, the one flown (off: the command "
        "before turn_guard, so that a turn turn_guard puts in its place is flown unchecked against the drones heard). "
        "Off: on the 10,000-drone fleet's seeds 1-7 it left 25 drones short of their destination, against 9",
    )
    predict_heard_turns: bool = Field(
        False,
        description="opt-in: heard_turn_guard predicts each heard drone turning and accelerating on as its last two "
        "messages show (at most max_turn_rate and max_accel); off: every heard drone flies straight on at its "
        "velocity. Off: noisy stress worlds 14,506 and 14,660 meet an obstacle with it (1.09 m deep)",
    )
    keep_off_jointly: bool = Field(
        False,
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
        "view's edge past it counts as blocked, and it is passed on its other side, so only a visible edge is "
        "bypassed (Algorithm 4, lines 12-13; both controllers). Off, the old literal reading, no seed of paper "
        "arrives",
    )
    hold_hidden_goal: bool = Field(
        False,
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
        0.0,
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
        False,
        description="drone-sized returns are tracked from scan to scan, and a moving one is avoided where it "
        "will be (controllers.tracking)",
    )
    predict_horizon: float = Field(
        2.0,
        ge=0,
        description="a moving return (another drone) that will pass within twice the safety margin sooner "
        "than this is avoided where it will be, not where it is (0: off), s",
    )
    mover_side_in_view: bool = Field(
        False,
        description="opt-in: the side that widens a moving drone's miss is not taken when the cone in the "
        "way runs out of the view on that side; the cone is then passed by the obstacle's rules. On noisy stress seeds "
        "60,000-69,999 it raises the least clearance from 0.62 m to 1.65 m "
        "(tests/worlds/stress-68374-noise.yaml)",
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
        False,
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


def _constraints(name: str) -> dict:
    """The description and bounds of coaware's parameter ``name``, for a model that changes its default."""
    field = CoawareParams.model_fields[name]
    keep = {"description": field.description}
    for bound in field.metadata:
        keep.update({k: getattr(bound, k) for k in ("gt", "ge", "lt", "le") if getattr(bound, k, None) is not None})
    return keep


# The paper's rules: every extra of coaware off (docs/method.md lists them)
LITERAL = {
    "reciprocal": False,
    "back_off": False,
    "slot_steering": False,
    "cruise": False,
    "leader_gap": 0.0,
    "avoid_toward_slot": False,
    "slot_horizon": False,
    "stopping_limit": False,
    "turn_one_way": False,
    "turn_guard": False,
    "turn_guard_fallback": False,
    "heard_turn_guard": False,
    "keep_off_jointly": False,
    "remember_side": False,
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
    "heard_turn_side": False,
    "leave_alongside": False,
    "avoid_release": 0.0,
    "avoid_dwell": 0.0,
}


# coaware with the drones it hears taken as obstacles (reciprocal off), and the opt-ins written for
# that reading on: the mates masked, the keep-offs, the tracks and the heard-turn guards
DRONES_AS_OBSTACLES = {
    "reciprocal": False,
    "mask_formation_mates": True,
    "keep_off_heard": True,
    "keep_off_jointly": True,
    "track_movers": True,
    "keep_off_tracks": True,
    "heard_turn_side": True,
    "leave_alongside": True,
    "leader_gap": 3.0,
    "neighbours": 8,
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
