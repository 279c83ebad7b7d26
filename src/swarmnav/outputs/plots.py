"""Figures of a finished run (docs/paper.md), drawn from its output files with matplotlib (Agg).

- ``fig4.png``: each follower's distance to its leader (a) and each drone's speed (b) over time.
- ``fig5.png``: the distance of every drone to every other over time.
- ``map.png``: the paths over the obstacles, coloured by the controller's mode, with the drones'
  places in their shape drawn at a few moments.
- ``shape.png``: each squad's shape error over time against its band, with its reshapes, and each
  follower's slot error (docs/method.md, Shapes).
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
    """Per drone: arrays of t, x, y, speed, leader, heading and mode from a trajectory table."""
    cols = {name: trajectory.column(name).to_numpy() for name in ("t", "drone", "x", "y", "speed", "leader", "heading")}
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


SNAPSHOTS = 6  # moments at which the map draws the drones and their places in the shape


def draw_slots(ax, per_drone: dict, scenario: Scenario) -> None:
    """At a few moments, each squad's drones (dots joined in the order of the shape) and each
    follower's place in the designed shape from its leader's position and heading (crosses)."""
    from swarmnav.core.world import squad_shapes

    designated, shape_places, _ = squad_shapes(scenario)
    times = np.unique(np.concatenate([s["t"] for s in per_drone.values()]))
    if times.size < 2 or len(per_drone) > MAX_LINES:
        return
    for t in times[np.linspace(0, times.size - 1, SNAPSHOTS + 2).astype(int)[1:-1]]:
        where = {}
        for d, s in per_drone.items():
            k = np.flatnonzero(np.isclose(s["t"], t))
            if k.size:
                where[d] = (s["x"][k[0]], s["y"][k[0]], np.radians(s["heading"][k[0]]))
        for d, (x, y, _) in where.items():
            j = designated[d - 1] + 1
            if j <= 0 or j not in where:
                continue
            lx, ly, h = where[j]
            f, left = shape_places[d - 1] - shape_places[j - 1]
            sx, sy = lx + f * np.cos(h) - left * np.sin(h), ly + f * np.sin(h) + left * np.cos(h)
            ax.plot([sx], [sy], "x", ms=4, color="0.35", mew=0.8)
            ax.plot([x, lx], [y, ly], "-", color="0.6", lw=0.5)
        ax.plot([p[0] for p in where.values()], [p[1] for p in where.values()], ".", ms=3, color="k")
    ax.plot([], [], "x", color="0.35", label="place in the shape")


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
    if scenario.formation.shape != "queue":
        draw_slots(ax, per_drone, scenario)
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


def shape_figure(trajectory, metrics: dict, events: list[dict], path: Path, title: str = "") -> None:
    """``shape.png``: (a) each squad's shape error and its band, reshapes shaded; (b) each
    follower's slot error."""
    t, drone, shape_error, slot_error = (trajectory.column(c).to_numpy() for c in ("t", "drone", "shape_error",
                                                                                   "slot_error"))  # fmt: skip
    fig, (ax_s, ax_e) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    size = metrics.get("squad_size") or len(np.unique(drone))
    heads = sorted({int(d) for d in np.unique(drone) if (d - 1) % size == 0})[:12]
    for h in heads:
        sel = drone == h
        label = f"squad of drone {h}" if len(heads) > 1 else "shape error"
        ax_s.plot(t[sel], np.maximum(shape_error[sel], 1e-12), lw=1, label=label)
    ax_s.axhline(metrics["shape_band"], color="k", ls="--", lw=0.8, label="kept band")
    narrowed = [e for e in events if e["event"] == "reshape"]
    start = None
    for e in narrowed:
        if e["shape"] != "restored" and start is None:
            start = e["t"]
        elif e["shape"] == "restored" and start is not None:
            ax_s.axvspan(start, e["t"], color="0.9", lw=0)
            start = None
    if narrowed:
        ax_s.axvspan(0, 0, color="0.9", label="reshaped")
    ax_s.set_yscale("log")
    ax_s.set_ylim(bottom=max(metrics["shape_band"], 1e-6) / 100.0)
    ax_s.set_ylabel("shape (similarity) error")
    ax_s.set_title(f"(a) Shape error of each squad{title}")
    ax_s.legend(fontsize=8)
    for d in [int(d) for d in np.unique(drone)][:MAX_LINES]:
        sel = drone == d
        if np.isfinite(slot_error[sel]).any():
            ax_e.plot(t[sel], slot_error[sel], lw=0.8, label=f"UAV {d}")
    ax_e.set_ylabel("slot error (m)")
    ax_e.set_xlabel("t (s)")
    ax_e.set_title("(b) Distance of each follower from its place in the shape")
    ax_e.set_ylim(bottom=0)
    if len(np.unique(drone)) <= 12:
        ax_e.legend(fontsize=8, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_run(directory: str | Path) -> list[Path]:
    """Draw ``fig4.png``, ``fig5.png``, ``map.png`` and (for a run that measured its shape)
    ``shape.png`` of the run in ``directory``."""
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
    if "shape_error" in trajectory.column_names and metrics.get("shape_band") is not None:
        outputs.append(d / "shape.png")
        shape_figure(trajectory, metrics | {"squad_size": scenario.squad_size}, run.events, outputs[3], title)
    return outputs
