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
    catch_up: float = Field(
        60.0,
        ge=0,
        description="lines 14-17: a follower that lost its leader beyond half the link range (it fell behind; one "
        "lost nearer vanished beside it) leads itself to the destination at max_speed, not cruise_speed, for this "
        "long after it last saw it, so that it closes on its squad flying at cruise speed (a follower that never saw "
        "its leader, and a squad's head, fly at cruise_speed; 0: always), s",
    )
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
    reciprocal: bool = Field(
        True,
        description="a drone heard on the neighbour channel is no obstacle: its returns are masked and it is "
        "avoided by ORCA's reciprocal half-plane (radius width/2 + f_s, horizon reciprocal_horizon) in the "
        "keep-offs' linear program; off: its returns are obstacles, as the paper's",
    )
    reciprocal_horizon: float = Field(
        1.25,
        gt=0,
        description="reciprocal: ORCA's time horizon tau for the drones heard, s. At 3 s a follower among "
        "squad mates that wait for it is held below 2 m/s (queue-20, seeds 0-9: 6 followers jammed; 1,000-drone "
        "fleet, seeds 1-3: worst squad kept 0.13); at 1 s 2 of 400 ring swaps touch; at 1.25 s: 1, 0.70, none",
    )
    keep_right: float = Field(
        60.0, ge=0, le=90, description="reciprocal: a drone the drones it hears slow below half its command "
        "asks again with its command turned this far right (0: off), deg"
    )
    neighbours: int = Field(
        16,
        ge=0,
        le=MAX_NEIGHBOURS,
        description="reciprocal: how many of the nearest drones coaware asks to hear on the neighbour channel when "
        "the scenario's sensors.neighbour.max_neighbours is unset",
    )
    squeeze_keepout: float = Field(
        1.5,
        ge=0,
        description="reciprocal: a drone slower than min_speed whose every way forward the drones heard close "
        "gets their half-planes again with the combined radius cut to this (centre to centre), m",
    )
    # --- our extras: calm modes ------------------------------------------------------------
    aware_dwell: float = Field(
        15.0,
        ge=0,
        description="Algorithm 1: a drone stays in collision-aware formation this long after it last sensed a return, "
        "so that an obstacle flickering at the sensor's range does not switch its mode every step (entering is "
        "immediate; 0: the paper). 15 s is three sensor ranges at paper's 8 m/s: 0.098 switches per drone-second on "
        "paper's seeds 0-9, against 0.135 at 5 s, s",
    )
    # --- our extras: collision avoidance --------------------------------------------------
    avoid_toward_slot: bool = Field(
        True,
        description="Algorithm 4 steers a follower toward its slot at the formation's speed; off: avoidance is "
        "oblivious of the formation, as the paper says, and heads for the destination",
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
        description="a drone slower than min_speed keeps the side it passes an obstacle on, and while its command "
        "is more than 90 degrees off its heading keeps turning the way it started: a course that flips with the "
        "heading as the view turns otherwise turns the drone back and forth for good (docs/method.md)",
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
        "first, if that keeps it farther from them and clear of every return. Off, the 10,000-drone fleet's seeds 1 "
        "and 3 have 1 and 2 drone contacts by 330 s, in turns reciprocal asks for that a drone cannot fly at once",
    )
    track_keepout: float = Field(
        3.0,
        ge=0,
        description="heard_turn_guard: the least distance, centre to centre, that a turn's path may come to a "
        "heard drone, m",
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
    paper_gap_rule: bool = Field(
        False,
        description="Algorithm 4 line 6 as written: fly through a gap only when D_fs > R_c; off: when "
        "D_fs >= 2 f_s + d_u, the width a drone needs",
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
    "avoid_toward_slot": False,
    "stopping_limit": False,
    "turn_one_way": False,
    "turn_guard": False,
    "heard_turn_guard": False,
    "remember_side": False,
    "paper_gap_rule": True,
    "edge_margin_beams": 0.0,
    "merge_unseen_gaps": False,
    "aware_dwell": 0.0,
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
