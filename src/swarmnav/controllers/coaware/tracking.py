"""Following small returns from scan to scan: which of them are other drones on the move, and
where they will be.

Algorithm 4 reasons on one scan, as if everything stood still, so another drone crossing the
way from the side is not "in the way" until it is too late to pass it. A drone's own sensor is
all it has (no controller reads another drone's state), so ``coaware`` tracks what its beams
see:

- A *blob* is a run of neighbouring returns (each within ``mover_size`` of the next in range)
  whose hit points span at most ``mover_size``, with nothing nearer on either side of it and
  inside the field of view: something drone-sized standing out in front of what lies behind.
  The sloping wall that used to fool a nearest-return tracker fails the test, as one of its
  neighbouring beams is always nearer.
- Each drone keeps ``TRACKS`` tracks in its memory. Every scan, blobs are paired with the
  tracks nearest to where each track predicts its object to be (within a gate of
  ``mover_size`` plus what the object could have moved), and each track is updated with an
  alpha-beta filter whose gains are those of a least-squares line fit over its observations so
  far, down to the fit over ``track_memory`` observations. A one-step difference of hit points
  is useless as a velocity: beams hit a 0.5 m body at a different point every step, which reads
  as up to 10 m/s. Across the beam, a hit only says that the body's centre lies within half a
  drone's width of the beam's line, so that much of the residual across the beam is no news
  (else a post seen by one beam would seem to slide along with the beam as the drone flies
  by). Unpaired blobs start new tracks; a track not seen for ``track_gap`` is
  dropped. Until then it coasts on its velocity: a drone that sits between two beams is still
  in the scan.
- A track seen ``track_confirm`` times that moves faster than ``moving_speed`` and will pass
  within twice the safety margin in less than ``predict_horizon`` adds where it will be at the
  closest approach to the scan, as one more return; a moving track missed by this scan adds
  where it is now as well. Algorithm 4 then goes round those.
- Which side to pass a mover on cannot be left to Algorithm 4's rule (the side deviating least
  from the goal): two drones meeting head-on both see the other dead ahead and, mirror images
  of each other, turn toward the same side of the world. The side is the one that widens the
  miss: the other will pass at ``m`` (relative position at the closest approach), so the drone
  moves toward ``-m``, the other toward ``+m``, plus ``pass_bias`` metres toward the left of
  the relative velocity (the other's velocity less the drone's own, which points back at the
  drone when they meet: its left is the drone's right). That bias is exactly opposite for the
  two and settles a dead-on meeting: both keep right. :func:`track_movers` returns the beam of
  the most urgent mover's added return and that side.
- The stopping-distance rule takes every return for standing still, so a drone coming the
  other way closes faster than it allows for: :func:`keep_off_tracks` caps the speed of
  approach to every confirmed track, relative to its velocity, as a follower does toward its
  leader.
"""

from __future__ import annotations

import math

import numpy as np

from swarmnav.controllers.shared.common import keep_off_line
from swarmnav.core.geometry import norm, wrap_angle
from swarmnav.core.jit import borrowing, borrowing_inline, compiled_only
from swarmnav.core.records import Pose

TRACKS = 4
LEFT, RIGHT = 1.0, -1.0  # sides to pass on, as in coaware
# a track's fields (the last axis of CoawareMemory.tracks)
TRACK_X, TRACK_Y, TRACK_VX, TRACK_VY, TRACK_SEEN, TRACK_HITS = range(6)
TRACK_FIELDS = 6
MAX_BLOBS = 16


def new_tracks(n_drones: int) -> np.ndarray:
    """``(n_drones, TRACKS, TRACK_FIELDS)`` tracks of which none is in use yet."""
    tracks = np.zeros((n_drones, TRACKS, TRACK_FIELDS))
    tracks[:, :, TRACK_SEEN] = -np.inf
    return tracks


# small rules about one track (``track``: its TRACK_FIELDS floats), inlined where they are used


@borrowing_inline
def coasted(track, t):
    """Where ``track`` puts its object at ``t``: it coasts on its velocity."""
    age = t - track[TRACK_SEEN]
    return track[TRACK_X] + track[TRACK_VX] * age, track[TRACK_Y] + track[TRACK_VY] * age


@borrowing_inline
def expired(age, config, params):
    """Whether a track last seen ``age`` ago is dropped (``track_gap``, to half a step)."""
    return age > params.track_gap + 0.5 * config.dt


@borrowing_inline
def confirmed(track, params):
    """Whether ``track`` exists and was seen ``track_confirm`` times."""
    return track[TRACK_SEEN] != -np.inf and track[TRACK_HITS] >= params.track_confirm


@borrowing
def find_blobs(pose, r, directions, valid, size, blobs):
    """The drone-sized blobs of one scan (see the module's docstring), as world positions (the
    mean of their hit points) in ``blobs[0]``, ``blobs[1]``; returns how many. ``pose`` is the
    drone's (:class:`~swarmnav.core.records.Pose`); ``directions`` holds the cos and sin of the beam
    angles (relative to its heading)."""
    nb = r.shape[0]
    px, py, ch, sh = pose
    m = 0 * nb  # 0 * n, not 0: numba would compile the helpers it is passed to once more for a literal
    b = 0 * nb
    while b < nb and m < blobs.shape[1]:
        if not valid[b]:
            b += 1
            continue
        first = b
        while b + 1 < nb and valid[b + 1] and abs(r[b + 1] - r[b]) < size:
            b += 1
        last = b
        b += 1
        if first == 0 or last == nb - 1:
            continue  # it may run on out of view
        if r[first - 1] < r[first] or r[last + 1] < r[last]:
            # something nearer beside it: part of a larger surface. ``r``, not ``valid``: a beam
            # masked as the leader is not a miss (a wall's return beside it would stand alone)
            continue
        # in the drone's frame (a rotation changes no distance)
        dx = r[last] * directions[0, last] - r[first] * directions[0, first]
        dy = r[last] * directions[1, last] - r[first] * directions[1, first]
        if norm(dx, dy) > size:
            continue
        sx = 0.0
        sy = 0.0
        for k in range(first, last + 1):
            sx += r[k] * directions[0, k]
            sy += r[k] * directions[1, k]
        sx /= last - first + 1
        sy /= last - first + 1
        blobs[0, m] = px + ch * sx - sh * sy
        blobs[1, m] = py + sh * sx + ch * sy
        m += 1
    return m


@compiled_only
def update_tracks(px, py, tracks, blobs, m, taken, t, config, params):
    """Pair this scan's ``m`` blobs with the drone's ``tracks`` (TRACKS, TRACK_FIELDS), update
    those, start tracks for the rest and drop tracks not seen for ``track_gap``.

    Nine parameters: the drone's position, its tracks, the scan's blobs, the time and the two
    parameter tuples are all the filter reads."""
    size = params.mover_size
    for j in range(m):
        taken[j] = False
    # greedy pairing, closest pair (relative to its gate) first
    for _ in range(TRACKS if m > 0 else 0):
        best = 1.0
        best_k = -1
        best_j = -1
        for k in range(TRACKS):
            track = tracks[k]
            age = t - track[TRACK_SEEN]
            if age <= 0.0 or expired(age, config, params):
                continue  # already paired this scan, or no track
            x, y = coasted(track, t)
            # a new track's velocity is unknown: it may have moved at up to twice max_speed
            # (both drones flying); a tracked one only by what its velocity is off by
            spread = 2.0 * config.max_speed if track[TRACK_HITS] < 2.0 else config.max_speed / 2.0
            gate = size + spread * age
            for j in range(m):
                if taken[j]:
                    continue
                dx = blobs[0, j] - x
                dy = blobs[1, j] - y
                d = (dx * dx + dy * dy) / (gate * gate)
                if d < best:
                    best, best_k, best_j = d, k, j
        if best_k < 0:
            break
        taken[best_j] = True
        track = tracks[best_k]
        age = t - track[TRACK_SEEN]
        x, y = coasted(track, t)
        n = min(track[TRACK_HITS] + 1.0, max(2.0, params.track_memory))
        alpha = 2.0 * (2.0 * n - 1.0) / (n * (n + 1.0))
        beta = 6.0 / (n * (n + 1.0))
        ex = blobs[0, best_j] - x
        ey = blobs[1, best_j] - y
        # across the beam, only what lies beyond half a body's width of the hit counts
        ux, uy = blobs[0, best_j] - px, blobs[1, best_j] - py
        length = norm(ux, uy)
        if length > 1e-9:
            ux /= length
            uy /= length
            along = ex * ux + ey * uy
            across = ey * ux - ex * uy
            across = math.copysign(max(0.0, abs(across) - 0.5 * config.width), across)
            ex = along * ux - across * uy
            ey = along * uy + across * ux
        track[TRACK_X] = x + alpha * ex
        track[TRACK_Y] = y + alpha * ey
        track[TRACK_VX] += beta * ex / age
        track[TRACK_VY] += beta * ey / age
        track[TRACK_SEEN] = t
        track[TRACK_HITS] = track[TRACK_HITS] + 1.0
    # drop what was not seen for too long; start tracks for unpaired blobs in the free slots,
    # or in place of the track seen longest ago
    for k in range(TRACKS):
        if expired(t - tracks[k, TRACK_SEEN], config, params):
            tracks[k, TRACK_SEEN] = -np.inf
    for j in range(m):
        if taken[j]:
            continue
        oldest = -1
        oldest_seen = t
        for k in range(TRACKS):
            seen = tracks[k, TRACK_SEEN]
            if seen < oldest_seen:
                oldest, oldest_seen = k, seen
        if oldest < 0:
            break  # every track was seen in this scan
        track = tracks[oldest]
        track[TRACK_X] = blobs[0, j]
        track[TRACK_Y] = blobs[1, j]
        track[TRACK_VX] = 0.0
        track[TRACK_VY] = 0.0
        track[TRACK_SEEN] = t
        track[TRACK_HITS] = 1.0


@compiled_only
def add_return(scan, valid, beta, h, ex, ey):
    """Add a return at ``(ex, ey)`` (relative to the drone) to the beam nearest its bearing,
    unless that beam sees something nearer; nothing outside the field of view. Returns the beam
    (-1: outside the view)."""
    nb = scan.shape[0]
    bearing = wrap_angle(math.atan2(ey, ex) - h)
    step = (beta[nb - 1] - beta[0]) / (nb - 1) if nb > 1 else 1.0
    b = int(round((bearing - beta[0]) / step))
    if 0 <= b < nb:
        d = norm(ex, ey)
        if not valid[b] or d < scan[b]:
            scan[b] = d
            valid[b] = True
        return b
    return -1


@borrowing
def track_movers(s, r, W, tracks, config, params):
    """Update drone ``s.i``'s ``tracks`` from this scan (``r``, ``W.valid``) and write ``W.scan``:
    a copy of ``r`` with the returns of moving tracks added (``W.valid`` marks them); see the
    module's docstring. ``s`` is the drone's :class:`~swarmnav.controllers.coaware.decision.Situation`,
    ``W`` its :class:`~swarmnav.controllers.coaware.records.CoawareWorkspace`.

    Returns:
        (beam, side): the beam of the most urgent mover's predicted return (-1: none) and the side
        to pass it on, 1.0 left or -1.0 right.
    """
    scan, valid, beta = W.scan, W.valid, W.beam_angles
    nb = r.shape[0]
    px, py, h, t = s.x, s.y, s.heading, s.t
    any_return = False
    for b in range(nb):
        scan[b] = r[b]
        any_return = any_return or valid[b]
    urgent_beam = -1 + 0 * nb
    urgent_side = 0.0
    if not params.track_movers or params.predict_horizon <= 0.0:
        return urgent_beam, urgent_side
    if not any_return:
        tracking = False
        for k in range(TRACKS):
            tracking = tracking or tracks[k, TRACK_SEEN] != -np.inf
        if not tracking:
            return urgent_beam, urgent_side  # nothing seen, nothing followed (most scans in the open)
    m = find_blobs(Pose(px, py, math.cos(h), math.sin(h)), r, W.directions, valid, params.mover_size, W.blobs)
    update_tracks(px, py, tracks, W.blobs, m, W.blob_taken, t, config, params)
    margin = config.safe_distance + config.width / 2.0
    urgent_tau = np.inf
    for k in range(TRACKS):
        track = tracks[k]
        if not confirmed(track, params):
            continue
        ox = track[TRACK_VX]
        oy = track[TRACK_VY]
        speed = norm(ox, oy)
        if speed < params.moving_speed or speed > 2.0 * config.max_speed:
            continue
        x, y = coasted(track, t)
        rx = x - px
        ry = y - py
        if t > track[TRACK_SEEN]:
            add_return(scan, valid, beta, h, rx, ry)  # between beams this scan: still there
        wx = ox - s.vx
        wy = oy - s.vy
        w2 = wx * wx + wy * wy
        tau = -(rx * wx + ry * wy) / w2 if w2 > 1e-9 else 0.0
        if tau <= 0.0 or tau > params.predict_horizon:
            continue
        if norm(rx + tau * wx, ry + tau * wy) >= 2.0 * margin:
            continue
        b = add_return(scan, valid, beta, h, rx + tau * ox, ry + tau * oy)
        if b >= 0 and tau < urgent_tau:
            urgent_tau = tau
            urgent_beam = b
            # move toward -m, biased to the left of the relative velocity (see the docstring)
            w = math.sqrt(w2)
            ex = -(rx + tau * wx) - params.pass_bias * wy / w
            ey = -(ry + tau * wy) + params.pass_bias * wx / w
            urgent_side = LEFT if math.cos(h) * ey - math.sin(h) * ex > 0.0 else RIGHT
    return urgent_beam, urgent_side


@borrowing
def keep_off_tracks(s, tracks, params, keepout, brake, lines, n):
    """The stopping-distance rule takes every return for standing still; a drone coming the
    other way closes faster than that. Write one half-plane into ``lines`` (from line ``n``) for
    every confirmed track of ``tracks``, for the drone of the
    :class:`~swarmnav.controllers.coaware.records.Situation` ``s``: its speed of approach to the track, relative to
    the track's velocity, capped so that it could brake (at ``brake`` m/s²) to a stop
    ``keepout`` from it (``common.keep_off_line``), as a follower does toward its leader. Returns
    the number of lines (``keep_off_tracks`` off, or ``keepout`` 0: none added)."""
    if not params.keep_off_tracks or keepout <= 0.0:
        return n
    for k in range(TRACKS):
        track = tracks[k]
        if not confirmed(track, params):
            continue
        ox = track[TRACK_VX]
        oy = track[TRACK_VY]
        if params.keep_off_movers_only and ox * ox + oy * oy < params.moving_speed * params.moving_speed:
            continue
        x, y = coasted(track, s.t)
        n = keep_off_line(lines, n, x - s.x, y - s.y, ox, oy, keepout, brake)
    return n
