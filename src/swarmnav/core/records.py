"""The records the simulation's kernels pass around (a controller's own records live beside it:
``controllers/coaware/records.py``, ``controllers/shared/``, ``controllers/forcefield.py``).

A record is a module-level ``typing.NamedTuple`` of numpy arrays and scalars: numba passes it
into ``@njit`` functions as it passes a plain tuple (fields by name, no cost inside compiled
code) and caches the functions that take it (``jitclass`` would never cache). The records are
split by lifetime, as Brax splits its ``System`` from its ``State``:

- **static** (built once per run): :class:`Grid`, :class:`Obstacles`, :class:`Fleet`,
  :class:`FaultTable`, and the parameters :class:`DroneParams`, :class:`SensorParams`,
  :class:`FormationParams`, :class:`Params`; :class:`System` holds them all, with the drones'
  own constants :class:`DroneConfig` (what a controller knows of itself);
- **dynamic** (changed in place by the kernels, step after step): :class:`SwarmState`,
  :class:`Sensed`, :class:`ContactMemory` and the metrics' accumulators; :class:`State` holds them;
- **the controller's**: its gains (a tuple of floats made from its pydantic parameters, see
  :class:`~swarmnav.controllers.base.CompiledController`), its per-drone memory
  (a record of its own, or an ``(N, W)`` array) and its output
  :class:`Commands`; :class:`Control` holds the three;
- **what a run leaves behind**: :class:`EventBuffer`, :class:`Recording`; :class:`Output`;
- **scratch** (made once per call of the compiled loop, so that a step allocates nothing):
  :class:`StepScratch`, :class:`SensorScratch`.

A controller sees :class:`Observations` only (one drone's view of it:
:class:`DroneObservation`).

Shapes use N drones, B beams, M obstacles, S polygon edges, F faults, E event slots, R recorded
snapshots, C grid cells; lengths are in metres, times in seconds, angles in radians. The
factories (``new_*``, ``from_*``) fix every dtype, so that a stray ``1`` where ``1.0`` is meant
cannot make numba compile a second specialisation.

numba's on-disk cache keys a compiled function on its own file only, so it would not notice a
changed layout here; :mod:`swarmnav.core.jitcache` keys it on a digest of the whole package instead.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

GRAVITY = 9.81  # m/s²

if TYPE_CHECKING:
    from swarmnav.scenarios.model import DroneSpec, Scenario

# --- how the per-drone loops run (jit.drone_split) ---------------------------------------


class Serial(NamedTuple):
    """The per-drone loops run on the calling thread."""

    chunks: int = 1


class Parallel(NamedTuple):
    """The per-drone loops run in ``chunks`` chunks of drones on numba's threads (the compiled
    loop is specialised on the class, so a small swarm never compiles the parallel kernels)."""

    chunks: int


# --- static: the world -------------------------------------------------------------------------


class Grid(NamedTuple):
    """A uniform grid in compressed rows: the items of cell ``c = iy * nx + ix`` are
    ``items[start[c]:start[c + 1]]``, in increasing order (which keeps every query
    deterministic). The obstacles' grid is filled once; the drones' grid every step."""

    x0: float  # m, the grid's lower-left corner
    y0: float  # m
    cell: float  # m, the side of a square cell
    nx: int  # cells along x
    ny: int  # cells along y
    start: np.ndarray  # (C + 1,) int64, C = nx * ny
    items: np.ndarray  # (K,) int64, item ids (an obstacle sits in every cell its bounding box covers)


class Obstacles(NamedTuple):
    """Every obstacle of a world, a circle or a closed polygon (rectangles are polygons), with
    the grid over their bounding boxes."""

    kind: np.ndarray  # (M,) int64, geometry.CIRCLE or geometry.POLYGON
    circle: np.ndarray  # (M, 3) float64, m: centre x, y and radius (zeros for a polygon)
    segments: np.ndarray  # (S, 4) float64, m: x1, y1, x2, y2 of every polygon edge
    seg_start: np.ndarray  # (M,) int64: obstacle k's edges are segments[seg_start[k]:seg_end[k]]
    seg_end: np.ndarray  # (M,) int64
    bound: np.ndarray  # (M, 3) float64, m: a circle (x, y, radius) enclosing the obstacle
    grid: Grid

    @property
    def count(self) -> int:
        return int(self.kind.shape[0])


class Fleet(NamedTuple):
    """What every drone is given before the start and keeps."""

    destination: np.ndarray  # (N, 2) float64, m: its squad's destination
    designated: np.ndarray  # (N,) int64: the drone it follows in its squad's shape, -1 for a squad's head
    squad: np.ndarray  # (N,) int64: its squad
    base_noise: np.ndarray  # (N,) float64, m: its range sensor's noise when no fault changes it
    places: np.ndarray  # (N, 2) float64, m: its place (forward, left) in its squad's shape (core/shapes.py)
    column: np.ndarray  # (N, 2) float64, m: its place in the column the shape folds into


class FaultTable(NamedTuple):
    """The scenario's faults, in the scenario's order."""

    start: np.ndarray  # (F,) int64, step the fault begins
    drone: np.ndarray  # (F,) int64, 0-based drone
    kind: np.ndarray  # (F,) int64, faults.FAULT_KINDS code
    end: np.ndarray  # (F,) int64, step it ends (exclusive); its start for a lasting fault
    value: np.ndarray  # (F,) float64: a sensor_noise fault's noise_std, m


# --- static: parameters ----------------------------------------------------------------------


class DroneParams(NamedTuple):
    """One drone type's limits and power model (docs/energy.md), as the dynamics take them."""

    width: float  # m, the body's diameter
    cruise_speed: float  # m/s
    max_speed: float  # m/s
    max_accel: float  # m/s²
    max_turn_rate: float  # rad/s
    P0: float  # W, blade profile power
    Pi: float  # W, induced power in hover
    U_tip: float  # m/s, rotor blade tip speed
    v0: float  # m/s, mean rotor induced velocity in hover
    d0: float  # fuselage drag ratio
    rho: float  # kg/m³, air density
    s: float  # rotor solidity
    A: float  # m², rotor disc area
    mass: float  # kg, for the work of acceleration
    hold_when_blind: bool  # DroneSpec.sensor_failsafe == "hold": hover while the range sensor is down
    multirotor: bool = False  # DroneSpec.dynamics == "multirotor"
    tilt_time_constant: float = 0.257  # s
    tilt_gain: float = 0.75
    max_tilt_accel: float = 4.57  # m/s², g tan(max_tilt)
    drag: float = 0.01  # 1/s
    velocity_gain: float = 2.0  # 1/s

    @classmethod
    def from_spec(cls, spec: DroneSpec) -> DroneParams:
        p, m = spec.power, spec.multirotor
        return cls(float(spec.width), float(spec.cruise_speed), float(spec.max_speed), float(spec.max_accel),
                   math.radians(spec.max_turn_rate), float(p.P0), float(p.Pi), float(p.U_tip), float(p.v0),
                   float(p.d0), float(p.rho), float(p.s), float(p.A), float(p.mass),
                   spec.sensor_failsafe == "hold", spec.dynamics == "multirotor", float(m.tilt_time_constant),
                   float(m.tilt_gain), GRAVITY * math.tan(math.radians(m.max_tilt)), float(m.drag),
                   float(m.velocity_gain))  # fmt: skip


class FormationParams(NamedTuple):
    """The formation the metrics and arrivals measure against."""

    spacing: float  # m
    tolerance: float  # m
    reattach: bool  # a drone whose leader is gone tracks the nearest active drone ahead instead
    jam_clearance: float  # m, R_c: a slow follower with no obstacle this near is jammed (metrics.jam)
    closes_up: bool  # a queue: a follower keeps `spacing` behind whichever drone it follows
    shape_band: float  # the kept band of the shape error (metrics/shape.py); nan: from the tolerance


class ReshapeParams(NamedTuple):
    """Algorithm 3's temporary formation (core/reshape.py), the same for every squad."""

    enabled: bool  # off for a queue, whose width is nil
    lookahead: float  # m: returns this far ahead bound the opening
    min_spacing: float  # m: a scaled shape whose nearest places come closer folds into the column instead
    hold: float  # s: no opening seen for this long, the designed shape comes back
    rate: float  # 1/s: how fast the scale and the fold move
    dt: float  # s, one step
    reach_left: float  # m: how far the shape's places reach to its leader's left
    reach_right: float  # m: and to its right
    nearest_pair: float  # m: the distance between the shape's nearest two places
    margin: float  # m, f_s + d_u/2: the room a drone needs to an obstacle
    body: float  # m, d_u/2: a return this near a drone heard is on that drone


class Params(NamedTuple):
    """Everything constant during a run that the engine's phases read."""

    dt: float  # s, one step
    record_every: int  # steps between trajectory snapshots
    arrival_radius: float  # m
    land_on_arrival: bool  # Scenario.on_arrival == "land": a squad whose drones have all arrived lands
    crash_on_obstacle: bool  # Scenario.collisions.obstacle == "crash": a drone that touches an obstacle stops there
    crash_on_drone: bool  # Scenario.collisions.drone == "crash": two drones that touch both stop there
    event_limit: int  # events in the buffer at which the compiled loop hands them to Python
    drone: DroneParams
    sensor: tuple  # the range sensor's SensorParams (sensors/range.py)
    formation: FormationParams
    reshape: ReshapeParams
    neighbour: tuple  # the neighbour channel's NeighbourParams (sensors/neighbours.py)
    safety_filter: bool  # the controller's commands pass through the barrier filter (controllers/cbf.py)
    barrier: tuple  # the filter's parameters: cbf's parameter tuple (CbfParamsTuple)
    wind: tuple  # the wind's WindParams (core/wind.py)
    # the metric families fold every step; a learning environment's worlds (swarmnav.envs) skip it,
    # their episodes scored by their rewards: 3.2 µs of a 5-drone world's 15.7 µs step (1,000 worlds of open)
    measure: bool = True


class DroneConfig(NamedTuple):
    """What every drone knows about itself and its mission, as controllers see it."""

    dt: float  # s
    spacing: float  # m
    tolerance: float  # m
    safe_distance: float  # m, f_s of the paper
    collision_radius: float  # m, R_c of the paper
    width: float  # m, d_u of the paper
    cruise_speed: float  # m/s
    max_speed: float  # m/s
    max_accel: float  # m/s²
    max_turn_rate: float  # rad/s
    sensor_range: float  # m
    fov: float  # rad
    neighbour_range: float  # m
    arrival_radius: float  # m

    @classmethod
    def from_scenario(cls, scn: Scenario) -> DroneConfig:
        d, f = scn.swarm.drone, scn.formation
        return cls(float(scn.dt), float(f.spacing), float(f.tolerance),
                   float(scn.safety.safe_distance), float(scn.safety.collision_radius), float(d.width),
                   float(d.cruise_speed), float(d.max_speed), max_accel_of(d), math.radians(d.max_turn_rate),
                   float(scn.sensors.obstacle.range), math.radians(scn.sensors.obstacle.fov),
                   float(scn.sensors.neighbour.range), float(scn.arrival_radius))  # fmt: skip


def max_accel_of(spec: DroneSpec) -> float:
    """The acceleration a drone can count on, m/s²: a kinematic drone's ``max_accel``; a
    multirotor's, what its tilt gives at most (``tilt_gain g tan(max_tilt)``), if less. Its
    controller brakes by it: with the Firefly's 25° at gain 0.75 that is 3.43 m/s², not 4."""
    if spec.dynamics != "multirotor":
        return float(spec.max_accel)
    m = spec.multirotor
    return float(min(spec.max_accel, m.tilt_gain * GRAVITY * math.tan(math.radians(m.max_tilt))))


class System(NamedTuple):
    """The static half of a run: the world and every constant."""

    obstacles: Obstacles
    fleet: Fleet
    faults: FaultTable
    params: Params
    config: DroneConfig


# --- dynamic ---------------------------------------------------------------------------------


class SwarmState(NamedTuple):
    """Every drone's dynamic state; row ``i`` is drone ``i + 1``."""

    position: np.ndarray  # (N, 2) float64, m
    velocity: np.ndarray  # (N, 2) float64, m/s
    heading: np.ndarray  # (N,) float64, rad, counter-clockwise from +x
    speed: np.ndarray  # (N,) float64, m/s, along the heading
    status: np.ndarray  # (N,) int64: codes.ACTIVE, LOST, STUCK or LANDED
    energy: np.ndarray  # (N,) float64, J, so far
    path_length: np.ndarray  # (N,) float64, m, so far
    arrived: np.ndarray  # (N,) bool
    arrival_step: np.ndarray  # (N,) int64, -1 until it arrives
    mode: np.ndarray  # (N,) int64: its controller's last mode (controllers.base.MODES), -1 before the first
    following: np.ndarray  # (N,) bool: it follows its leader (else it leads itself)
    followed: np.ndarray  # (N,) int64: the drone it tracks, -1 for none
    metric_leader: np.ndarray  # (N,) int64: the drone the metrics measure it against, -1 for none
    link_up: np.ndarray  # (N,) bool: its neighbour link works this step (comm_loss cuts it)
    sensor_up: np.ndarray  # (N,) bool: its range sensor works this step (sensor_dropout blanks it)
    noise_std: np.ndarray  # (N,) float64, m: its range noise this step
    tilt: np.ndarray  # (N, 2) float64, m/s²: a multirotor's horizontal acceleration from its tilt


class Sensed(NamedTuple):
    """What each drone's sensors returned this step: the controller's input besides GPS."""

    ranges: np.ndarray  # (N, B) float64, m: beam returns, inf for nothing
    leader_visible: np.ndarray  # (N,) bool: the followed drone is in neighbour range and the link is up
    leader_position: np.ndarray  # (N, 2) float64, m: the followed drone relative to the observer (0 if not visible)
    leader_velocity: np.ndarray  # (N, 2) float64, m/s: its velocity relative to the observer's
    leader_heading: np.ndarray  # (N,) float64, rad: its absolute heading
    neighbour_count: np.ndarray  # (N,) int64: neighbours heard this step, at most K
    neighbour_id: np.ndarray  # (N, K) int64: their 1-based ids, nearest first
    neighbour_position: np.ndarray  # (N, K, 2) float64, m: where they were (delay steps ago), relative to the observer
    neighbour_velocity: np.ndarray  # (N, K, 2) float64, m/s: their velocity then, relative to the observer's now
    edge_count: np.ndarray  # (N,) int64: polygon edges within range (the exact model; 0 with beams)
    # (N, E, 8) float64, m, relative to the observer, nearest first: x1, y1, x2, y2 of an edge (its polygon
    # counter-clockwise, so on its left), then the polygon's vertex before (x1, y1) and the one after (x2, y2)
    edges: np.ndarray
    disc_count: np.ndarray  # (N,) int64: circles within range (the exact model; 0 with beams)
    discs: np.ndarray  # (N, C, 3) float64, m: nearest first, each circle's centre and radius


class ContactMemory(NamedTuple):
    """Whom each drone touches, so that a contact counts once, when it begins; and this step's
    clearances."""

    obstacle_slots: np.ndarray  # (N, SLOTS) int64: obstacles it touches, -1 for a free slot
    drone_slots: np.ndarray  # (N, SLOTS) int64: drones with a larger id it touches
    clearance: np.ndarray  # (N,) float64, m: body edge to the nearest obstacle this step
    separation: np.ndarray  # (N,) float64, m: body edge to the nearest drone's body edge this step
    visited: np.ndarray  # (M,) int64: stamps of the one-thread nearest-obstacle search, -1 in a fresh one
    new_contacts: np.ndarray  # (N, 2 SLOTS) int64: obstacles, then drones, it began touching this step
    # an obstacle's clearance changes by no more than the drone moves (collisions.drone_contacts)
    searched_at: np.ndarray  # (N, 2) float64, m: where the drone was when its clearance was last searched
    searched: np.ndarray  # (N,) float64, m: that clearance (-inf: never searched)
    exact_below: np.ndarray  # (1,) float64, m: a clearance that may be below this is searched exactly
    # a separation changes by no more than the drone and the farthest-flown other drone move
    apart_at: np.ndarray  # (N, 2) float64, m: where the drone was when its separation was last searched
    apart: np.ndarray  # (N,) float64, m: that separation (-inf: never searched)
    drift_at: np.ndarray  # (N,) float64, m: ``drift`` then
    drift: np.ndarray  # (1,) float64, m: the longest step of any present drone, summed over the steps
    last_position: np.ndarray  # (N, 2) float64, m: every drone's position at the step before
    apart_below: np.ndarray  # (1,) float64, m: a separation that may be below this is searched exactly



class FormationState(NamedTuple):
    """Where each drone's slot is: offsets ``(forward, left)`` in m from the drone it follows, in
    that drone's heading frame; and its reshaping (core/reshape.py)."""

    place_offset: np.ndarray  # (N, 2) float64: its slot in the designed shape
    column_offset: np.ndarray  # (N, 2) float64: its slot in the column
    slot_offset: np.ndarray  # (N, 2) float64: the slot it flies this step, what its controller sees
    metric_offset: np.ndarray  # (N, 2) float64: its designed place from its metric leader, what the metrics expect
    fold: np.ndarray  # (N,) float64: 0 the shape, 1 the column
    scale: np.ndarray  # (N,) float64: the shape's scale
    want_fold: np.ndarray  # (N,) float64: what a squad's head wants of the fold
    want_scale: np.ndarray  # (N,) float64: and of the scale
    narrow_since: np.ndarray  # (N,) float64, s: a head last saw an opening then


class State(NamedTuple):
    """The dynamic half of a run."""

    swarm: SwarmState
    formation: FormationState
    sensed: Sensed
    contacts: ContactMemory
    metrics: tuple  # every metric family's accumulator, Accumulators (metrics/fold.py)
    drone_grid: Grid  # the drones, binned afresh twice a step (world.drone_grid)
    channel: tuple  # the messages in flight, NeighbourChannel (sensors/neighbours.py)
    wind: np.ndarray  # (4,) float64, m/s: this step's wind (x, y) and its gusts (u, v) (core/wind.py)


class Pose(NamedTuple):
    """Where one drone is and which way it faces, as the beam kernels take it."""

    x: float  # m
    y: float  # m
    cos: float  # cosine of the heading
    sin: float  # sine of the heading


class Scene(NamedTuple):
    """What a beam or a body can meet this step: the obstacles, and the drones that are present
    (a stuck drone is an obstacle too), binned in their grid. A view of other records, made in
    compiled code for the per-drone kernels."""

    obstacles: Obstacles
    drones: Grid  # the present drones, binned this step
    position: np.ndarray  # (N, 2) float64, m
    present: np.ndarray  # (N,) bool: not lost


# --- the controller's --------------------------------------------------------------------------


class Commands(NamedTuple):
    """All drones' commands, written by the controller."""

    velocity: np.ndarray  # (N, 2) float64, m/s: the desired velocity
    mode: np.ndarray  # (N,) int64: a code into controllers.base.MODES
    following: np.ndarray  # (N,) bool: it follows its leader (False: it leads itself)

    @classmethod
    def empty(cls, n: int) -> Commands:
        return cls(np.zeros((n, 2)), np.zeros(n, np.int64), np.zeros(n, np.bool_))


class Control(NamedTuple):
    """The controller's half: its gains, its per-drone memory and its commands."""

    params: tuple  # the controller's parameters as floats (CompiledController.ParamsTuple)
    memory: object  # its per-drone memory: a record of (N, ...) arrays, or an (N, W) float64 array
    commands: Commands


class Observations(NamedTuple):
    """All drones' observations at one step; row ``i`` belongs to drone ``i + 1`` and is all
    that drone's controller may use.

    ``position``, ``velocity`` and ``heading`` are the drones' own GPS readings; the ``leader_*``
    fields describe the drone each one follows, while it is within neighbour range and the link
    is up (``leader_visible``).
    """

    t: float  # s, simulated time
    position: np.ndarray  # (N, 2) float64, m
    velocity: np.ndarray  # (N, 2) float64, m/s
    heading: np.ndarray  # (N,) float64, rad, counter-clockwise from +x
    destination: np.ndarray  # (N, 2) float64, m: the drone's (squad's) destination
    leader_visible: np.ndarray  # (N,) bool
    leader_position: np.ndarray  # (N, 2) float64, m, relative to the observer
    leader_velocity: np.ndarray  # (N, 2) float64, m/s, relative to the observer's velocity
    leader_heading: np.ndarray  # (N,) float64, rad, absolute
    ranges: np.ndarray  # (N, B) float64, m: beam returns, inf for nothing
    beam_angles: np.ndarray  # (B,) float64, rad, relative to the heading, rightmost first
    active: np.ndarray  # (N,) bool: drones that need a command this step
    config: DroneConfig
    neighbour_count: np.ndarray  # (N,) int64: the neighbour channel (Sensed's fields of that name)
    neighbour_id: np.ndarray  # (N, K) int64
    neighbour_position: np.ndarray  # (N, K, 2) float64, m, relative to the observer
    neighbour_velocity: np.ndarray  # (N, K, 2) float64, m/s, relative to the observer's velocity
    slot_offset: np.ndarray  # (N, 2) float64, m: its slot (forward, left) from its leader, in the leader's frame
    edge_count: np.ndarray  # (N,) int64: the exact model's obstacles (Sensed's fields of these names)
    edges: np.ndarray  # (N, E, 8) float64, m, relative to the observer
    disc_count: np.ndarray  # (N,) int64
    discs: np.ndarray  # (N, C, 3) float64, m, centres relative to the observer

    def drone(self, i: int) -> DroneObservation:
        """Drone ``i``'s own observation (0-based row), as a per-drone controller sees it."""
        return DroneObservation(
            t=self.t,
            position=self.position[i].copy(),
            velocity=self.velocity[i].copy(),
            heading=float(self.heading[i]),
            destination=self.destination[i].copy(),
            leader_visible=bool(self.leader_visible[i]),
            leader_position=self.leader_position[i].copy(),
            leader_velocity=self.leader_velocity[i].copy(),
            leader_heading=float(self.leader_heading[i]),
            ranges=self.ranges[i].copy(),
            beam_angles=self.beam_angles,
            config=self.config,
            neighbour_id=self.neighbour_id[i, : self.neighbour_count[i]].copy(),
            neighbour_position=self.neighbour_position[i, : self.neighbour_count[i]].copy(),
            neighbour_velocity=self.neighbour_velocity[i, : self.neighbour_count[i]].copy(),
            slot_offset=self.slot_offset[i].copy(),
            edges=self.edges[i, : self.edge_count[i]].copy(),
            discs=self.discs[i, : self.disc_count[i]].copy(),
        )


class DroneObservation(NamedTuple):
    """One drone's observation (the fields of :class:`Observations`, for one row)."""

    t: float
    position: np.ndarray  # (2,)
    velocity: np.ndarray  # (2,)
    heading: float
    destination: np.ndarray  # (2,)
    leader_visible: bool
    leader_position: np.ndarray  # (2,)
    leader_velocity: np.ndarray  # (2,)
    leader_heading: float
    ranges: np.ndarray  # (B,)
    beam_angles: np.ndarray  # (B,)
    config: DroneConfig
    neighbour_id: np.ndarray  # (k,): the neighbours heard, nearest first
    neighbour_position: np.ndarray  # (k, 2), relative
    neighbour_velocity: np.ndarray  # (k, 2), relative
    slot_offset: np.ndarray  # (2,): its slot (forward, left) from its leader, in the leader's frame
    edges: np.ndarray  # (e, 8): the polygon edges within range, nearest first (exact model)
    discs: np.ndarray  # (c, 3): the circles within range, nearest first (exact model)


# --- what a run leaves behind ------------------------------------------------------------------


class EventBuffer(NamedTuple):
    """Events raised in compiled code, drained into Python whenever it is half full
    (:mod:`swarmnav.core.events` says what each kind's fields mean)."""

    step: np.ndarray  # (E,) int64
    kind: np.ndarray  # (E,) int64
    drone: np.ndarray  # (E,) int64, 0-based
    other: np.ndarray  # (E,) int64: the other party (an obstacle, a drone, a mode, a fault kind)
    value: np.ndarray  # (E,) float64
    count: np.ndarray  # (1,) int64: events raised since the last drain (beyond E: lost, and an error)


class Recording(NamedTuple):
    """Trajectory snapshots (:class:`~swarmnav.core.recording.Recorder` grows them when full)."""

    t: np.ndarray  # (R,) float64, s
    values: np.ndarray  # (R, 7, N) float64: x, y (m), vx, vy (m/s), heading (degrees), slot and shape errors
    mode: np.ndarray  # (R, N) int64
    leader: np.ndarray  # (R, N) int64: the drone followed, 1-based; its own id when leading itself
    present: np.ndarray  # (R, N) bool: not lost
    count: np.ndarray  # (1,) int64: snapshots taken (beyond R: the caller grows the buffers)
    beam_drones: np.ndarray  # (K,) int64: 0-based drones whose beam returns are recorded (scenario record_beams)
    beams: np.ndarray  # (R, K, B) float32, m: their beam returns at each snapshot, inf for nothing


class Output(NamedTuple):
    events: EventBuffer
    recording: Recording


# --- scratch ---------------------------------------------------------------------------------


class StepScratch(NamedTuple):
    """One step's scratch, made once per call of the compiled loop (stepping.new_step_scratch)."""

    present: np.ndarray  # (N,) bool: not lost and not landed (an obstacle to others if stuck)
    active: np.ndarray  # (N,) bool: flying
    cells: np.ndarray  # (N,) int64: binning scratch
    fill: np.ndarray  # (C,) int64: binning scratch, C the drones' grid's cells
    touching: np.ndarray  # (SLOTS,) int64: one drone's contacts being checked
    error: np.ndarray  # (N,) float64, m: each follower's distance error this step
    unarrived: np.ndarray  # (S,) int64: each squad's active drones not arrived yet (stepping.land_squads)


class Scratch(NamedTuple):
    """All the scratch of the compiled loop, made once per call of it (stepping.advance)."""

    decision: object  # the controller's (its new_scratch), or None
    sensor: tuple  # the range sensor's SensorScratch (sensors/range.py)
    step: StepScratch


def copy_memory(memory):
    """A copy of a controller's per-drone memory, whether an array or a record of arrays."""
    if isinstance(memory, tuple):
        return type(memory)(*(a.copy() for a in memory))
    return memory.copy()
