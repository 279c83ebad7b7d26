"""Sensors: what one drone can know, computed for all drones at once by compiled kernels.

- Range sensor: ``beams`` rays fanned evenly over ``fov`` around the heading (beam 0 is the
  rightmost, angles grow counter-clockwise), each returning the distance to the first obstacle
  or other drone (a disc of diameter ``width``) up to ``range``, or ``inf`` for nothing. Gaussian
  noise of ``noise_std`` is added to each return, and each beam drops out (returns nothing) with
  probability ``dropout``. A ``sensor_dropout`` fault blanks every beam.
- Neighbour sensing: the position, velocity and heading of the drone being followed, relative
  to the observer, while it is within neighbour range and the link is up (``comm_loss`` cuts it).
- GPS: own position and velocity, and the destination.

Noise comes from a counter-based hash of (seed, step, drone, beam), not from a generator with
state, so results do not depend on thread scheduling or on whether numba compiled the code.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numba.extending import overload

from swarmnav.core.geometry import (
    POLYGON,
    beam_directions,
    cell_span,
    inside_polygon,
    norm,
    point_segment_distance,
    ray_circle,
    ray_segment,
)
from swarmnav.core.jit import borrowing, borrowing_inline, compiled_only, inlined_copy
from swarmnav.core.records import Obstacles, Parallel, Pose, Scene, Sensed
from swarmnav.sensors.exact import sense_exact


class SensorParams(NamedTuple):
    """The range sensor and the neighbour link, the same on every drone."""

    beam_angles: np.ndarray  # (B,) float64, rad: beam directions relative to the heading, rightmost first
    range: float  # m
    dropout: float  # probability that a beam returns nothing
    neighbour_range: float  # m: the followed drone is known within this distance
    body_radius: float  # m: half a drone's width, what a beam hits of another drone
    seed: int  # the run's seed, which keys the noise and dropout (sensors.hash_uniform)
    exact: bool  # the exact obstacle model (sensors.exact) instead of the beams, which are then none
    max_edges: int  # the exact model's room for polygon edges a drone (0 with beams)
    max_discs: int  # and for circles


class SensorScratch(NamedTuple):
    """What casting one drone's beams works in (one per thread)."""

    directions: np.ndarray  # (2, B) float64: cos and sin of every beam angle
    ux: np.ndarray  # (B,) float64: the beams' directions in the world frame
    uy: np.ndarray  # (B,) float64
    seen: np.ndarray  # (M,) int64: stamps of obstacles already cast against

_MASK32 = 0xFFFFFFFF


@njit(cache=True)
def _mix32(x):
    # lowbias32-style integer hash on the low 32 bits; every product stays below 2**63 so that
    # Python ints and numba int64 agree bit for bit.
    x &= _MASK32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & _MASK32
    x ^= x >> 15
    x = (x * 0x5BD1E995) & _MASK32
    x ^= x >> 16
    return x


@njit(cache=True)
def hash_uniform(seed, step, drone, index):
    """A uniform number in (0, 1) fixed by its four integer keys."""
    h = _mix32(seed ^ 0x9E3779B9)
    h = _mix32(h ^ step)
    h = _mix32(h ^ (drone * 0x3C6EF372 & _MASK32))
    h = _mix32(h ^ index)
    return (h + 0.5) / 4294967296.0


@njit(cache=True)
def hash_normal(seed, step, drone, index):
    """A standard normal number (Box-Muller on two keyed uniforms)."""
    u1 = hash_uniform(seed, step, drone, 2 * index)
    u2 = hash_uniform(seed, step, drone, 2 * index + 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def beam_angles(beams: int, fov_deg: float) -> np.ndarray:
    """Beam directions relative to the heading, in radians, rightmost first."""
    if beams == 1:
        return np.zeros(1)
    half = math.radians(fov_deg) / 2.0
    if fov_deg >= 360.0:
        return np.linspace(-math.pi, math.pi, beams, endpoint=False)
    return np.linspace(-half, half, beams)


@borrowing
def beams_toward(dx, dy, radius, heading, beam_angles):
    """Index bounds (lo, hi; take them modulo the beam count) of the evenly spaced beams that
    can meet a circle of ``radius`` at (dx, dy) from the drone: a few beams instead of all.

    The window's half-width errs only on the wide side (:func:`fast_atan2` is within 1e-3 rad,
    and ``asin x <= x pi/2``), and 1e-3 rad more is added, so it holds every beam that can meet
    the circle; the ray tests then decide which do. An exact window cost an atan2, an asin and an
    fmod per obstacle and drone, a fifth of a dense fleet's run time. Only the beams whose
    angles fall inside it are taken: a drone-sized circle ten metres away spans a twentieth of a
    radian, less than a beam's spacing, so most windows hold one beam or none (it was widened by
    a whole beam on each side: three or four ray tests per neighbour instead of one).
    An empty window comes back as ``hi < lo``.
    """
    return beam_window(dx, dy, radius, math.cos(heading), math.sin(heading), beam_angles)


@borrowing
def beam_window(dx, dy, radius, ch, sh, beam_angles):
    """:func:`beams_toward` with the heading as its cosine and sine, which :func:`cast_beams`
    has at hand: the circle's bearing is then taken in the drone's own frame and needs no
    wrapping."""
    nb = beam_angles.shape[0]
    # in the world frame, as the ray tests see it: a drone on or in the circle meets it with every beam
    d = math.sqrt(dx * dx + dy * dy)
    if nb == 1 or d <= radius:
        return 0, nb - 1
    fx = dx * ch + dy * sh
    fy = dy * ch - dx * sh
    step = (beam_angles[nb - 1] - beam_angles[0]) / (nb - 1)
    # beams spread evenly round the whole circle, beam nb being beam 0 again (a fan with its ends
    # included, as wide as nb beams or wider, is not: nb beams on from beam 0 lie past it)
    span = beam_angles[nb - 1] + step - beam_angles[0]
    full_circle = abs(span - 2.0 * math.pi) <= 1e-9
    half = 0.5 * math.pi * radius / d + 1e-3
    centre = fast_atan2(fy, fx)  # within [-pi, pi]
    lo = int(math.ceil((centre - half - beam_angles[0]) / step))
    hi = int(math.floor((centre + half - beam_angles[0]) / step))
    if full_circle:
        if hi - lo >= nb - 1:
            return 0, nb - 1
        return lo % nb, lo % nb + (hi - lo)
    # a field of view wider than 180 degrees can meet the window on both sides of the back
    # seam (+-180 degrees): the hull of the window and its copies a turn either way (a turn
    # is rounded to whole beams, so the copies get one beam more on each side)
    if span < 2.0 * math.pi and 0 < lo and hi < nb - 1:
        return lo, hi  # a copy a turn away lies wholly outside the fan (a turn is then at least nb beams)
    first, last = nb, -1
    turn = int(round(2.0 * math.pi / step))
    for shift in (-turn, 0, turn):
        extra = 0 if shift == 0 else 1
        a = max(0, lo + shift - extra)
        b = min(nb - 1, hi + shift + extra)
        if a <= b:
            first = min(first, a)
            last = max(last, b)
    return first, last


@borrowing
def fast_atan2(y, x):
    """atan2 within 1e-3 rad (measured: 2e-4; a polynomial on the octant), for windows, not results."""
    ax = abs(x)
    ay = abs(y)
    big = max(ax, ay)
    if big == 0.0:
        return 0.0
    a = min(ax, ay) / big
    s = a * a
    r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a
    if ay > ax:
        r = 0.5 * math.pi - r
    if x < 0.0:
        r = math.pi - r
    return -r if y < 0.0 else r


@borrowing
def cast_beams(i, stamp, heading, scene, sensor, scratch, out):
    """Noise-free beam returns of drone ``i`` (facing ``heading``) into ``out`` (inf where nothing
    is hit): the obstacles and the other present drones of ``scene``
    (:class:`~swarmnav.core.records.Scene`), with the beams of ``sensor``.

    ``scratch`` (:class:`~swarmnav.sensors.range.SensorScratch`) holds the cos and sin of every beam
    angle; its ``seen[k] == stamp`` marks an obstacle already cast against (it may sit in several
    cells), so ``seen`` must not hold ``stamp`` for any obstacle when the call starts (fresh: -1;
    :func:`sense_one` stamps with ``step * drones + i``).
    """
    pos, obstacles, D = scene.position, scene.obstacles, scene.drones
    beam_angles, sensor_range, body_radius = sensor.beam_angles, sensor.range, sensor.body_radius
    directions, ux, uy, seen = scratch
    px = pos[i, 0]
    py = pos[i, 1]
    nb = beam_angles.shape[0]
    # beam b's direction is the heading turned by beam_angles[b]: a rotation of the beam's
    # (cos, sin), computed once, instead of two trigonometric calls per beam and drone
    ch = math.cos(heading)
    sh = math.sin(heading)
    for b in range(nb):
        out[b] = np.inf
        ux[b] = ch * directions[0, b] - sh * directions[1, b]
        uy[b] = sh * directions[0, b] + ch * directions[1, b]
    pose = Pose(px, py, ch, sh)
    # A fan of beams no wider than 180 degrees lies in the half-plane ahead of its middle
    # direction (mx, my): a circle wholly behind that line meets no beam and is skipped without
    # working out which beams point at it (half of a dense fleet's neighbours).
    half_plane = beam_angles[nb - 1] - beam_angles[0] <= math.pi
    offset = 0.5 * (beam_angles[0] + beam_angles[nb - 1])
    mx, my = ch, sh  # a fan centred on the heading: the same numbers as cos and sin of heading + 0
    if offset != 0.0:
        mx = math.cos(heading + offset)
        my = math.sin(heading + offset)
    bound, grid = obstacles.bound, obstacles.grid
    ix0, ix1, iy0, iy1 = cell_span(px, py, sensor_range, grid)
    if obstacles.kind.shape[0] == 0:
        iy1 = iy0 - 1  # no obstacles: the grid only holds drones
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            c = iy * grid.nx + ix
            for q in range(grid.start[c], grid.start[c + 1]):
                k = grid.items[q]
                if seen[k] == stamp:
                    continue
                seen[k] = stamp
                if half_plane and (bound[k, 0] - px) * mx + (bound[k, 1] - py) * my < -bound[k, 2] - 1e-6:
                    continue
                _cast_at_obstacle(k, pose, obstacles, sensor, scratch, out)
    reach = body_radius
    present = scene.present
    ix0, ix1, iy0, iy1 = cell_span(px, py, sensor_range + body_radius, D)
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            c = iy * D.nx + ix
            for q in range(D.start[c], D.start[c + 1]):
                j = D.items[q]
                if j == i or not present[j]:
                    continue
                ddx = pos[j, 0] - px
                ddy = pos[j, 1] - py
                d2 = ddx * ddx + ddy * ddy
                if d2 > (sensor_range + body_radius) * (sensor_range + body_radius):
                    continue
                if half_plane and ddx * mx + ddy * my < -reach - 1e-6:
                    continue
                lo, hi = beam_window(ddx, ddy, reach, ch, sh, beam_angles)
                for bb in range(lo, hi + 1):
                    b = bb % nb
                    t = ray_circle(px, py, ux[b], uy[b], pos[j, 0], pos[j, 1], body_radius)
                    if t < out[b]:
                        out[b] = t
    for b in range(nb):
        if out[b] > sensor_range:
            out[b] = np.inf


@compiled_only
def _cast_at_obstacle(k, pose, obstacles, sensor, scratch, out):
    """Lower the returns ``out`` of the drone at ``pose`` to where its beams (directions in
    ``scratch.ux``, ``scratch.uy``) meet obstacle ``k``."""
    kind, circle, segments = obstacles.kind, obstacles.circle, obstacles.segments
    beam_angles, sensor_range = sensor.beam_angles, sensor.range
    ux, uy = scratch.ux, scratch.uy
    px, py, ch, sh = pose
    nb = beam_angles.shape[0]
    ddx = obstacles.bound[k, 0] - px
    ddy = obstacles.bound[k, 1] - py
    reach = obstacles.bound[k, 2]
    if math.sqrt(ddx * ddx + ddy * ddy) - reach > sensor_range:
        return
    # a drone outside the enclosing circle is outside the polygon: skip the test
    if (
        kind[k] == POLYGON
        and ddx * ddx + ddy * ddy <= reach * reach
        and inside_polygon(px, py, segments, obstacles.seg_start[k], obstacles.seg_end[k])
    ):
        for b in range(nb):
            out[b] = 0.0
        return
    if kind[k] != POLYGON:
        # only the beams that can meet the circle
        lo, hi = beam_window(ddx, ddy, reach, ch, sh, beam_angles)
        for bb in range(lo, hi + 1):
            b = bb % nb
            t = ray_circle(px, py, ux[b], uy[b], circle[k, 0], circle[k, 1], circle[k, 2])
            if t < out[b]:
                out[b] = t
        return
    for s in range(obstacles.seg_start[k], obstacles.seg_end[k]):
        x1 = segments[s, 0]
        y1 = segments[s, 1]
        x2 = segments[s, 2]
        y2 = segments[s, 3]
        # an edge farther than the range can only give returns the sensor drops: skip it
        # (a large polygon has most of its edges out of range)
        if point_segment_distance(px, py, x1, y1, x2, y2) > sensor_range:
            continue
        # the beams that can meet the edge's own enclosing circle
        seg_lo, seg_hi = beam_window(
            0.5 * (x1 + x2) - px, 0.5 * (y1 + y2) - py, 0.5 * norm(x2 - x1, y2 - y1), ch, sh, beam_angles
        )
        for bb in range(seg_lo, seg_hi + 1):
            b = bb % nb
            t = ray_segment(px, py, ux[b], uy[b], x1, y1, x2, y2)
            if t < out[b]:
                out[b] = t


def sense_all(split, scratch, step, scene, swarm, active, sensor, sensed):
    """Fill every active drone's observations ``sensed`` (:class:`~swarmnav.core.records.Sensed`): beam
    returns and the followed drone's state.

    Args:
        split: :class:`~swarmnav.core.records.Serial` or :class:`~swarmnav.core.records.Parallel`
            (from :func:`~swarmnav.core.jit.drone_split`); the results do not depend on it.
        scratch: from :func:`new_sensor_scratch`, for the serial split (each thread of the
            parallel one makes its own).
        step: the step, which keys the noise.
        scene: what the beams can meet (:class:`~swarmnav.core.records.Scene`).
        swarm: the :class:`~swarmnav.core.records.SwarmState`; ``active`` the drones flying.
        sensor: the :class:`~swarmnav.sensors.range.SensorParams`.
    """
    if isinstance(split, Parallel):
        _sense_parallel(split.chunks, step, scene, swarm, active, sensor, sensed)
    else:
        _sense_chunk(scratch, 0, swarm.position.shape[0], step, scene, swarm, active, sensor, sensed)


@overload(sense_all, inline="always")
def _sense_all_compiled(split, scratch, step, scene, swarm, active, sensor, sensed):
    if split.instance_class is Parallel:

        def impl(split, scratch, step, scene, swarm, active, sensor, sensed):
            _sense_parallel(split.chunks, step, scene, swarm, active, sensor, sensed)

    else:

        def impl(split, scratch, step, scene, swarm, active, sensor, sensed):
            n = swarm.position.shape[0]
            _sense_chunk(scratch, 0 * n, n, step, scene, swarm, active, sensor, sensed)

    return impl


@njit(cache=True)
def new_sensor_scratch(beam_angles, obstacles):
    """:func:`cast_beams`' scratch (:class:`~swarmnav.sensors.range.SensorScratch`) for ``obstacles`` obstacles."""
    beams = beam_angles.shape[0]
    return SensorScratch(beam_directions(beam_angles), np.empty(beams), np.empty(beams),
                         np.full(obstacles, -1, np.int64))  # fmt: skip


@njit(cache=True, inline="always")
def _sense_parallel(chunks, step, scene, swarm, active, sensor, sensed):
    """:func:`_sense_chunk` over ``chunks`` chunks of drones, one per thread."""
    o = scene.obstacles
    _sense_threads(chunks, step, o.kind, o.circle, o.segments, o.seg_start, o.seg_end, o.bound, o.grid, scene.drones,
                   scene.position, scene.present, swarm, active, sensor, sensed)  # fmt: skip


# Sixteen parameters: numba's parallel loops take arrays, scalars and records of those, but not a
# record that holds a record (the scene's obstacles hold their grid), so the obstacles come in
# field by field and are made into records again inside the loop.
# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is
# called from stepping's borrowing phases, yet makes each thread's scratch
@njit(cache=True, parallel=True, _nrt=True)
def _sense_threads(chunks, step, kind, circle, segments, seg_start, seg_end, bound, obstacle_grid, drones, position,
                   present, swarm, active, sensor, sensed):  # fmt: skip
    n = position.shape[0]
    beam_angles = sensor.beam_angles
    for c in prange(chunks):
        obstacles = Obstacles(kind, circle, segments, seg_start, seg_end, bound, obstacle_grid)
        scene = Scene(obstacles, drones, position, present)
        scratch = new_sensor_scratch(beam_angles, kind.shape[0])
        sense_chunk(scratch, c * n // chunks, (c + 1) * n // chunks, step, scene, swarm, active, sensor, sensed)


# Nine parameters: the drone range of a thread and its scratch on top of sense_one's.
@compiled_only
def sense_chunk(scratch, first, last, step, scene, swarm, active, sensor, sensed):
    """Drones ``first`` .. ``last - 1``, in one set of :func:`cast_beams`' scratch (one per thread,
    from :func:`new_sensor_scratch`)."""
    for i in range(first, last):
        sense_one(i, step, scene, swarm, active, sensor, scratch, sensed)


_sense_chunk = inlined_copy(sense_chunk)


# a function of its own, not inlined: inlined into the parallel loop it would count references
@compiled_only
def sense_one(i, step, scene, swarm, active, sensor, scratch, sensed):
    """Drone ``i``'s observations: its beam returns, with noise and dropout, and its leader."""
    ranges = sensed.ranges
    nb = sensor.beam_angles.shape[0]
    sensed.leader_visible[i] = False
    sensed.leader_position[i, 0] = 0.0
    sensed.leader_position[i, 1] = 0.0
    sensed.leader_velocity[i, 0] = 0.0
    sensed.leader_velocity[i, 1] = 0.0
    sensed.leader_heading[i] = 0.0
    sensed.edge_count[i] = 0
    sensed.disc_count[i] = 0
    if not active[i]:
        for b in range(nb):
            ranges[i, b] = np.inf
        return
    stamp = step * swarm.position.shape[0] + i
    if sensor.exact:
        if swarm.sensor_up[i]:
            sense_exact(i, stamp, scene, sensor.range, scratch.seen, sensed)
    else:
        row = ranges[i]
        cast_beams(i, stamp, swarm.heading[i], scene, sensor, scratch, row)
        perturb_returns(i, step, swarm, sensor, row)
    sense_leader(i, swarm, active, sensor.neighbour_range, sensed)


@borrowing_inline
def perturb_returns(i, step, swarm, sensor, row):
    """Drone ``i``'s returns blanked while its sensor is down, dropped with probability
    ``dropout``, and perturbed by its noise (a return pushed past the range is lost)."""
    nb = row.shape[0]
    dropout, noise_std, seed = sensor.dropout, swarm.noise_std[i], sensor.seed
    # a pass over the returns only where there is something to blank, drop or perturb
    if not swarm.sensor_up[i] or dropout > 0.0 or noise_std > 0.0:
        for b in range(nb):
            if not swarm.sensor_up[i]:
                row[b] = np.inf
                continue
            if dropout > 0.0 and hash_uniform(seed, step, i, 2 * nb + b) < dropout:
                row[b] = np.inf
                continue
            if noise_std > 0.0 and row[b] < np.inf:
                r = row[b] + noise_std * hash_normal(seed, step, i, b)
                row[b] = np.inf if r > sensor.range else max(0.0, r)


@borrowing_inline
def sense_leader(i, swarm, active, neighbour_range, sensed):
    """The followed drone's position, velocity and heading relative to drone ``i``, while it is
    active, within ``neighbour_range`` and the link is up."""
    j = swarm.followed[i]
    pos, vel = swarm.position, swarm.velocity
    if j >= 0 and active[j] and swarm.link_up[i]:
        ddx = pos[j, 0] - pos[i, 0]
        ddy = pos[j, 1] - pos[i, 1]
        if ddx * ddx + ddy * ddy <= neighbour_range * neighbour_range:
            sensed.leader_visible[i] = True
            sensed.leader_position[i, 0] = ddx
            sensed.leader_position[i, 1] = ddy
            sensed.leader_velocity[i, 0] = vel[j, 0] - vel[i, 0]
            sensed.leader_velocity[i, 1] = vel[j, 1] - vel[i, 1]
            sensed.leader_heading[i] = swarm.heading[j]


def new_sensed(drones: int, beams: int, neighbours: int = 0, edges: int = 0, discs: int = 0) -> Sensed:
    """Observation arrays for ``drones`` drones with ``beams`` beams and room for ``neighbours``
    neighbours, ``edges`` polygon edges and ``discs`` circles each (the exact model's), before the
    first step."""
    return Sensed(np.full((drones, beams), np.inf), np.zeros(drones, np.bool_), np.zeros((drones, 2)),
                  np.zeros((drones, 2)), np.zeros(drones), np.zeros(drones, np.int64),
                  np.zeros((drones, neighbours), np.int64), np.zeros((drones, neighbours, 2)),
                  np.zeros((drones, neighbours, 2)), np.zeros(drones, np.int64), np.zeros((drones, edges, 8)),
                  np.zeros(drones, np.int64), np.zeros((drones, discs, 3)))  # fmt: skip


def sensor_params(scn, seed: int) -> SensorParams:
    """The :class:`~swarmnav.sensors.range.SensorParams` of a scenario's drones, for a run of ``seed``."""
    sensor = scn.sensors.obstacle
    exact = sensor.model == "exact"
    angles = np.zeros(0) if exact else beam_angles(sensor.beams, sensor.fov)
    return SensorParams(angles, float(sensor.range), float(sensor.dropout), float(scn.sensors.neighbour.range),
                        scn.swarm.drone.width / 2.0, int(seed), exact, int(sensor.max_edges) if exact else 0,
                        int(sensor.max_discs) if exact else 0)  # fmt: skip
