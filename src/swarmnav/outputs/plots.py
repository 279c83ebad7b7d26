"""Figures of a finished run (docs/paper.md), drawn from its output files with matplotlib (Agg).

- ``fig4.png``: each follower's distance to its leader (a) and each drone's speed (b) over time.
- ``fig5.png``: the distance of every drone to every other over time.
- ``map.png``: the paths over the obstacles, coloured by the controller's mode.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from swarmnav.codes import MODE_COLOURS, MODES  # noqa: E402
from swarmnav.core.world import build_world, rectangle_corners  # noqa: E402
from swarmnav.scenarios.model import Scenario  # noqa: E402

MAX_LINES = 60  # pairwise and per-drone plots beyond this many drones show a sample


def series(trajectory) -> dict[int, dict[str, np.ndarray]]:
    """Per drone: arrays of t, x, y, speed, mode and leader from a trajectory table."""
    cols = {name: trajectory.column(name).to_numpy() for name in ("t", "drone", "x", "y", "speed", "leader")}
    modes = np.asarray(trajectory.column("mode").combine_chunks().indices.to_numpy(zero_copy_only=False))
    out = {}
    for d in np.unique(cols["drone"]):
        sel = cols["drone"] == d
        out[int(d)] = {k: v[sel] for k, v in cols.items()} | {"mode": modes[sel]}
    return out


def leader_distances(per_drone: dict, scenario: Scenario) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Each follower's distance to the drone ahead of it in the queue, over time."""
    size = scenario.squad_size
    out = {}
    for d, s in per_drone.items():
        if (d - 1) % size == 0 or d - 1 not in per_drone:
            continue
        lead = per_drone[d - 1]
        t, i_f, i_l = np.intersect1d(s["t"], lead["t"], return_indices=True)
        out[d] = (t, np.hypot(s["x"][i_f] - lead["x"][i_l], s["y"][i_f] - lead["y"][i_l]))
    return out


def figure4(per_drone: dict, scenario: Scenario, path: Path, title: str = "") -> None:
    fig, (ax_d, ax_v) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for d, (t, dist) in list(leader_distances(per_drone, scenario).items())[:MAX_LINES]:
        ax_d.plot(t, dist, lw=1, label=f"UAV {d} to UAV {d - 1}")
    ax_d.axhline(scenario.formation.spacing, color="k", ls="--", lw=0.8, label="spacing")
    ax_d.set_ylabel("distance to leader (m)")
    ax_d.set_title(f"(a) Distance of each drone from its leader{title}")
    ax_d.legend(fontsize=8, ncol=3)
    ax_d.set_ylim(0, max(4 * scenario.formation.spacing, 1))
    for d, s in list(per_drone.items())[:MAX_LINES]:
        ax_v.plot(s["t"], s["speed"], lw=1, label=f"UAV {d}")
    ax_v.set_xlabel("time (s)")
    ax_v.set_ylabel("speed (m/s)")
    ax_v.set_title("(b) Speed of each drone")
    ax_v.legend(fontsize=8, ncol=5)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure5(per_drone: dict, path: Path, title: str = "") -> None:
    """Every pair's distance over time. Up to 20 pairs each have a colour of their own (tab20); beyond,
    every pair is a thin grey line and the closest pair at each moment is drawn over them, since
    28 or more coloured lines cannot be told apart."""
    fig, ax = plt.subplots(figsize=(9, 5))
    ids = sorted(per_drone)[:MAX_LINES]
    pairs = [(a, b) for k, a in enumerate(ids) for b in ids[k + 1 :]]
    many = len(pairs) > 20
    colours = plt.get_cmap("tab10" if len(pairs) <= 10 else "tab20").colors
    closest: dict[float, float] = {}
    for k, (a, b) in enumerate(pairs):
        t, ia, ib = np.intersect1d(per_drone[a]["t"], per_drone[b]["t"], return_indices=True)
        dist = np.hypot(
            per_drone[a]["x"][ia] - per_drone[b]["x"][ib],
            per_drone[a]["y"][ia] - per_drone[b]["y"][ib],
        )
        if many:
            ax.plot(t, dist, lw=0.5, color="0.75", label="each pair" if k == 0 else None)
            for when, d in zip(t.tolist(), dist.tolist(), strict=True):
                closest[when] = min(d, closest.get(when, np.inf))
        else:
            ax.plot(t, dist, lw=0.9, color=colours[k % len(colours)], label=f"{a}-{b}")
    if many:
        times = np.array(sorted(closest))
        ax.plot(times, [closest[w] for w in times], lw=1.4, color="k", label="the closest pair")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance (m)")
    ax.set_title(f"Distance of every drone from every other{title}")
    ax.legend(fontsize=7, ncol=5)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_obstacles(ax, scenario: Scenario) -> None:
    world = build_world(scenario, scenario.seed)
    for cx, cy, r in world.field_circles:
        ax.add_patch(CirclePatch((cx, cy), r, color="0.6"))
    for o in scenario.obstacles:
        if o.circle is not None:
            ax.add_patch(CirclePatch(o.circle.center, o.circle.radius, color="0.45"))
        elif o.rectangle is not None:
            corners = rectangle_corners(o.rectangle.center, o.rectangle.size, o.rectangle.angle)
            ax.add_patch(PolygonPatch(corners, color="0.45"))
        else:
            ax.add_patch(PolygonPatch(o.polygon, color="0.45"))
    for dest in np.unique(world.destination, axis=0)[:200]:
        ax.add_patch(CirclePatch(dest, scenario.arrival_radius, fill=False, ls="--", color="g"))


def path_map(per_drone: dict, scenario: Scenario, path: Path, title: str = "") -> None:
    fig, ax = plt.subplots(figsize=(10, 10 * scenario.arena.height / scenario.arena.width + 0.5))
    draw_obstacles(ax, scenario)
    colours = np.array([matplotlib.colors.to_rgba(MODE_COLOURS[m]) for m in MODES])
    for d, s in list(per_drone.items())[: MAX_LINES * 20]:
        pts = np.column_stack([s["x"], s["y"]])
        if len(pts) < 2:
            continue
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        ax.add_collection(LineCollection(segs, colors=colours[s["mode"][:-1]], lw=1.2))
        ax.plot(pts[0, 0], pts[0, 1], "o", ms=3, color="k")
        if len(per_drone) <= 12:
            ax.annotate(str(d), pts[0], fontsize=8)
    seen = set()
    for s in per_drone.values():
        seen.update(np.unique(s["mode"]).tolist())
    for code, name in enumerate(MODES):
        if code in seen:  # only the modes that occur in this run
            ax.plot([], [], color=MODE_COLOURS[name], label=name)
    ax.set_xlim(0, scenario.arena.width)
    ax.set_ylim(0, scenario.arena.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Paths coloured by mode: {scenario.name}{title}")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_run(directory: str | Path) -> list[Path]:
    """Draw ``fig4.png``, ``fig5.png`` and ``map.png`` of the run in ``directory``."""
    from swarmnav.core.result import read_run

    d = Path(directory)
    run = read_run(d)
    metrics, trajectory, scenario = run.metrics, run.trajectory, run.scenario
    per_drone = series(trajectory)
    title = f" ({metrics['controller']}, seed {metrics['seed']})"
    outputs = [d / "fig4.png", d / "fig5.png", d / "map.png"]
    figure4(per_drone, scenario, outputs[0], title)
    figure5(per_drone, outputs[1], title)
    path_map(per_drone, scenario, outputs[2], title)
    return outputs
