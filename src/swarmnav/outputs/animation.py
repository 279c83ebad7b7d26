"""``swarmnav animate``: a GIF or MP4 of a run's map view (docs/replay.md), drawn with matplotlib.

Each animation frame shows the drones where they were at its moment (interpolated between the
recorded frames), coloured by mode, with a fading trail and the obstacles. MP4 goes through the
ffmpeg binary of ``imageio-ffmpeg`` (its wheel carries one, so no system ffmpeg is needed); GIF
through Pillow.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

FORMATS = ("gif", "mp4")
TRAIL_SECONDS = 10.0
MAX_TRAIL_DRONES = 1500


def frame_times(t_start: float, t_end: float, fps: int, speed: float) -> np.ndarray:
    """The simulated time of each animation frame: ``speed`` simulated seconds per second, the
    last recorded moment always included."""
    step = speed / fps
    times = np.arange(t_start, t_end, step)
    return np.append(times, t_end) if len(times) == 0 or times[-1] < t_end else times


def interpolate(t: np.ndarray, values: np.ndarray, at: float) -> np.ndarray:
    """Per drone, ``values`` (F, N) at time ``at``, linear between recorded frames (NaN stays)."""
    k = int(np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 1))
    if k + 1 >= len(t) or at <= t[k]:
        return values[k]
    a = (at - t[k]) / (t[k + 1] - t[k])
    return values[k] + a * (values[k + 1] - values[k])


def animate_run(
    directory: str | Path,
    out: str | Path,
    file_format: str = "gif",
    fps: int = 20,
    speed: float = 8.0,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write the animation of the run in ``directory`` to ``out``; ``progress(done, total)`` is
    called as frames are drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from swarmnav.codes import MODE_COLOURS, MODES
    from swarmnav.core.recording import dense_frames
    from swarmnav.core.result import _publish, read_run
    from swarmnav.outputs.plots import draw_obstacles

    if file_format not in FORMATS:
        raise ValueError(f"format: {file_format!r} is not one of {FORMATS}")
    run = read_run(directory)
    metrics, trajectory, scenario = run.metrics, run.trajectory, run.scenario
    f = dense_frames(trajectory)
    colours = np.array([matplotlib.colors.to_rgba(MODE_COLOURS[m]) for m in MODES])
    times = frame_times(float(f.t[0]), float(f.t[-1]), fps, speed)

    width, height = scenario.arena.width, scenario.arena.height
    # 800 pixels wide and an even number high: H.264 wants even sides
    rows = 2 * round(max(300.0, 800.0 * height / width) / 2)
    fig, ax = plt.subplots(figsize=(8, rows / 100), dpi=100)
    draw_obstacles(ax, scenario)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    size = 12 if len(f.drones) <= 200 else 3
    dots = ax.scatter(f.x[0], f.y[0], s=size, zorder=3)
    trails = [ax.plot([], [], lw=0.8, alpha=0.5, color="0.3")[0] for _ in range(min(len(f.drones), MAX_TRAIL_DRONES))]
    title = ax.set_title("")
    fig.tight_layout()

    if file_format == "mp4":
        import imageio_ffmpeg

        matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        writer = animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    else:
        writer = animation.PillowWriter(fps=fps)
    target = Path(out)
    # written under a temporary name, then moved: a failed or interrupted animation leaves nothing
    tmp = target.with_name(f".{target.name}.tmp{target.suffix}")
    try:
        with writer.saving(fig, str(tmp), dpi=100):
            for j, at in enumerate(times):
                x, y = interpolate(f.t, f.x, at), interpolate(f.t, f.y, at)
                k = int(np.clip(np.searchsorted(f.t, at, side="right") - 1, 0, len(f.t) - 1))
                shown = np.isfinite(x)
                dots.set_offsets(np.column_stack([x[shown], y[shown]]))
                dots.set_color(colours[f.mode[k][shown]])
                first = int(np.searchsorted(f.t, at - TRAIL_SECONDS))
                for i, line in enumerate(trails):
                    line.set_data(f.x[first : k + 1, i], f.y[first : k + 1, i])
                title.set_text(f"{scenario.name} · {metrics['controller']} · seed {metrics['seed']} · t = {at:6.1f} s")
                writer.grab_frame()
                if progress is not None:
                    progress(j + 1, len(times))
        _publish(str(tmp), target)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return target
