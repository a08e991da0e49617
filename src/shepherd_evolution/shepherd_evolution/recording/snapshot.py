"""Snapshots of a trial as a row of panels (the look of the paper's Figs. 1, 3 and 8).

Shepherds are green discs, sheep red discs (with a heading tick; at least 1 % of the view
wide, true size when zoomed in), the goal a blue disc and the goal region a dashed blue
circle; all panels share limits and an equal aspect.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shepherd_sim import paper

GREEN = '#1a9e3a'
RED = '#d62718'
BLUE = '#1f4fe0'


def limits(frames, region_radius: float, pad: float = 0.3):
    """Return common (xmin, xmax, ymin, ymax) of all agents and goal regions, padded (m)."""
    xs, ys = [], []
    for _, pos, _, goal in frames:
        pos = np.asarray(pos, dtype=float).reshape(-1, 2)
        xs += [pos[:, 0].min(), pos[:, 0].max(), goal[0] - region_radius,
               goal[0] + region_radius]
        ys += [pos[:, 1].min(), pos[:, 1].max(), goal[1] - region_radius,
               goal[1] + region_radius]
    return min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad


def draw_panel(ax, pos, theta, goal, n_shepherds: int, goal_radius: float,
               region_radius: float, robot_radius: float = paper.r) -> None:
    """One snapshot on matplotlib axes `ax` (positions in m, headings in rad)."""
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle
    pos = np.asarray(pos, dtype=float).reshape(-1, 2)
    theta = np.asarray(theta, dtype=float).reshape(-1)
    ax.add_patch(Circle(goal, region_radius, fill=False, edgecolor=BLUE, linestyle='--',
                        linewidth=1.0, zorder=1))
    ax.add_patch(Circle(goal, goal_radius, facecolor=BLUE, edgecolor='none', zorder=2))
    colours = [GREEN] * n_shepherds + [RED] * (len(pos) - n_shepherds)
    discs = [Circle(p, robot_radius) for p in pos]
    ax.add_collection(PatchCollection(discs, facecolors=colours, edgecolors='k',
                                      linewidths=0.3, zorder=3))
    tips = pos + 1.6 * robot_radius * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    ax.add_collection(LineCollection(np.stack([pos, tips], axis=1), colors='k',
                                     linewidths=0.6, zorder=4))
    ax.set_aspect('equal')


def draw_snapshots(frames, n_shepherds: int, goal_radius: float, region_radius: float, path,
                   title: str | None = None, robot_radius: float = paper.r,
                   panel_size: float = 2.6, dpi: int = 150) -> Path:
    """Write a row of snapshot panels to `path` (PNG, PDF, SVG: by the suffix).

    frames: list of (t in s, pos (N, 2) in m, theta (N,) in rad, goal (x, y) in m); agents
    are the n_shepherds shepherds first, then the sheep.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    if not frames:
        raise ValueError('draw_snapshots needs at least one frame')
    k = len(frames)
    x0, x1, y0, y1 = limits(frames, region_radius)
    aspect = min(2.0, max(0.3, (y1 - y0) / (x1 - x0)))
    fig = Figure(figsize=(panel_size * k, panel_size * aspect + (0.9 if title else 0.6)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, k, squeeze=False)[0]
    # True size, but never smaller than 1 % of the view, or the robots vanish.
    shown_radius = max(robot_radius, 0.01 * max(x1 - x0, y1 - y0))
    for ax, (t, pos, theta, goal) in zip(axes, frames):
        draw_panel(ax, pos, theta, tuple(goal), n_shepherds, goal_radius, region_radius,
                   shown_radius)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title(f't = {_seconds(t)} s', fontsize=9)
        ax.tick_params(labelsize=7)
        ax.set_xlabel('x (m)', fontsize=8)
    axes[0].set_ylabel('y (m)', fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def _seconds(t: float) -> str:
    return str(int(round(t))) if math.isclose(t, round(t), abs_tol=1e-6) else f'{t:.1f}'


def frame_ticks(ticks: int, count: int = 6) -> list[int]:
    """Return `count` ticks evenly spaced over 0..ticks (both ends included, no repeats)."""
    return sorted({int(round(v)) for v in np.linspace(0, ticks, max(1, count))})
