"""A world of a learning environment drawn as the run's map draws it (swarmnav.outputs.plots): its
obstacles and destinations, each drone a dot in the colour of its mode with its heading, and the
slot each follower keeps."""

from __future__ import annotations

import numpy as np

from swarmnav.codes import MODE_COLOURS, MODES
from swarmnav.envs.worlds import EnvWorld
from swarmnav.scenarios.model import Scenario


def draw_world(scn: Scenario, seed: int, world: EnvWorld, width_px: int = 640) -> np.ndarray:
    """World ``world`` (seed ``seed`` of ``scn``) as an ``(H, W, 3)`` uint8 image ``width_px`` wide."""
    from swarmnav.controllers.shared.slots import slot_of
    from swarmnav.outputs.plots import draw_obstacles, plt

    aspect = scn.arena.height / scn.arena.width
    fig, ax = plt.subplots(figsize=(6.4, 6.4 * aspect + 0.3), dpi=width_px / 6.4)
    try:
        draw_obstacles(ax, scn.model_copy(update={"seed": seed}))
        swarm, offsets = world.state.swarm, world.state.formation.slot_offset
        pos, heading = swarm.position, swarm.heading
        colours = [MODE_COLOURS[MODES[max(int(m), 0)]] for m in swarm.mode]
        ax.scatter(pos[:, 0], pos[:, 1], s=14, c=colours, zorder=3)
        reach = 0.02 * scn.arena.width
        ax.quiver(pos[:, 0], pos[:, 1], np.cos(heading) * reach, np.sin(heading) * reach, angles="xy",
                  scale_units="xy", scale=1, width=0.002, color="0.2")  # fmt: skip
        for i in range(pos.shape[0]):
            j = int(swarm.followed[i])
            if swarm.following[i] and j >= 0:
                sx, sy = slot_of(pos[j, 0], pos[j, 1], heading[j], offsets[i])
                ax.plot([sx], [sy], "x", ms=4, color="0.35", mew=0.8)
        ax.set_xlim(0, scn.arena.width)
        ax.set_ylim(0, scn.arena.height)
        ax.set_aspect("equal")
        ax.set_title(f"{scn.name}, seed {seed}, t = {int(world.track.step[0]) * scn.dt:.2f} s", fontsize=9)
        fig.tight_layout()
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    finally:
        plt.close(fig)
