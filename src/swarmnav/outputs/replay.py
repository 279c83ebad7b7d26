"""``replay.html``: a finished run as one self-contained page that plays it in the browser
(docs/replay.md).

The page is the player (``swarmnav/player/``: plain HTML, JavaScript and CSS files shipped as
package data) with the run packed into it as binary arrays in base64: positions quantized to
16 bits over the arena (a millimetre on a 700 m arena, 3 cm on 2 km: well under a pixel), the
heading to 8 bits, the speed to centimetres per second, mode and leader per drone and frame. It
loads nothing from the network.

Runs larger than ``max_drone_frames`` drone-frames are decimated to every k-th recorded frame
(the last frame always kept) so that a 10,000-drone run stays a file a browser opens in seconds;
the player interpolates between frames.
"""

from __future__ import annotations

import base64
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from swarmnav.codes import MODE_COLOURS, MODES
from swarmnav.core.recording import dense_frames
from swarmnav.core.result import atomic_write, read_beams, read_run
from swarmnav.scenarios.model import Scenario

# drone-frames packed at most (9 bytes each before base64): 2 million is 18 MB raw, ~24 MB in the file
MAX_DRONE_FRAMES = 2_000_000
# events shown on the timeline, by kind; mode switches are left out (they are the mode colours)
TIMELINE_EVENTS = ("obstacle_collision", "drone_collision", "fault", "fault_end", "leader", "arrival")
MAX_TIMELINE_MARKS = 5000


def decimation(frames: int, drones: int, budget: int = MAX_DRONE_FRAMES) -> int:
    """Keep every k-th frame, k the smallest that fits ``budget`` drone-frames."""
    return max(1, math.ceil(frames * drones / budget))


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _world_shapes(scenario: Scenario) -> dict:
    from swarmnav.core.world import build_world, rectangle_corners

    world = build_world(scenario, scenario.seed)
    circles = [[float(v) for v in c] for c in world.field_circles]
    polygons = []
    for o in scenario.obstacles:
        if o.circle is not None:
            circles.append([*map(float, o.circle.center), float(o.circle.radius)])
        elif o.rectangle is not None:
            polygons.append([list(map(float, p)) for p in rectangle_corners(o.rectangle.center, o.rectangle.size,
                                                                              o.rectangle.angle)])  # fmt: skip
        else:
            polygons.append([list(map(float, p)) for p in o.polygon])
    destinations = np.unique(world.destination, axis=0)[:1000]
    return {"circles": circles, "polygons": polygons, "destinations": destinations.tolist()}


def replay_data(directory: str | Path, max_drone_frames: int = MAX_DRONE_FRAMES) -> dict:
    """Everything the player shows of the run in ``directory``, as a JSON-ready dict."""
    run = read_run(directory)
    metrics, trajectory, scenario, events = run.metrics, run.trajectory, run.scenario, run.events
    f = dense_frames(trajectory)
    keep = np.arange(0, len(f.t), decimation(len(f.t), len(f.drones), max_drone_frames))
    if keep[-1] != len(f.t) - 1:
        keep = np.append(keep, len(f.t) - 1)
    margin = 0.25 * max(scenario.arena.width, scenario.arena.height)
    x0, y0 = -margin, -margin
    extent = max(scenario.arena.width, scenario.arena.height) + 2 * margin
    scale = 65534.0 / extent  # 65535: not present
    x, y = f.x[keep], f.y[keep]
    absent = ~np.isfinite(x)
    qx = np.clip(np.rint((np.nan_to_num(x) - x0) * scale), 0, 65534).astype(np.uint16)
    qy = np.clip(np.rint((np.nan_to_num(y) - y0) * scale), 0, 65534).astype(np.uint16)
    qx[absent] = 65535
    qy[absent] = 65535
    # an absent drone's heading and speed are nan: packed as 0, it is not drawn
    heading = np.rint((np.nan_to_num(f.heading[keep]) % 360.0) / 360.0 * 256.0).astype(np.int64) % 256
    speed = np.clip(np.rint(np.nan_to_num(f.speed[keep]) * 100.0), 0, 65535).astype(np.uint16)
    marks = [e for e in events if e["event"] in TIMELINE_EVENTS][:MAX_TIMELINE_MARKS]
    beams = _packed_beams(read_beams(directory), f.t[keep], scenario)
    obstacle = scenario.sensors.obstacle
    return {
        "format": 1,
        "title": f"{scenario.name} · {metrics['controller']} · seed {metrics['seed']}",
        "scenario": scenario.name,
        "controller": metrics["controller"],
        "seed": metrics["seed"],
        "arena": [scenario.arena.width, scenario.arena.height],
        "quantization": {"x0": x0, "y0": y0, "scale": scale},
        "frames": len(keep),
        "every": int(keep[1] - keep[0]) if len(keep) > 1 else 1,
        "drones": f.drones.tolist(),
        "times": _b64(f.t[keep].astype(np.float64)),
        "x": _b64(qx),
        "y": _b64(qy),
        "heading": _b64(heading.astype(np.uint8)),
        "speed": _b64(speed),
        "mode": _b64(f.mode[keep].astype(np.uint8)),
        "leader": _b64(f.leader[keep].astype(np.uint32)),
        "modes": list(MODES),
        "mode_colours": [MODE_COLOURS[m] for m in MODES],
        "sensor": {"range": obstacle.range, "fov": obstacle.fov, "beams": obstacle.beams},
        "drone_width": scenario.swarm.drone.width,
        "arrival_radius": scenario.arrival_radius,
        "world": _world_shapes(scenario),
        "places": _places(scenario, f.drones),
        "events": marks,
        "beams": beams,
        "metrics": {k: v for k, v in metrics.items() if not isinstance(v, dict)},
    }


def _places(scenario: Scenario, drones: np.ndarray) -> list[list[float]]:
    """Each drone's place ``[forward, left]`` in its squad's shape (m, from the squad's head): the
    player draws a follower's slot from the drone it follows and the difference of their places."""
    from swarmnav.core.world import squad_shapes

    _, places, _ = squad_shapes(scenario)
    return [[round(float(x), 3) for x in places[d - 1]] for d in drones]


def _packed_beams(table, times: np.ndarray, scenario: Scenario) -> dict | None:
    """The recorded drones' beam returns at the kept frames, in centimetres (65535: no return),
    with the beams' directions relative to the heading; None when the run recorded none."""
    if table is None or table.num_rows == 0:
        return None
    from swarmnav.sensors.range import beam_angles

    obstacle = scenario.sensors.obstacle
    drones = sorted(set(table.column("drone").to_pylist()))
    t = table.column("t").to_numpy()
    drone = table.column("drone").to_numpy()
    ranges = table.column("ranges").combine_chunks().flatten().to_numpy().reshape(table.num_rows, -1)
    packed = np.full((len(times), len(drones), ranges.shape[1]), 65535, np.uint16)
    frame = np.searchsorted(times, t)
    on_a_kept_frame = (frame < len(times)) & (times[np.minimum(frame, len(times) - 1)] == t)
    column = np.searchsorted(drones, drone)
    finite = np.isfinite(ranges)
    cm = np.where(finite, np.clip(np.rint(np.nan_to_num(ranges, posinf=0.0) * 100.0), 0, 65534), 65535)
    packed[frame[on_a_kept_frame], column[on_a_kept_frame]] = cm[on_a_kept_frame].astype(np.uint16)
    return {
        "drones": drones,
        "angles": beam_angles(obstacle.beams, obstacle.fov).tolist(),
        "ranges": _b64(packed),
    }


def _asset(name: str) -> str:
    return resources.files("swarmnav.outputs").joinpath("player", name).read_text(encoding="utf-8")


def replay_html(data: dict) -> str:
    """The player page with ``data`` inlined (``</`` escaped so that no string ends the script)."""
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page = _asset("player.html")
    for marker, text in (("/*PLAYER_CSS*/", _asset("player.css")), ("/*PLAYER_JS*/", _asset("player.js")),
                         ("/*RUN_DATA*/", payload)):  # fmt: skip
        page = page.replace(marker, text, 1)
    return page


def write_replay(
    directory: str | Path, out: str | Path | None = None, max_drone_frames: int = MAX_DRONE_FRAMES
) -> Path:
    """Write the replay of the run in ``directory`` to ``out`` (default ``directory/replay.html``)."""
    path = Path(out) if out is not None else Path(directory) / "replay.html"
    atomic_write(path, replay_html(replay_data(directory, max_drone_frames)))
    return path
