"""Animations of a trial (GIF or MP4) drawn from its `world_state` messages.

Each frame shows the robots as in the snapshots (analysis/figures/style.py), with a short
trail behind every robot (shepherds green, sheep red), the shepherds filled in the colour of
their current reading (the colours of Fig. 4, black rim), the sheep red, the goal and its
dashed region, and the sim time. `shepherd run --animate OUT` draws the trial it runs,
`shepherd animate FILE.mcap OUT` a recorded one. A progress bar on stderr counts the frames
while they are encoded.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import sys
import textwrap

import numpy as np

from shepherd_sim import paper
from shepherd_sim.errors import ConfigError, ShepherdError

FORMATS = ('.gif', '.mp4')
SAMPLE = 1.0               # s of sim time between the states kept for trails
TITLE_WIDTH = 60           # characters per title line
FRAME_STEP = 5.0           # s of sim time between frames
FPS = 20.0                 # frames per second of the animation
TRAIL = 20.0               # s of sim time of the trails


@dataclass
class Frame:
    """One world state, as numpy arrays (SI units)."""

    tick: int
    time: float            # s
    pos: np.ndarray        # (N, 2) m, shepherds first
    theta: np.ndarray      # (N,) rad
    n_shepherds: int
    reading: np.ndarray    # (m,) per shepherd
    goal: tuple            # (x, y) m
    goal_radius: float
    region_radius: float


def frame_of(msg) -> Frame:
    """Convert a shepherd_msgs/WorldState message into a Frame."""
    kind = np.asarray(msg.kind, dtype=np.uint8)
    return Frame(int(msg.tick), float(msg.sim_time),
                 np.column_stack([np.asarray(msg.x, float), np.asarray(msg.y, float)]),
                 np.asarray(msg.theta, float), int((kind == 0).sum()),
                 np.asarray(msg.reading, dtype=np.uint8), (float(msg.goal_x), float(msg.goal_y)),
                 float(msg.goal_radius), float(msg.goal_region_radius))


def add_animation_arguments(group, *, output: bool = True) -> None:
    """--frame-step, --fps, --trail (and --animate); `AnimationOptions.from_args` reads them."""
    if output:
        group.add_argument('--animate', default=None, metavar='FILE.gif|FILE.mp4',
                           help='write an animation of the trial')
    group.add_argument('--frame-step', type=float, default=None, metavar='S',
                       help=f'animation: simulated seconds between frames (default: '
                            f'{FRAME_STEP:g})')
    group.add_argument('--fps', type=float, default=None,
                       help=f'animation: frames per second (default: {FPS:g})')
    group.add_argument('--trail', type=float, default=None, metavar='S',
                       help=f'animation: trail length, simulated seconds (default: {TRAIL:g}; '
                            '0: none)')


@dataclass(frozen=True)
class AnimationOptions:
    """An animation's file and its --frame-step, --fps and --trail, checked once."""

    path: str
    frame_step: float = FRAME_STEP
    fps: float = FPS
    trail: float = TRAIL

    @classmethod
    def from_args(cls, args, path) -> 'AnimationOptions | None':
        """None without `path`; the defaults where the command line left options out."""
        if not path:
            return None
        given = {name: getattr(args, name) for name in ('frame_step', 'fps', 'trail')}
        opts = cls(str(path), **{k: v for k, v in given.items() if v is not None})
        check_arguments(opts.path, opts.frame_step, opts.fps, opts.trail)
        return opts


def check_arguments(path, frame_step: float, fps: float, trail: float) -> None:
    """One-line errors for a bad animation file name or option, before anything runs."""
    if Path(path).suffix.lower() not in FORMATS:
        raise ConfigError(f'animation {str(path)!r}: the file name must end in .gif or .mp4')
    if not frame_step > 0 or not fps > 0:
        raise ConfigError(f'--frame-step {frame_step:g} and --fps {fps:g} must be > 0')
    if not trail >= 0:
        raise ConfigError(f'--trail {trail:g} must be >= 0')
    if Path(path).suffix.lower() == '.mp4':
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ConfigError(f'{path}: MP4 needs the imageio-ffmpeg package; write a .gif') \
                from None


def sampler(period: float = SAMPLE):
    """keep(sim_time) -> bool: True once per `period` s of sim time (the first state too)."""
    due = [0.0]

    def keep(t: float) -> bool:
        if t + 1e-9 >= due[0]:
            due[0] = (np.floor(t / period + 1e-9) + 1) * period
            return True
        return False
    return keep


def keep_ticks(opts: AnimationOptions | None, scenario):
    """For `shepherd run`: tick -> keep its world_state for --animate."""
    if opts is None:
        return lambda tick: False
    every = max(1, int(round(min(SAMPLE, opts.frame_step) / scenario.world.control_period)))
    return lambda tick: tick % every == 0 or tick == scenario.ticks


def frames_from_bag(path, topic: str | None = None, period: float = SAMPLE) -> list[Frame]:
    """Read the world states of a bag, one per `period` s of sim time (and the last one)."""
    from .reader import bag_info, deserialize, iter_messages
    info = bag_info(path)
    topics = [t for t, i in info.topics.items() if i.msgtype.endswith('/WorldState')
              and (topic is None or t == topic)]
    if not topics:
        raise ShepherdError(f'{path}: no shepherd_msgs/WorldState messages'
                            + (f' on {topic}' if topic else '') + ' to animate')
    if len(topics) > 1:
        raise ShepherdError(f'{path}: world states on {", ".join(sorted(topics))}; choose one '
                            'with --topic')
    keep, frames, last = sampler(period), [], None
    for m in iter_messages(path, topics):
        msg = deserialize(m)
        if keep(msg.sim_time):
            frames.append(frame_of(msg))
            last = None
        else:
            last = msg
    if last is not None:
        frames.append(frame_of(last))
    return frames


def write(frames: list[Frame], path, *, frame_step: float = FRAME_STEP, fps: float = FPS,
          trail: float = TRAIL, title: str | None = None, robot_radius: float = paper.r,
          progress: bool = True, dpi: int = 80) -> int:
    """Draw the frames every `frame_step` s of sim time into a GIF or MP4; return the count."""
    import imageio.v2 as imageio
    from tqdm import tqdm

    from ..analysis.figures import style
    check_arguments(path, frame_step, fps, trail)
    if not frames:
        raise ShepherdError('no world_state message to animate')
    frames = sorted(frames, key=lambda f: f.tick)
    times = np.array([f.time for f in frames])
    shown = [i for i, keep in enumerate(_every(times, frame_step)) if keep]
    plt = style.pyplot()
    limits = style.scene_limits([f.pos for f in frames], [f.goal for f in frames],
                                frames[0].region_radius)
    fig, ax = plt.subplots(figsize=(4.2, 4.6), dpi=dpi)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if path.suffix.lower() == '.mp4':
            writer = imageio.get_writer(str(path), fps=fps, macro_block_size=1)
        else:
            writer = imageio.get_writer(str(path), mode='I', duration=1000.0 / fps, loop=0)
    except (ValueError, RuntimeError, OSError) as exc:
        raise ShepherdError(f'cannot write {str(path)!r}: {_one_line(exc)}') from None
    try:
        for i in tqdm(shown, desc=f'encoding {path.name}', unit='frame', file=sys.stderr,
                      disable=not progress, leave=False, dynamic_ncols=True):
            _draw(ax, frames, times, i, trail, limits, robot_radius, title)
            fig.canvas.draw()
            writer.append_data(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    except (ValueError, RuntimeError, OSError) as exc:
        raise ShepherdError(f'cannot write {str(path)!r}: {_one_line(exc)}') from None
    finally:
        writer.close()
        plt.close(fig)
    return len(shown)


def _every(times, step):
    """Mask of the frames nearest to 0, step, 2 step, ... and of the last frame."""
    keep = np.zeros(len(times), bool)
    for t in np.arange(times[0], times[-1] + 1e-9, step):
        keep[int(np.argmin(np.abs(times - t)))] = True
    keep[-1] = True
    return keep


def _draw(ax, frames, times, i, trail, limits, robot_radius, title):
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch

    from ..analysis.figures import style
    f = frames[i]
    m = f.n_shepherds
    colours = [style.READING_COLOURS[int(r) % len(style.READING_COLOURS)] for r in f.reading]
    colours += [style.SHEEP_COLOUR] * (len(f.pos) - m)
    ax.clear()
    if trail > 0:
        past = [k for k in range(i + 1) if times[k] >= f.time - trail - 1e-9]
        if len(past) > 1:
            path = np.stack([frames[k].pos for k in past], axis=1)      # (N, K, 2)
            kinds = [style.SHEPHERD_COLOUR] * m + [style.SHEEP_COLOUR] * (len(f.pos) - m)
            ax.add_collection(LineCollection(path, colors=kinds, linewidths=0.6, alpha=0.45))
    style.draw_scene(ax, f.pos, f.theta, m, f.goal, f.goal_radius, f.region_radius,
                     robot_radius, limits=limits, colours=colours)
    head = textwrap.fill(title, TITLE_WIDTH) + '\n' if title else ''
    ax.set_title(f'{head}t = {f.time:6.0f} s', fontsize=8)
    names = paper.READING_NAMES[:max(4, int(f.reading.max()) + 1 if len(f.reading) else 4)]
    handles = [Patch(facecolor=style.READING_COLOURS[k], edgecolor='k',
                     label=style.READING_LABELS[k]) for k in range(len(names))]
    ax.legend(handles=handles, title='shepherd sees', loc='upper center', fontsize=6,
              title_fontsize=6, ncol=len(handles), bbox_to_anchor=(0.5, 0.0), frameon=False,
              handlelength=1.0, columnspacing=0.8)
    ax.figure.subplots_adjust(left=0.03, right=0.97, top=0.87, bottom=0.1)


def _one_line(exc) -> str:
    return ' '.join(str(exc).split())[:200] or type(exc).__name__


def from_run(opts: AnimationOptions, states: dict, scenario, result, label: str,
             seed: int) -> None:
    """`shepherd run --animate`: the kept world states of the trial, into opts.path.

    `label` names the controller in the title.
    """
    if not states:
        raise ShepherdError('no world_state message was received; no animation drawn')
    frames = [frame_of(states[t]) for t in sorted(states)]
    trial = result.trial
    title = (f'{label}: {scenario.n_shepherds} shepherds, {scenario.n_sheep} sheep, '
             f'seed {seed} ({100 * trial.success_rate:.0f} % in the goal region at the end)')
    count = write(frames, opts.path, frame_step=opts.frame_step, fps=opts.fps,
                  trail=opts.trail, title=title, robot_radius=scenario.world.robot_radius)
    print(f'animation: {opts.path} ({count} frames)')
