"""``cbf``: safety barrier certificates (Wang, Ames, Egerstedt, "Safety barrier certificates for
collisions-free multirobot systems", IEEE T-RO 33(3), 2017), double-integrator form, decentralized,
as a filter over the slot tracker's command.

Each drone, from its own observation only, picks the acceleration closest to its nominal one
that keeps every barrier ``h`` from falling faster than ``-gamma · h³``:

- with another drone j it hears (neighbour channel), ``Δp = p_i − p_j``, ``Δv = v_i − v_j``,
  ``d = |Δp|``, ``A = α_i + α_j`` (their braking accelerations, ``brake_share · max_accel`` each):
  ``h = sqrt(2 A (d − D_s)) + Δpᵀ Δv / d``, and ``ḣ ≥ −γ h³`` is the half-plane
  ``−Δpᵀ Δa ≤ b = γ h³ d + A Δpᵀ Δv / sqrt(2 A (d − D_s)) + |Δv|² − (Δpᵀ Δv)² / d²``
  of which drone i takes its share ``α_i / A`` (half: the drones are alike), as the paper
  decentralizes it;
- with every beam return c (a point that does not move: ``A = α_i``, ``Δv = v_i``), the whole
  constraint, ``D_s`` the body's half width plus f_s (``safety.safe_distance``). Returns on a heard
  drone's body are left out: that drone is a neighbour, avoided reciprocally.

The quadratic program, ``min |a − a_nom|²`` over those half-planes and the disk ``|a| ≤ max_accel``,
is two-dimensional, and the closest point of a convex region to ``a_nom`` is what RVO2's
``linearProgram2`` computes: it is solved by that code (``controllers/shared/orca_core``), compiled, per
drone, with no solver call. When it is infeasible (the barriers conflict: a known failure mode of
the method) ``linearProgram3`` takes the acceleration that violates the drone-drone barriers least,
the obstacle ones kept; the mode is then ``avoidance`` as whenever the filter changes the command.

``D_s`` between two drones is their width plus f_s (bodies f_s apart). Inside it (``d ≤ D_s``, the
set already left) the square root has no value: the barrier is then ``Δpᵀ Δv / d`` alone, which
asks the drones to separate. The nominal acceleration is ``(v_nom − v) / dt`` cut to ``max_accel``;
the command is ``v + a · dt``. Our drones turn at a finite rate and accelerate along their heading
(a unicycle, not the paper's double integrator), so the guarantee is approximate here.

Parameters: the Robotarium's single-integrator certificate (``barrier_gain`` 100 with a 0.15 m
safety radius, for 0.1 m robots; robotarium_python_simulator ``rps/utilities/barrier_certificates.py``)
has no double-integrator counterpart to copy, so ``gamma`` is ours: with γ = 0.01 s/m² the
barrier's recovery term ``γ h³ d`` is about 1 m²/s² for a drone 12 m off at 4 m/s closing speed,
the size of the other terms; ``brake_share`` 0.5 of ``max_accel`` as coaware's stopping rule.
"""

from __future__ import annotations

import math

from numba import njit
from pydantic import Field

from swarmnav.controllers.base import AVOIDANCE, FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import on_a_heard_drone
from swarmnav.controllers.shared.orca_core import linear_program2, linear_program3, new_lines
from swarmnav.controllers.shared.slots import HeardSlotFollower, slot_or_destination


class CbfParams(ControllerParams):
    """The barrier filter's parameters (the module's docstring says where each comes from)."""

    gamma: float = Field(0.01, gt=0, description="the barrier's class-K gain: h-dot >= -gamma h^3, s/m^2")
    brake_share: float = Field(0.5, gt=0, le=1, description="each drone's braking acceleration, share of max_accel")
    distance_margin: float = Field(
        -1.0, description="D_s beyond the bodies, m (negative: the scenario's safe_distance)"
    )
    max_neighbours: int = Field(10, ge=0, le=64, description="the nearest this many heard drones are constrained")
    slot_gain: float = Field(0.8, gt=0, description="k of the slot tracker's v_pref = v_leader + k (slot - p), 1/s")
    change_threshold: float = Field(
        0.5, ge=0, description="the mode is avoidance when the filter changes the acceleration by more, m/s^2"
    )
    lead_time: float = Field(0.0, ge=0, description="the follower heads for where its slot will be after this long, s")
    heading_smoothing: float = Field(0.0, ge=0, description="time constant of the smoothed leader heading, s")
    leader_keepout: float = Field(0.0, ge=0, description="a way to the slot this near the leader goes round it, m")


@njit(cache=True, inline="always", error_model="numpy")
def _add(lines, n, nx, ny, b):
    """The half-plane ``nᵀ a ≤ b`` as an RVO2 line (feasible on its left); returns the count."""
    length = math.sqrt(nx * nx + ny * ny)
    if length <= 1e-12:
        return n
    lines.point[n, 0], lines.point[n, 1] = nx * b / (length * length), ny * b / (length * length)
    lines.direction[n, 0], lines.direction[n, 1] = -ny / length, nx / length
    return n + 1


@njit(cache=True, error_model="numpy")
def _barrier_b(dpx, dpy, dvx, dvy, combined_brake, ds, gamma):
    """The right-hand side b of ``−Δpᵀ Δa ≤ b`` (see the module's docstring)."""
    d = math.sqrt(dpx * dpx + dpy * dpy)
    closing = dpx * dvx + dpy * dvy
    dv_sq = dvx * dvx + dvy * dvy
    if d > ds:
        root = math.sqrt(2.0 * combined_brake * (d - ds))
        h = root + closing / d
        return gamma * h * h * h * d + combined_brake * closing / root + dv_sq - closing * closing / (d * d)
    h = closing / d  # inside D_s: only the separating part
    return gamma * h * h * h * d + dv_sq - closing * closing / (d * d)


@njit(cache=True, error_model="numpy")
def filter_velocity(i, obs, vx_nom, vy_nom, params, lines):
    """Drone ``i``'s command ``(vx_nom, vy_nom)`` made safe: (vx, vy, changed)."""
    config = obs.config
    dt = config.dt
    px, py = obs.position[i, 0], obs.position[i, 1]
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    a_max = config.max_accel
    alpha = params.brake_share * a_max
    margin = params.distance_margin if params.distance_margin >= 0.0 else config.safe_distance
    ax, ay = (vx_nom - vx) / dt, (vy_nom - vy) / dt
    # the obstacles' barriers first: hard
    n = 0
    ds_obstacle = config.width / 2.0 + margin
    for b in range(obs.ranges.shape[1]):
        r = obs.ranges[i, b]
        if not math.isfinite(r):
            continue
        angle = obs.heading[i] + obs.beam_angles[b]
        rx, ry = r * math.cos(angle), r * math.sin(angle)
        if on_a_heard_drone(i, obs, rx, ry):
            continue
        cx, cy = px + rx, py + ry
        dpx, dpy = px - cx, py - cy
        n = _add(lines, n, -dpx, -dpy, _barrier_b(dpx, dpy, vx, vy, alpha, ds_obstacle, params.gamma))
    # the exact model's obstacles. A circle's barrier is its centre's, D_s grown by its radius. An
    # edge's nearest point slides along with the drone, so within the edge the barrier is the
    # line's: the velocity along the edge brings it no nearer, and takes no part (a point's barrier
    # there let a drone sliding along `wall` press 0.2 m into it); at an end, the corner's.
    for e in range(obs.edge_count[i]):
        row = obs.edges[i, e]
        ex, ey = row[2] - row[0], row[3] - row[1]
        s = -(row[0] * ex + row[1] * ey) / (ex * ex + ey * ey)
        nearest = min(1.0, max(0.0, s))
        dpx, dpy = -(row[0] + nearest * ex), -(row[1] + nearest * ey)
        wx, wy = vx, vy
        if 0.0 < s < 1.0:
            along = (vx * ex + vy * ey) / (ex * ex + ey * ey)
            wx, wy = vx - along * ex, vy - along * ey
        n = _add(lines, n, -dpx, -dpy, _barrier_b(dpx, dpy, wx, wy, alpha, ds_obstacle, params.gamma))
    for e in range(obs.disc_count[i]):
        dpx, dpy, r = -obs.discs[i, e, 0], -obs.discs[i, e, 1], obs.discs[i, e, 2]
        n = _add(lines, n, -dpx, -dpy, _barrier_b(dpx, dpy, vx, vy, alpha, ds_obstacle + r, params.gamma))
    hard = n
    ds_pair = config.width + margin
    for k in range(min(obs.neighbour_count[i], int(params.max_neighbours))):
        dpx, dpy = -obs.neighbour_position[i, k, 0], -obs.neighbour_position[i, k, 1]
        dvx, dvy = -obs.neighbour_velocity[i, k, 0], -obs.neighbour_velocity[i, k, 1]
        b = _barrier_b(dpx, dpy, dvx, dvy, 2.0 * alpha, ds_pair, params.gamma)
        n = _add(lines, n, -dpx, -dpy, 0.5 * b)  # drone i's share alpha_i / A of the pair's constraint
    result = lines.result
    fail = linear_program2(lines, n, a_max, ax, ay, False, result)
    if fail < n:
        linear_program3(lines, n, hard, fail, a_max, result)
    out_x, out_y = vx + result[0] * dt, vy + result[1] * dt
    nominal = math.sqrt(ax * ax + ay * ay)
    if nominal > a_max:  # what the disk alone would leave of the nominal acceleration
        ax, ay = ax * a_max / nominal, ay * a_max / nominal
    changed = (result[0] - ax) ** 2 + (result[1] - ay) ** 2 > params.change_threshold**2
    return out_x, out_y, changed


@njit(cache=True, inline="always")
def barrier_room(obs, params):
    """Lines for a barrier per beam, per exact edge and circle, and per neighbour."""
    return obs.ranges.shape[1] + obs.edges.shape[1] + obs.discs.shape[1] + int(params.max_neighbours) + 1


# _nrt=True said outright: numba's callees inherit the caller's setting, and this one is called
# from stepping's borrowing loop, yet makes its workspace
@njit(cache=True, _nrt=True, error_model="numpy")
def cbf_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its slot-tracker command through its
    barrier certificates."""
    lines = new_lines(barrier_room(obs, params))
    estimate = memory[:, 0]
    for i in range(first, last):
        if not obs.active[i]:
            continue
        nx, ny, following = slot_or_destination(i, obs, estimate, params)
        mode = FORMATION if following else SELF_LEAD
        vx, vy, changed = filter_velocity(i, obs, nx, ny, params, lines)
        out.velocity[i, 0] = vx
        out.velocity[i, 1] = vy
        out.mode[i] = AVOIDANCE if changed else mode
        out.following[i] = following


@njit(cache=True, _nrt=True, error_model="numpy")
def filter_commands(obs, params, out):
    """``controller.safety_filter: cbf``: every active drone's command, whichever controller
    made it, through its barrier certificates (``params``: cbf's parameter tuple); a command the
    filter changes is marked ``avoidance``."""
    lines = new_lines(barrier_room(obs, params))
    for i in range(obs.position.shape[0]):
        if not obs.active[i]:
            continue
        vx, vy, changed = filter_velocity(i, obs, out.velocity[i, 0], out.velocity[i, 1], params, lines)
        out.velocity[i, 0] = vx
        out.velocity[i, 1] = vy
        if changed:
            out.mode[i] = AVOIDANCE


def barrier_params(safety_params: dict | None = None):
    """The filter's parameter tuple from ``controller.safety_params``."""
    values = CbfParams(**(safety_params or {})).model_dump()
    return Cbf.ParamsTuple(**{k: float(v) for k, v in values.items()})


class Cbf(HeardSlotFollower, CompiledController):
    """The slot tracker's command through decentralized double-integrator barrier certificates."""

    name = "cbf"
    obstacle_models = ("beams", "exact")
    Params = CbfParams
    range_kernel = cbf_range
