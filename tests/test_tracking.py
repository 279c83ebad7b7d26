"""coaware's tracking of drone-sized returns (controllers/tracking.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmnav.controllers.coaware.decision import Coaware, new_workspace
from swarmnav.controllers.coaware.params import DRONES_AS_OBSTACLES
from swarmnav.controllers.coaware.records import Situation
from swarmnav.controllers.coaware.tracking import (
    LEFT,
    MAX_BLOBS,
    RIGHT,
    TRACK_HITS,
    find_blobs,
    keep_off_tracks,
    track_movers,
)
from swarmnav.controllers.shared.common import obey_in_turn
from swarmnav.controllers.shared.orca_core import new_lines
from swarmnav.controllers.shared.slots import Slot
from swarmnav.core.geometry import beam_directions
from swarmnav.core.records import Pose
from swarmnav.sensors.range import beam_angles
from swarmnav.testing import observation, obstacles_from, scan

BETA = beam_angles(31, 180)
DIRECTIONS = beam_directions(BETA)


def situation(position, heading, velocity, t):
    """A drone's Situation with only what tracking reads filled in."""
    slot = Slot(*([0.0] * 10))
    return Situation(0, t, *map(float, position), float(heading), *map(float, velocity), False, 0.0, 0.0, 0.0, 0.0,
                     slot, 0.0, 0.0, 0.0, 0.0, False)  # fmt: skip


class Tracker:
    """One coaware drone's tracks, fed scan by scan through ``track_movers``."""

    def __init__(self, **params):
        self.config = observation((0, 0), 0, (1000, 0)).config
        self.controller = Coaware(**{**DRONES_AS_OBSTACLES, **params})
        self.controller.reset(1, self.config)
        self.tracks = self.controller.memory.tracks[0]
        self.workspace = new_workspace(BETA)
        self.out = self.workspace.scan

    def see(self, r, step, position=(0.0, 0.0), heading=0.0, velocity=(0.0, 0.0)):
        """Feed scan ``r`` at step ``step``; returns (beam, side)."""
        self.workspace.valid[:] = np.isfinite(r)
        s = situation(position, heading, velocity, step * self.config.dt)
        return track_movers(s, r, self.workspace, self.tracks, self.config, self.controller.kernel_params)


def follow(own_start, own_velocity, others_start, others_velocity, steps):
    """Run ``track_movers`` for one drone flying at ``own_velocity`` (heading along it) that sees
    other drones move at constant velocities. Returns, for the last step: the raw returns, the
    returns with what tracking added, (beam, side), and the drone's memory row."""
    tracker = Tracker()
    dt = tracker.config.dt
    heading = math.atan2(own_velocity[1], own_velocity[0])
    own = np.array(own_start, float)
    others = np.array(others_start, float).reshape(-1, 2)
    for k in range(steps):
        r = scan(tuple(own), math.degrees(heading), obstacles_from(), others=[tuple(o) for o in others])
        result = tracker.see(r, k, tuple(own), heading, own_velocity)
        own = own + dt * np.asarray(own_velocity, float)
        others = others + dt * np.asarray(others_velocity, float).reshape(-1, 2)
    return r, tracker.out.copy(), result, tracker.tracks.copy()


def added_returns(seen, scanned):
    return np.flatnonzero(np.isfinite(scanned) & (~np.isfinite(seen) | (scanned < seen)))


def test_a_drone_crossing_ahead_is_avoided_where_it_will_be():
    # flying east at 8 m/s; the other, 8 m ahead and 4 m to the right, flies north at 6 m/s:
    # it crosses the way within a second
    seen, scanned, (beam, _), _ = follow((0, 0), (8, 0), [(8, -4)], [(0, 6)], steps=8)
    added = added_returns(seen, scanned)
    assert added.size >= 1
    now = np.flatnonzero(np.isfinite(seen))
    assert added.max() > now.max()  # to the left of where it is now: where it is going
    assert beam in added


def test_a_still_post_adds_nothing():
    # a thin post is hit at another point every step as the drone flies by; a line fit over
    # several scans sees it stand still
    for steps in (4, 8, 16):
        seen, scanned, (beam, _), _ = follow((0, 0), (8, 0), [(10, 1.5)], [(0, 0)], steps=steps)
        assert np.array_equal(seen, scanned) and beam == -1, steps


def test_a_jump_starts_a_new_track_instead_of_a_fast_one():
    # two posts seen in turn 2 m apart: not one drone moving at 40 m/s
    tracker = Tracker()
    for k, post in enumerate([(10.0, 1.0), (10.0, 3.0)] * 3):
        tracker.see(scan((0.0, 0.0), 0.0, obstacles_from(), others=[post]), k)
    hits = tracker.tracks[:, TRACK_HITS]
    assert hits.max() < tracker.controller.params.track_confirm


def test_a_drone_between_beams_stays_in_the_scan():
    # tracked for a while, then it sits between two beams: its return is kept where it now is
    tracker = Tracker()
    along = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])  # beam 20's line
    other = 12.0 * along
    for k in range(8):
        tracker.see(scan((0.0, 0.0), 0.0, obstacles_from(), others=[tuple(other)]), k)
        other = other - tracker.config.dt * 6.0 * along  # straight at the drone
    tracker.see(np.full(31, np.inf), 8)
    kept = np.flatnonzero(np.isfinite(tracker.out))
    assert kept.size >= 1
    bearing = math.atan2(other[1], other[0])
    assert min(abs(BETA[b] - bearing) for b in kept) < math.radians(7)


def test_a_sloping_wall_is_no_blob():
    # a long wall seen at a grazing angle: every return stands alone in range, but one of its
    # neighbours is nearer, so none is taken for a drone
    wall = obstacles_from(rectangles=[((30.0, 8.0), (60.0, 1.0), 8.0)])
    r = scan((0.0, 0.0), 0.0, wall)
    assert np.isfinite(r).sum() >= 5
    blobs = np.empty((2, MAX_BLOBS))
    assert find_blobs(Pose(0.0, 0.0, 1.0, 0.0), r, DIRECTIONS, np.isfinite(r), 1.5, blobs) == 0


def test_two_drones_meeting_head_on_both_keep_right():
    # mirror images of each other: Algorithm 4's least-deviation side would send both toward
    # the same side of the world
    # (0.1 m off the line, so that the centre beams see the other drone from 30 m)
    _, _, (beam_a, side_a), _ = follow((0, 0), (8, 0), [(30, 0.1)], [(-8, 0)], steps=10)
    _, _, (beam_b, side_b), _ = follow((30, 0.1), (-8, 0), [(0, 0)], [(8, 0)], steps=10)
    assert beam_a >= 0 and beam_b >= 0
    assert side_a == RIGHT and side_b == RIGHT


def test_crossing_drones_widen_the_miss():
    # flying east at 8 m/s, the other flies north at 8 m/s and will pass 1.4 m ahead of the
    # drone: the drone moves away from where it passes (right, behind it), not across its way
    _, _, (beam, side), _ = follow((0, 0), (8, 0), [(8.0, -6.0)], [(0, 8)], steps=10)
    assert beam >= 0
    assert side == RIGHT
    _, _, (beam, side), _ = follow((0, 0), (8, 0), [(6.0, -8.0)], [(0, 8)], steps=10)  # 1.4 m behind
    assert beam >= 0
    assert side == LEFT


def obey_tracks(tracker, params, command):
    """The command [vx, vy] after keep_off_tracks' half-planes for the tracker's tracks (at step 9)."""
    lines = new_lines(8)
    at = situation((0.0, 0.0), 0.0, (0.0, 0.0), 9 * tracker.config.dt)
    brake = params.brake_share * tracker.config.max_accel
    n = keep_off_tracks(at, tracker.tracks, params, params.track_keepout, brake, lines, 0)
    out = np.array([command], dtype=np.float64)
    obey_in_turn(lines, n, 0, out)
    return out


def test_speed_toward_an_oncoming_drone_is_capped_by_both_speeds():
    # an oncoming drone 10 m ahead at 8 m/s: the drone, asked for 8 m/s toward it, is slowed so
    # that it could still stop leader_gap short of it; the stopping-distance rule alone, which
    # takes the return for standing still, would allow more
    tracker = Tracker()
    for k in range(10):
        other = (18.0 - 8.0 * k * tracker.config.dt, 0.1)
        tracker.see(scan((0.0, 0.0), 0.0, obstacles_from(), others=[other]), k)
    params = tracker.controller.kernel_params
    command = obey_tracks(tracker, params, [8.0, 0.0])
    d = 18.0 - 8.0 * 9 * tracker.config.dt
    brake = params.brake_share * tracker.config.max_accel
    static_limit = math.sqrt(2 * brake * (d - params.track_keepout))
    assert command[0, 0] < static_limit - 4.0  # about 8 m/s of the closing speed is the other's
    assert command[0, 0] + 8.0 == pytest.approx(static_limit, abs=1.0)


@pytest.mark.parametrize("movers_only", [False, True])
def test_keeping_off_a_still_track_is_left_to_the_stopping_rule_if_asked(movers_only):
    tracker = Tracker(keep_off_movers_only=movers_only)
    for k in range(10):
        tracker.see(scan((0.0, 0.0), 0.0, obstacles_from(), others=[(6.0, 0.1)]), k)
    command = obey_tracks(tracker, tracker.controller.kernel_params, [8.0, 0.0])
    assert (command[0, 0] == 8.0) == movers_only
