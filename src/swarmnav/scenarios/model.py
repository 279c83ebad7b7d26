"""The scenario schema (docs/scenario-format.md): pydantic models that reject unknown keys and non-finite numbers.

Only the shape and ranges of single fields are checked here; checks that relate fields to one
another (obstacles inside the arena, a destination inside an obstacle, ...) live in
:mod:`swarmnav.scenarios.checks`, which reports every problem with the field it concerns.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegativeFloat = Annotated[float, Field(ge=0)]
Point = tuple[float, float]
Region = tuple[Point, Point]


class Strict(BaseModel):
    """Base of every scenario model: unknown keys and NaN/inf are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_assignment=True)


class Arena(Strict):
    width: PositiveFloat = 700.0
    height: PositiveFloat = 500.0


class PowerModel(Strict):
    """Rotary-wing propulsion power (Zeng, Xu and Zhang 2019), docs/energy.md, plus the drone's mass
    for the work of acceleration."""

    P0: NonNegativeFloat = 79.86
    Pi: NonNegativeFloat = 88.63
    U_tip: PositiveFloat = 120.0
    v0: PositiveFloat = 4.03
    d0: NonNegativeFloat = 0.6
    rho: NonNegativeFloat = 1.225
    s: NonNegativeFloat = 0.05
    A: NonNegativeFloat = 0.503
    mass: NonNegativeFloat = 2.0


class Multirotor(Strict):
    """The translational multirotor (core/drones.py, docs/method.md): the commanded velocity is
    tracked through a tilt whose response is first order. Defaults: the AscTec Firefly (1.56 kg)
    of Kamel et al.'s nonlinear MPC (mav_control_rw, ``nonlinear_mpc_firefly.yaml``)."""

    tilt_time_constant: PositiveFloat = 0.257  # s, the attitude loop's
    tilt_gain: PositiveFloat = 0.75  # the attitude loop's static gain
    max_tilt: Annotated[float, Field(gt=0, lt=90)] = 25.0  # degrees
    drag: NonNegativeFloat = 0.01  # 1/s, linear drag on the airspeed
    velocity_gain: PositiveFloat = 2.0  # 1/s, the velocity loop's: commanded tilt acceleration per m/s of error


class DroneSpec(Strict):
    width: PositiveFloat = 0.5
    cruise_speed: PositiveFloat = 8.0
    max_speed: PositiveFloat = 14.0
    max_accel: PositiveFloat = 4.0
    max_turn_rate: PositiveFloat = 90.0
    # What the drone's own autopilot does while its range sensor is down (a sensor_dropout
    # fault): "hold" hovers in place until the sensor is back, whatever the controller asks
    # (a blind drone cannot avoid anything; real autopilots fall back to position hold), mode
    # "hold"; "none" flies the controller's command blind.
    sensor_failsafe: Literal["hold", "none"] = "hold"
    power: PowerModel = PowerModel()
    # "kinematic": the unicycle whose speed and turns are limited (the paper's experiment); a
    # wind carries it. "multirotor": the velocity tracked through a first-order tilt, with drag
    dynamics: Literal["kinematic", "multirotor"] = "kinematic"
    multirotor: Multirotor = Multirotor()


class Spawn(Strict):
    """Random spawn in ``region``; without a region, a strip along the arena's west side
    (x from 2 % to 25 % of the width, y from 5 % to 95 % of the height), so that a scenario
    resized from the command line keeps a sensible spawn."""

    region: Region | None = None
    min_separation: PositiveFloat = 8.0
    assignment: Literal["places", "drawn"] = Field(
        "places",
        description="places: each squad's drones take its shape's places by the link error, how far each follower "
        "starts from where it should stand from its leader, the shape facing the squad's destination (queue-20, "
        "seeds 0-9: formed in 10 runs, not 3); drawn: the ids in the order the spawn was drawn.",
    )


class Swarm(Strict):
    count: Annotated[int, Field(ge=1)] = 5
    squad_size: Annotated[int, Field(ge=1)] | None = None
    spawn: Spawn = Spawn()
    positions: list[Point] | None = None
    drone: DroneSpec = DroneSpec()


# Who follows whom when the scenario does not say (docs/method.md, Shapes). A queue is a chain. A
# line, a wedge and an echelon run out from the leader in arms, and each drone following the next
# one in on its arm (tree) kept them best; the closed shapes follow their leader, since a tree's
# links run round them and their errors add up (coaware, seeds 0-9, kept fraction min / median:
# wedge-forest tree 0.81 / 0.91, leader 0.57 / 0.88; line-gap 1.00 / 1.00 and 0.79 / 0.89;
# ring-corridor leader 0.97 / 1.00, tree 0.27 / 1.00)
DEFAULT_TOPOLOGY = {"queue": "chain", "line": "tree", "wedge": "tree", "echelon": "tree", "diamond": "leader",
                    "grid": "leader", "ring": "leader", "hexagon": "leader", "offsets": "leader"}  # fmt: skip


class Reshape(Strict):
    """Algorithm 3's temporary formation (core/reshape.py): a shape wider than the opening ahead of
    its leader scales down, or folds into a column, and comes back once past."""

    enabled: bool = True
    lookahead: PositiveFloat | None = None  # m; None: the range sensor's range
    min_spacing: PositiveFloat = 6.0  # m: a scaled shape whose nearest two places come closer folds instead
    hold: PositiveFloat | None = None  # s; None: the time the column takes to pass at cruise speed
    rate: PositiveFloat = 0.5  # per second: how fast the scale and the fold move


class Formation(Strict):
    """The shape each squad flies (core/shapes.py) and who follows whom. ``reattach``: when a
    drone's leader is lost or stuck, track the nearest active drone ahead instead (default off:
    the paper's fail-safe, lead yourself)."""

    shape: Literal["queue", "line", "wedge", "echelon", "diamond", "grid", "ring", "hexagon", "offsets"] = "queue"
    spacing: PositiveFloat = 12.0
    tolerance: PositiveFloat = 1.5
    reattach: bool = False
    topology: Literal["chain", "leader", "tree"] | None = None  # None: DEFAULT_TOPOLOGY of the shape
    angle: Annotated[float, Field(gt=0, lt=180)] | None = None  # deg: a wedge's opening, an echelon's slant
    side: Literal["left", "right"] = "left"  # an echelon's
    rows: Annotated[int, Field(ge=1)] | None = None  # a grid's
    columns: Annotated[int, Field(ge=1)] | None = None  # a grid's
    offsets: list[Point] | None = None  # shape offsets: [forward, left] per drone, m, the first the leader's
    shape_tolerance: PositiveFloat | None = None  # the kept band of the shape error; None: from tolerance
    reshape: Reshape = Reshape()

    @model_validator(mode="after")
    def _shape_fields(self) -> Formation:
        if (self.shape == "offsets") != (self.offsets is not None):
            raise ValueError("offsets: give them exactly when the shape is offsets")
        if self.shape not in ("wedge", "echelon") and self.angle is not None:
            raise ValueError(f"angle: only a wedge or an echelon has one, not a {self.shape}")
        if self.shape != "grid" and (self.rows is not None or self.columns is not None):
            raise ValueError(f"rows, columns: only a grid has them, not a {self.shape}")
        return self

    @property
    def topology_used(self) -> str:
        return self.topology or DEFAULT_TOPOLOGY[self.shape]


class ObstacleSensor(Strict):
    """The obstacle sensor (docs/scenario-format.md): ``beams`` range beams over ``fov`` (the
    default), or, with ``model: exact``, the obstacles within ``range`` as they are
    (sensors/exact.py), the ``max_edges`` nearest polygon edges and ``max_discs`` nearest circles."""

    model: Literal["beams", "exact"] = "beams"
    range: PositiveFloat = 40.0
    fov: Annotated[float, Field(gt=0, le=360)] = 180.0
    beams: Annotated[int, Field(ge=1, le=1024)] = 31
    noise_std: NonNegativeFloat = 0.0
    dropout: Annotated[float, Field(ge=0, le=1)] = 0.0
    max_edges: Annotated[int, Field(ge=1, le=1024)] = 32
    max_discs: Annotated[int, Field(ge=1, le=1024)] = 16

    @model_validator(mode="after")
    def _settings_of_its_model(self) -> ObstacleSensor:
        # a setting the chosen model has no use for is an error, never dropped silently (its
        # default is no setting: paper.yaml spells out the beams' defaults)
        unused = ("fov", "beams", "noise_std", "dropout") if self.model == "exact" else ("max_edges", "max_discs")
        for name in unused:
            if getattr(self, name) != type(self).model_fields[name].default:
                raise ValueError(f"{name}: the {self.model} model has no {name} (model: {self.model})")
        return self


# the most drones the neighbour channel tells a drone of (controllers size their scratch by it)
MAX_NEIGHBOURS = 64


class NeighbourSensor(Strict):
    """The neighbour channel: positions and velocities of nearby drones, by radio (docs/method.md).
    ``max_neighbours`` unset: what the controller asks for (orca: its own ``max_neighbours``; the
    others none)."""

    range: PositiveFloat = 150.0
    max_neighbours: Annotated[int, Field(ge=0, le=MAX_NEIGHBOURS)] | None = None
    delay: Annotated[int, Field(ge=0, le=1000)] = 0
    loss: Annotated[float, Field(ge=0, le=1)] = 0.0


class Sensors(Strict):
    obstacle: ObstacleSensor = ObstacleSensor()
    neighbour: NeighbourSensor = NeighbourSensor()


class Safety(Strict):
    safe_distance: PositiveFloat = 2.0
    collision_radius: PositiveFloat = 12.0


class Collisions(Strict):
    """What a contact does (docs/scenario-format.md): ``crash``, the drone stops where it hit and
    never arrives (both drones, for a drone-drone contact), or ``pass``, it flies on and the
    contact is only counted."""

    obstacle: Literal["crash", "pass"] = "crash"
    drone: Literal["crash", "pass"] = "crash"


class Gusts(Strict):
    """Dryden turbulence (core/wind.py): ``intensity`` σ (m/s, 0: none) and ``length_scale`` L (m).
    At 10 m above ground MIL-F-8785C gives L = 62 m and σ = 1.5, 2.9 and 5.8 m/s for light,
    moderate and severe turbulence."""

    intensity: NonNegativeFloat = 0.0
    length_scale: PositiveFloat = 62.0


class Wind(Strict):
    """A steady ``velocity`` [x, y] (m/s) and its ``gusts``, the same over the whole arena."""

    velocity: Point = (0.0, 0.0)
    gusts: Gusts = Gusts()


class Circle(Strict):
    center: Point
    radius: PositiveFloat


class Rectangle(Strict):
    center: Point
    size: tuple[PositiveFloat, PositiveFloat]
    angle: float = 0.0


class Obstacle(Strict):
    """Exactly one of ``circle``, ``rectangle`` or ``polygon`` (vertices in order; concave
    allowed, not self-intersecting)."""

    circle: Circle | None = None
    rectangle: Rectangle | None = None
    polygon: Annotated[list[Point], Field(min_length=3)] | None = None

    @model_validator(mode="after")
    def _exactly_one_shape(self) -> Obstacle:
        given = [k for k in ("circle", "rectangle", "polygon") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "an obstacle needs exactly one of circle, rectangle, polygon; got "
                + (", ".join(given) if given else "none")
            )
        return self


class ObstacleField(Strict):
    """Extra random circles, seeded (by ``seed`` or else the run's seed), kept ``clearance``
    away from every spawn position and destination."""

    count: Annotated[int, Field(ge=0)] = 0
    radius: tuple[PositiveFloat, PositiveFloat] = (2.0, 8.0)
    clearance: NonNegativeFloat = 30.0
    region: Region | None = None
    seed: int | None = Field(None, ge=0)
    # each circle drawn as the regular polygon of this many sides around it (None: circles), as
    # RVO2 keeps circles, so that a comparison with it flies the same obstacles
    sides: Annotated[int, Field(ge=3, le=256)] | None = None

    @model_validator(mode="after")
    def _ordered_radius(self) -> ObstacleField:
        if self.radius[0] > self.radius[1]:
            raise ValueError(f"radius: min must be <= max, got {list(self.radius)}")
        return self


class Destinations(Strict):
    """One destination per squad: given as ``points`` (one per squad, in squad order), or drawn
    at random in ``region`` (default: a strip along the arena's east side, x from 75 % to 98 % of
    the width, y from 5 % to 95 %)."""

    region: Region | None = None
    points: list[Point] | None = None

    @model_validator(mode="after")
    def _points_or_region(self) -> Destinations:
        if self.points is not None and self.region is not None:
            raise ValueError("give points or region, not both")
        return self


class ControllerSpec(Strict):
    """The controller, its parameters, and an optional safety filter over its commands:
    ``safety_filter: cbf`` passes every command through the barrier certificates of the ``cbf``
    controller (docs/method.md), with ``safety_params`` (``cbf``'s parameters) if given."""

    name: str = "coaware"
    params: dict[str, object] = Field(default_factory=dict)
    safety_filter: Literal["cbf"] | None = None
    safety_params: dict[str, object] = Field(default_factory=dict)


FaultKind = Literal["lost", "sensor_dropout", "sensor_noise", "comm_loss", "stuck"]
TIMED_FAULTS = ("sensor_dropout", "sensor_noise", "comm_loss")


class Fault(Strict):
    time: NonNegativeFloat
    drone: Annotated[int, Field(ge=1)]
    kind: FaultKind
    duration: PositiveFloat | None = None
    noise_std: NonNegativeFloat | None = None

    @model_validator(mode="after")
    def _duration_when_timed(self) -> Fault:
        if self.kind in TIMED_FAULTS and self.duration is None:
            raise ValueError(f"duration: required for a {self.kind} fault")
        if self.kind not in TIMED_FAULTS and self.duration is not None:
            raise ValueError(f"duration: a {self.kind} fault has no duration")
        if self.kind == "sensor_noise" and self.noise_std is None:
            raise ValueError("noise_std: required for a sensor_noise fault")
        return self


class Scenario(Strict):
    name: Annotated[str, Field(min_length=1)]
    seed: int = Field(0, ge=0)
    arena: Arena = Arena()
    dt: PositiveFloat = 0.05
    duration: PositiveFloat = 600.0
    destination: Point | None = None
    destinations: Destinations | None = None
    arrival_radius: PositiveFloat = 15.0
    # what a squad does once every drone of it has arrived: "hover" stays in the air at its
    # destination (an obstacle to the drones still on their way, as the paper's swarm would);
    # "land" leaves the airspace: its drones are no longer sensed, heard or touched, mode "landed"
    on_arrival: Literal["hover", "land"] = "hover"
    swarm: Swarm = Swarm()
    formation: Formation = Formation()
    sensors: Sensors = Sensors()
    safety: Safety = Safety()
    collisions: Collisions = Collisions()
    wind: Wind = Wind()
    obstacles: list[Obstacle] = Field(default_factory=list)
    obstacle_field: ObstacleField | None = None
    controller: ControllerSpec = ControllerSpec()
    faults: list[Fault] = Field(default_factory=list)
    record_every: Annotated[int, Field(ge=1)] = 1
    # 1-based ids of the drones whose beam returns are recorded at every snapshot (beams.parquet)
    record_beams: list[Annotated[int, Field(ge=1)]] = Field(default_factory=list)
    description: str = ""

    @model_validator(mode="after")
    def _one_destination_key(self) -> Scenario:
        if (self.destination is None) == (self.destinations is None):
            raise ValueError("give exactly one of destination or destinations")
        return self

    @model_validator(mode="after")
    def _beams_for_what_reads_them(self) -> Scenario:
        if self.sensors.obstacle.model != "exact":
            return self
        if self.record_beams:
            raise ValueError("record_beams: the exact obstacle model casts no beams (sensors.obstacle.model: exact)")
        for k, fault in enumerate(self.faults):
            if fault.kind == "sensor_noise":
                raise ValueError(f"faults: fault {k + 1} is sensor_noise, and the exact obstacle model has no noise "
                                 "(sensors.obstacle.model: exact)")  # fmt: skip
        return self

    @property
    def steps(self) -> int:
        """Upper bound on the number of steps (the run stops early once all have arrived)."""
        return int(round(self.duration / self.dt))

    @property
    def squad_size(self) -> int:
        return self.swarm.squad_size or self.swarm.count

    @property
    def squad_count(self) -> int:
        return -(-self.swarm.count // self.squad_size)

    def spawn_region(self) -> Region:
        """The spawn region, defaulting to the west strip described in :class:`Spawn`."""
        if self.swarm.spawn.region is not None:
            return self.swarm.spawn.region
        w, h = self.arena.width, self.arena.height
        return ((0.02 * w, 0.05 * h), (0.25 * w, 0.95 * h))

    def destination_region(self) -> Region | None:
        """Where per-squad destinations are drawn, or None with a single ``destination`` or given
        ``destinations.points``."""
        if self.destinations is None or self.destinations.points is not None:
            return None
        if self.destinations.region is not None:
            return self.destinations.region
        w, h = self.arena.width, self.arena.height
        return ((0.75 * w, 0.05 * h), (0.98 * w, 0.95 * h))
