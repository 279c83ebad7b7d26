"""``olfati``: flocking with obstacle avoidance (R. Olfati-Saber, "Flocking for multi-agent dynamic
systems: algorithms and theory", IEEE TAC 51(3), 2006), Algorithm 3, with the γ-agent on the
formation's slot. No code from the author exists; the pieces follow the paper, cross-read with the
Python port of tjards/multi-agent_sim (``planner/techniques/saber_tools.py``). SwarmLab's
``compute_vel_olfati_saber.m`` uses the Euclidean distance instead of the σ-norm, so it is not the
reference.

Each drone, from its own observation only, sums three accelerations (eq. 59 of the paper):

- **α-agents**, the drones it hears on the neighbour channel within ``r``:
  ``c1α φα(‖q_j − q_i‖σ) n_ij + c2α a_ij (p_j − p_i)``, where ``‖z‖σ = (√(1 + ε‖z‖²) − 1)/ε``
  (the σ-norm), ``n_ij = (q_j − q_i)/√(1 + ε‖q_j − q_i‖²)``, ``a_ij = ρ_h(‖q_j − q_i‖σ / r_α)``,
  ``φα(z) = ρ_h(z / r_α) φ(z − d_α)``, ``φ(z) = ½[(a + b) σ1(z + c) + (a − b)]``,
  ``c = |a − b|/√(4ab)``, ``σ1(z) = z/√(1 + z²)`` and the bump ``ρ_h(z)`` = 1 below ``h``,
  ``½[1 + cos(π (z − h)/(1 − h))]`` up to 1, 0 beyond; ``r_α = ‖r‖σ``, ``d_α = ‖d‖σ``;
- **β-agents**, one on each obstacle the beams see (a run of consecutive returns without a jump in
  range of more than ``obstacle_join``), at its nearest return: the projection of the drone on the
  obstacle, as the paper's β-agent on a wall is; its velocity ``p̂ = P p`` with ``P = I − a aᵀ``,
  ``a`` the unit normal from the β-agent to the drone. Within ``r'``:
  ``c1β φβ(‖q̂ − q_i‖σ) n̂ + c2β b_ik (p̂ − p_i)``, ``φβ(z) = ρ_h(z / d_β)(σ1(z − d_β) − 1)``,
  ``b_ik = ρ_h(‖q̂ − q_i‖σ / d_β)``, ``d_β = ‖d'‖σ``; returns on the body of a heard drone are left
  out (that drone is an α-agent);
- **the γ-agent**, ``−c1γ σ1(q_i − q_r) − c2γ (p_i − p_r)`` with the vector ``σ1(z) = z/√(1 + ‖z‖²)``:
  following, ``q_r`` is the slot ``spacing`` behind the leader (controllers/shared/slots.py) and ``p_r``
  the leader's velocity; leading itself, ``q_r`` is the destination and ``p_r`` the shared tracker's
  velocity to it (``cruise_speed``, slowing to stop there).

The sum is saturated at ``max_accel`` (the paper's acceleration is unbounded, a known failure mode
on real vehicles) and the command is ``v + u · dt``, saturated at ``max_speed``.

Parameters, and where each comes from: ε = 0.1, ``h`` = 0.2 for α and 0.9 for β, ``r = 1.2 d``,
``r' = 1.2 d'`` (the paper's §VIII); ``a = b = 5`` (tjards' port; unverified as the paper's); the
lattice distance ``d`` is the formation's ``spacing`` (the paper's 7 m is its own flock's); the
gains keep the paper's order ``c1α < c1γ < c1β`` with ``c2 = 2√c1``: ``c1α = 1``, ``c1γ = 9``,
``c1β = 16``. Two are scaled to our drones, by what they mean rather than by their value:

- ``c1γ``: σ1 bounds the γ pull at ``c1γ``, against the damping ``c2γ Δv``, so a follower behind
  its slot closes in at ``c1γ/c2γ = √c1γ/2``; at the port's ``c1γ = 2`` that is 0.7 m/s, and a
  queue spread over 100 m took minutes to form; 9 gives 1.5 m/s;
- ``d'``: the paper's ``0.6 d`` (7.2 m at our spacing) is less than our drones need to stop from
  9.5 m/s at 4 m/s² (the paper's accelerations are unbounded), and with it they flew into
  obstacles; ``d'`` is that stopping distance (cruise speed plus the catch-up speed above) plus
  the half width and f_s, 13.5 m at the defaults.

The known failure modes are kept: local minima in front of obstacles (the γ pull and the β push
balance: ``stalled_time_s`` counts them), the symmetric deadlock of agents meeting head on, and
oscillation.
"""

from __future__ import annotations

import math

from numba import njit
from pydantic import Field

from swarmnav.controllers.base import AVOIDANCE, FORMATION, SELF_LEAD, CompiledController, ControllerParams
from swarmnav.controllers.shared.common import next_obstacle
from swarmnav.controllers.shared.slots import HeardSlotFollower, slot_or_destination, track_slot


class OlfatiParams(ControllerParams):
    """Olfati-Saber's Algorithm 3 (the module's docstring says where each value comes from)."""

    epsilon: float = Field(0.1, gt=0, description="ε of the σ-norm")
    a: float = Field(5.0, gt=0, description="a of the action function φ")
    b: float = Field(5.0, gt=0, description="b of the action function φ (a <= b)")
    h_alpha: float = Field(0.2, ge=0, lt=1, description="h of the bump ρ_h for the α-agents")
    h_beta: float = Field(0.9, ge=0, lt=1, description="h of the bump ρ_h for the β-agents")
    lattice: float = Field(-1.0, description="d: the α-lattice's distance, m (negative: the formation's spacing)")
    range_ratio: float = Field(1.2, gt=1, description="r = range_ratio · d, the α-agents' interaction range")
    obstacle_distance: float = Field(
        -1.0,
        description="d': the distance kept from obstacles, m (negative: the distance a drone needs to stop at "
        "max_accel from cruise speed plus the γ-agent's catch-up speed, plus its half width and f_s)",
    )
    obstacle_range_ratio: float = Field(1.2, gt=1, description="r' = obstacle_range_ratio · d', the β-agents' range")
    c1_alpha: float = Field(1.0, ge=0, description="c1α: the α-lattice's gradient gain")
    c1_beta: float = Field(16.0, ge=0, description="c1β: the obstacles' gradient gain")
    c1_gamma: float = Field(9.0, ge=0, description="c1γ: the navigational feedback's position gain")
    damping: float = Field(2.0, ge=0, description="c2 = damping · √c1, for each of α, β and γ")
    obstacle_join: float = Field(
        3.0, gt=0, description="consecutive returns whose ranges differ by less are one obstacle, m"
    )
    max_neighbours: int = Field(10, ge=0, le=64, description="the nearest this many heard drones are α-agents")
    # the shared slot tracker, without its extras (Olfati-Saber's γ-agent is the plain slot)
    slot_gain: float = Field(0.8, gt=0, description="k of the slot tracker (leading itself: unused), 1/s")
    lead_time: float = Field(0.0, ge=0, description="the follower heads for where its slot will be after this long, s")
    heading_smoothing: float = Field(0.0, ge=0, description="time constant of the smoothed leader heading, s")
    leader_keepout: float = Field(0.0, ge=0, description="a way to the slot this near the leader goes round it, m")


@njit(cache=True, error_model="numpy")
def sigma_norm(z2, epsilon):
    """The σ-norm of a vector whose squared Euclidean norm is ``z2``."""
    return (math.sqrt(1.0 + epsilon * z2) - 1.0) / epsilon


@njit(cache=True, error_model="numpy")
def sigma_1(z):
    return z / math.sqrt(1.0 + z * z)


@njit(cache=True, error_model="numpy")
def bump(z, h):
    """ρ_h(z): 1 on [0, h), a cosine down to 0 on [h, 1), 0 beyond."""
    if z < 0.0:
        return 0.0
    if z < h:
        return 1.0
    if z < 1.0:
        return 0.5 * (1.0 + math.cos(math.pi * (z - h) / (1.0 - h)))
    return 0.0


@njit(cache=True, error_model="numpy")
def phi(z, a, b):
    """The uneven sigmoid φ(z) = ½[(a + b) σ1(z + c) + (a − b)], c = |a − b|/√(4ab)."""
    c = abs(a - b) / math.sqrt(4.0 * a * b)
    return 0.5 * ((a + b) * sigma_1(z + c) + (a - b))


@njit(cache=True, error_model="numpy")
def phi_alpha(z, r_alpha, d_alpha, h, a, b):
    """φα(z) = ρ_h(z / r_α) φ(z − d_α), z a σ-norm."""
    return bump(z / r_alpha, h) * phi(z - d_alpha, a, b)


@njit(cache=True, error_model="numpy")
def phi_beta(z, d_beta, h):
    """φβ(z) = ρ_h(z / d_β)(σ1(z − d_β) − 1), z a σ-norm: repulsive only."""
    return bump(z / d_beta, h) * (sigma_1(z - d_beta) - 1.0)


@njit(cache=True, error_model="numpy")
def alpha_term(i, obs, params, d):
    """The α-agents' acceleration on drone ``i`` (the lattice distance ``d``)."""
    eps = params.epsilon
    r = params.range_ratio * d
    r_alpha, d_alpha = sigma_norm(r * r, eps), sigma_norm(d * d, eps)
    c1, c2 = params.c1_alpha, params.damping * math.sqrt(params.c1_alpha)
    ux = uy = 0.0
    for k in range(min(obs.neighbour_count[i], int(params.max_neighbours))):
        qx, qy = obs.neighbour_position[i, k, 0], obs.neighbour_position[i, k, 1]  # q_j − q_i
        q2 = qx * qx + qy * qy
        if q2 >= r * r:
            continue
        z = sigma_norm(q2, eps)
        n = math.sqrt(1.0 + eps * q2)
        gradient = c1 * phi_alpha(z, r_alpha, d_alpha, params.h_alpha, params.a, params.b)
        consensus = c2 * bump(z / r_alpha, params.h_alpha)
        ux += gradient * qx / n + consensus * obs.neighbour_velocity[i, k, 0]  # p_j − p_i, as heard
        uy += gradient * qy / n + consensus * obs.neighbour_velocity[i, k, 1]
    return ux, uy


@njit(cache=True, error_model="numpy")
def beta_agent(i, obs, params, d_prime, b):
    """The β-agent's acceleration on drone ``i`` from the obstacle whose nearest return is beam ``b``."""
    eps = params.epsilon
    distance = obs.ranges[i, b]
    if distance >= params.obstacle_range_ratio * d_prime or distance <= 0.0:
        return 0.0, 0.0
    angle = obs.heading[i] + obs.beam_angles[b]
    qx, qy = distance * math.cos(angle), distance * math.sin(angle)  # q̂ − q_i
    ax, ay = -qx / distance, -qy / distance  # the unit normal from the β-agent to the drone
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    along = ax * vx + ay * vy
    px, py = vx - along * ax, vy - along * ay  # p̂ = (I − a aᵀ) p
    z = sigma_norm(distance * distance, eps)
    d_beta = sigma_norm(d_prime * d_prime, eps)
    n = math.sqrt(1.0 + eps * distance * distance)
    c1, c2 = params.c1_beta, params.damping * math.sqrt(params.c1_beta)
    gradient = c1 * phi_beta(z, d_beta, params.h_beta)
    consensus = c2 * bump(z / d_beta, params.h_beta)
    return gradient * qx / n + consensus * (px - vx), gradient * qy / n + consensus * (py - vy)


@njit(cache=True, error_model="numpy")
def beta_term(i, obs, params, d_prime):
    """The β-agents' acceleration on drone ``i``: one per obstacle the beams see, at its nearest
    return. Returns (ux, uy, whether any acts)."""
    ux = uy = 0.0
    acting = False
    nearest, b = next_obstacle(i, obs, 0, params.obstacle_join)
    while nearest >= 0:
        fx, fy = beta_agent(i, obs, params, d_prime, nearest)
        nearest, b = next_obstacle(i, obs, b, params.obstacle_join)
        if fx != 0.0 or fy != 0.0:
            acting = True
        ux += fx
        uy += fy
    return ux, uy, acting


@njit(cache=True, error_model="numpy")
def gamma_term(i, obs, params, estimate):
    """The navigational feedback toward the γ-agent: the slot (following) or the destination.
    Returns (ux, uy, following)."""
    px, py = obs.position[i, 0], obs.position[i, 1]
    vx, vy = obs.velocity[i, 0], obs.velocity[i, 1]
    if obs.leader_visible[i]:
        slot = track_slot(i, obs, estimate, params)
        qx, qy, rx, ry = slot.slot_x, slot.slot_y, slot.leader_vx, slot.leader_vy
        following = True
    else:  # the destination, and the shared tracker's velocity to it
        qx, qy = obs.destination[i, 0], obs.destination[i, 1]
        rx, ry, following = slot_or_destination(i, obs, estimate, params)
    zx, zy = px - qx, py - qy
    s = 1.0 / math.sqrt(1.0 + zx * zx + zy * zy)  # the vector σ1
    c1, c2 = params.c1_gamma, params.damping * math.sqrt(params.c1_gamma)
    return -c1 * zx * s - c2 * (vx - rx), -c1 * zy * s - c2 * (vy - ry), following


@njit(cache=True, _nrt=True, error_model="numpy")
def olfati_range(first, last, obs, params, memory, out):
    """Each active drone of ``first`` .. ``last - 1``: its command (see the module's docstring)."""
    config = obs.config
    estimate = memory[:, 0]
    d = params.lattice if params.lattice > 0.0 else config.spacing
    if params.obstacle_distance > 0.0:
        d_prime = params.obstacle_distance
    else:
        top = config.cruise_speed + math.sqrt(params.c1_gamma) / params.damping if params.damping > 0.0 else 0.0
        d_prime = top * top / (2.0 * config.max_accel) + config.width / 2.0 + config.safe_distance
    for i in range(first, last):
        if not obs.active[i]:
            continue
        ax, ay = alpha_term(i, obs, params, d)
        bx, by, avoiding = beta_term(i, obs, params, d_prime)
        gx, gy, following = gamma_term(i, obs, params, estimate)
        ux, uy = ax + bx + gx, ay + by + gy
        u = math.sqrt(ux * ux + uy * uy)
        if u > config.max_accel:
            ux *= config.max_accel / u
            uy *= config.max_accel / u
        vx = obs.velocity[i, 0] + ux * config.dt
        vy = obs.velocity[i, 1] + uy * config.dt
        speed = math.sqrt(vx * vx + vy * vy)
        if speed > config.max_speed:
            vx *= config.max_speed / speed
            vy *= config.max_speed / speed
        out.velocity[i, 0] = vx
        out.velocity[i, 1] = vy
        out.mode[i] = AVOIDANCE if avoiding else (FORMATION if following else SELF_LEAD)
        out.following[i] = following


class Olfati(HeardSlotFollower, CompiledController):
    """Olfati-Saber's flocking with obstacles (Algorithm 3), its γ-agent on the formation's slot."""

    name = "olfati"
    Params = OlfatiParams
    range_kernel = olfati_range
