"""The plot style shared by every figure, and the snapshot drawing of Figs. 3 and 8.

Colours follow the paper: shepherds green, sheep red, goal blue, goal region dashed blue.
Reading colours (Figs. 4 and 5): nothing black, sheep red, shepherd green, goal blue.
"""
from __future__ import annotations

import math

from shepherd_sim import paper

SHEPHERD_COLOUR = 'tab:green'
SHEEP_COLOUR = 'tab:red'
GOAL_COLOUR = 'tab:blue'
MIN_DISC = 0.007           # smallest drawn robot radius, fraction of the view width
READING_COLOURS = ('black', 'tab:red', 'tab:green', 'tab:blue', 'tab:purple', 'tab:olive')
# Legend labels of the readings: 'sheep + goal' for sheep_and_goal (Eq. 8).
READING_LABELS = tuple(name.replace('_and_', ' + ') for name in paper.READING_NAMES)

RC = {
    'figure.dpi': 100,
    'savefig.dpi': 150,
    'savefig.bbox': 'tight',
    'font.size': 9,
    'axes.titlesize': 9,
    'axes.labelsize': 9,
    'legend.fontsize': 8,
    'legend.frameon': False,
    'xtick.labelsize': 8,
    'ytick.labelsize': 8,
    'axes.spines.top': False,
    'axes.spines.right': False,
    'image.cmap': 'viridis',
    'lines.linewidth': 1.2,
}


def pyplot():
    """Matplotlib's pyplot on the Agg backend with the shared style applied."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    plt.rcParams.update(RC)
    return plt


def legend_beside(ax, **kw):
    """Put the legend of `ax` to the right of its axes, clear of the data."""
    return ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)


def legend_below(fig, axes, **kw):
    """Draw one legend for the lines of every axes below the figure, clear of the data."""
    handles, labels = {}, []
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in handles:
                handles[label] = h
                labels.append(label)
    return fig.legend([handles[k] for k in labels], labels, loc='upper center',
                      bbox_to_anchor=(0.5, 0.0), ncol=min(4, len(labels)), **kw)


def save(fig, path) -> None:
    """Write a figure and close it."""
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)


def draw_scene(ax, pos, theta, n_shepherds, goal_xy, goal_radius, region_radius, robot_radius,
               *, limits=None, goal_trace=None, colours=None):
    """Draw one world state: robots as discs with a heading tick, goal and dashed region.

    `colours` (one per agent) replaces the kind colours; shepherds then get a black rim.
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle
    gx, gy = goal_xy
    if goal_trace is not None and len(goal_trace) > 1:
        ax.plot(goal_trace[:, 0], goal_trace[:, 1], ':', color=GOAL_COLOUR, lw=0.8)
    ax.add_patch(Circle((gx, gy), region_radius, fill=False, ls='--', lw=0.9,
                        ec=GOAL_COLOUR))
    ax.add_patch(Circle((gx, gy), goal_radius, color=GOAL_COLOUR, alpha=0.85))
    rims = 'none'
    if colours is None:
        colours = [SHEPHERD_COLOUR] * n_shepherds + [SHEEP_COLOUR] * (len(pos) - n_shepherds)
    else:
        rims = ['k'] * n_shepherds + ['none'] * (len(pos) - n_shepherds)
    if limits is not None:       # keep robots visible on a wide view
        robot_radius = max(robot_radius, MIN_DISC * (limits[0][1] - limits[0][0]))
    discs = [Circle((x, y), robot_radius) for x, y in pos]
    ax.add_collection(PatchCollection(discs, facecolor=colours, edgecolor=rims,
                                      linewidth=1.0))
    ticks = [((x, y), (x + robot_radius * math.cos(t), y + robot_radius * math.sin(t)))
             for (x, y), t in zip(pos, theta)]
    ax.add_collection(LineCollection(ticks, colors='k', linewidths=0.4))
    ax.set_aspect('equal')
    if limits is not None:
        ax.set_xlim(limits[0])
        ax.set_ylim(limits[1])
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ('top', 'right', 'bottom', 'left'):
        ax.spines[side].set_visible(True)
        ax.spines[side].set_linewidth(0.5)


def scene_limits(frames, goal_xy_list, region_radius, margin=0.3):
    """Return square axis limits that hold every frame, goal and goal region."""
    import numpy as np
    pts = [f[:, :2] for f in frames]
    goals = np.asarray(goal_xy_list, float).reshape(-1, 2)
    pts.append(goals + region_radius)
    pts.append(goals - region_radius)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    return ((centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half))


def draw_snapshots(snaps, n_shepherds, goal_radius, region_radius, robot_radius, path, *,
                   title=None, columns=3, goal_trace=None):
    """Draw snapshots (t_seconds, pos (N, 2), theta (N,), goal_xy) in a grid and save it."""
    rows = math.ceil(len(snaps) / columns)
    cells = [snaps[i * columns:(i + 1) * columns] for i in range(rows)]
    draw_snapshot_rows([(None, row, goal_trace) for row in cells], n_shepherds, goal_radius,
                       region_radius, robot_radius, path, title=title)


def draw_snapshot_rows(rows, n_shepherds, goal_radius, region_radius, robot_radius, path, *,
                       title=None):
    """Rows of (label, snapshots, goal_trace (K, 3) of t, x, y or None) on common axes."""
    plt = pyplot()
    columns = max(len(r[1]) for r in rows)
    fig, axes = plt.subplots(len(rows), columns, figsize=(2.3 * columns, 2.3 * len(rows)),
                             squeeze=False)
    snaps = [s for r in rows for s in r[1]]
    traces = [r[2][:, 1:] for r in rows if r[2] is not None]
    limits = scene_limits([s[1] for s in snaps] + traces, [s[3] for s in snaps], region_radius)
    for ax_row, (label, row, goal_trace) in zip(axes, rows):
        for ax, (t, pos, theta, goal) in zip(ax_row, row):
            trace = None if goal_trace is None else goal_trace[goal_trace[:, 0] <= t][:, 1:]
            draw_scene(ax, pos, theta, n_shepherds, goal, goal_radius, region_radius,
                       robot_radius, limits=limits, goal_trace=trace)
            ax.set_title(f't = {t:g} s')
        for ax in ax_row[len(row):]:
            ax.axis('off')
        if label:
            ax_row[0].set_ylabel(label)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save(fig, path)


def animate(snaps, n_shepherds, goal_radius, region_radius, robot_radius, path, *, fps=20,
            title=None):
    """Write snapshots as an animation: GIF, or MP4 when the path ends in .mp4."""
    import imageio.v2 as imageio
    import numpy as np
    from shepherd_sim.errors import ConfigError
    plt = pyplot()
    limits = scene_limits([s[1] for s in snaps], [s[3] for s in snaps], region_radius)
    fig, ax = plt.subplots(figsize=(4, 4), dpi=80)
    images = []
    for t, pos, theta, goal in snaps:
        ax.clear()
        draw_scene(ax, pos, theta, n_shepherds, goal, goal_radius, region_radius, robot_radius,
                   limits=limits)
        ax.set_title(f'{title + ", " if title else ""}t = {t:6.0f} s')
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    plt.close(fig)
    path = str(path)
    try:
        if path.endswith('.mp4'):
            imageio.mimsave(path, images, fps=fps, macro_block_size=1)
        else:
            imageio.mimsave(path, images, duration=1000.0 / fps, loop=0)
    except (ValueError, RuntimeError, ImportError) as exc:
        raise ConfigError(f'cannot write {path}: {" ".join(str(exc).split())[:200]}') from None
