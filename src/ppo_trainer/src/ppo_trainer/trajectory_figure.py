"""Trajectory figures of flown episodes over their corridor, like the paper's: a top view (x-y)
with the obstacles' footprints, the movers' lanes and where the movers were at the end, and a
side view (x-z) with the obstacles' x extents (they span floor to roof). One figure per layout;
each episode in the colour of its outcome, its goal as a circle of the goal radius."""

from __future__ import annotations

import math
from typing import Dict, List, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import patches  # noqa: E402

from ppo_trainer.flight_bag import FlownEpisode, Footprint, Scene  # noqa: E402

OBSTACLE_COLOR = "#d9822b"
LINE_STYLES = ("-", "--", "-.", ":")  # episodes of the same outcome told apart
MOVER_COLOR = "#c62828"


def outcome_color(outcome: str | None) -> str:
    if outcome == "success":
        return "#2e7d32"
    if outcome is None:
        return "#1565c0"  # unfinished in the bag
    if outcome.startswith("crashed"):
        return "#c62828"
    if outcome.startswith("out_"):
        return "#ef6c00"
    return "#616161"  # timeout


def _footprint_patch(o: Footprint) -> patches.Patch:
    if o.shape == "cylinder":
        return patches.Circle((o.x, o.y), 0.5 * o.size_x, color=OBSTACLE_COLOR, alpha=0.8)
    # The rectangle's anchor is its lower-left corner before the rotation about the centre.
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    hx, hy = 0.5 * o.size_x, 0.5 * o.size_y
    corner = (o.x - c * hx + s * hy, o.y - s * hx - c * hy)
    return patches.Rectangle(corner, o.size_x, o.size_y, angle=math.degrees(o.yaw), color=OBSTACLE_COLOR, alpha=0.8)


def _x_extent(o: Footprint) -> Tuple[float, float]:
    if o.shape == "cylinder":
        return o.x - 0.5 * o.size_x, o.x + 0.5 * o.size_x
    c, s = abs(math.cos(o.yaw)), abs(math.sin(o.yaw))
    half = 0.5 * (c * o.size_x + s * o.size_y)
    return o.x - half, o.x + half


def _draw_scene(top: plt.Axes, side: plt.Axes, scene: Scene) -> None:
    w, h, length = scene.width, scene.height, scene.length
    for y in (-0.5 * w, 0.5 * w):
        top.plot([0.0, length], [y, y], color="black", linewidth=2)
    for o in scene.obstacles:
        top.add_patch(_footprint_patch(o))
        x0, x1 = _x_extent(o)
        side.add_patch(patches.Rectangle((x0, 0.0), x1 - x0, h, color=OBSTACLE_COLOR, alpha=0.25, linewidth=0))
    for x, y0, y1 in scene.lanes:
        top.plot([x, x], [y0, y1], color=MOVER_COLOR, linestyle="--", linewidth=1, alpha=0.7)
    side.plot([0.0, length], [0.0, 0.0], color="black", linewidth=2)
    side.plot([0.0, length], [h, h], color="black", linewidth=1, linestyle=":")
    top.set_xlim(0.0, length)
    top.set_ylim(-0.5 * w - 0.3, 0.5 * w + 0.3)
    side.set_xlim(0.0, length)
    side.set_ylim(-0.2, h + 0.2)


def draw_layout(episodes: Sequence[FlownEpisode], path: str, title: str) -> None:
    """One figure (top and side view) of episodes flown in one layout, written to path (PNG)."""
    scene = next((e.scene for e in episodes if e.scene is not None), None)
    fig, (top, side) = plt.subplots(2, 1, figsize=(13, 5))
    if scene is not None:
        _draw_scene(top, side, scene)
    for i, e in enumerate(episodes):
        color, style = outcome_color(e.outcome), LINE_STYLES[i % len(LINE_STYLES)]
        label = f"episode {e.episode_id}: {e.outcome or 'unfinished'} ({e.last_step} steps)"
        if e.positions is not None and len(e.positions):
            p = e.positions
            top.plot(p[:, 0], p[:, 1], color=color, linestyle=style, linewidth=1.5, label=label)
            side.plot(p[:, 0], p[:, 2], color=color, linestyle=style, linewidth=1.5)
            top.plot(p[0, 0], p[0, 1], marker="o", color=color, markersize=4)
            if e.outcome is not None:
                top.plot(p[-1, 0], p[-1, 1], marker="x", color=color, markersize=7)
        radius = e.scene.goal_radius if e.scene is not None else 0.3
        top.add_patch(patches.Circle(e.goal[:2], radius, fill=False, color=color, linewidth=1.5))
        side.add_patch(patches.Circle((e.goal[0], e.goal[2]), radius, fill=False, color=color, linewidth=1.5))
        for x, y, r in e.movers_at_end:
            top.add_patch(patches.Circle((x, y), r, fill=False, color=MOVER_COLOR, linewidth=1, alpha=0.8))
    top.set_aspect("equal")
    side.set_aspect("equal")
    top.set_ylabel("y [m]")
    side.set_ylabel("z [m]")
    side.set_xlabel("x [m] (along the corridor)")
    top.set_title(f"{title}: top view")
    side.set_title("side view")
    top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def group_by_layout(episodes: Sequence[FlownEpisode]) -> Dict[Tuple[str, int], List[FlownEpisode]]:
    """(vehicle, layout id) -> its episodes, in bag order."""
    groups: Dict[Tuple[str, int], List[FlownEpisode]] = {}
    for e in episodes:
        groups.setdefault((e.vehicle, e.layout_id), []).append(e)
    return groups
