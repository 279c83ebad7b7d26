"""Small per-drone helpers shared by the built-in controllers (numba, per drone)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def approach_speed(distance, cruise_speed, max_accel, stop_radius):
    """Cruise speed, reduced so the drone can stop at ``distance`` with half its acceleration,
    and zero inside ``stop_radius``."""
    if distance <= stop_radius:
        return 0.0
    return min(cruise_speed, math.sqrt(max_accel * (distance - stop_radius)))


@njit(cache=True)
def slot_behind(leader_x, leader_y, leader_heading, spacing, shift):
    """The slot ``spacing`` behind the leader along its heading, moved ``shift`` metres to
    the leader's left (negative: right)."""
    c = math.cos(leader_heading)
    s = math.sin(leader_heading)
    return leader_x - spacing * c - shift * s, leader_y - spacing * s + shift * c


@njit(cache=True)
def unit(x, y):
    """(x, y) scaled to length 1; (0, 0) stays (0, 0)."""
    norm = math.sqrt(x * x + y * y)
    if norm < 1e-12:
        return 0.0, 0.0
    return x / norm, y / norm
