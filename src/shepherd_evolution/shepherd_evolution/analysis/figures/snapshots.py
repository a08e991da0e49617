"""Snapshot sequences of one trial (Figs. 3 and 8, dynamic goal): data, CSV, PNG, animation."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from shepherd_sim.errors import ConfigError

from . import common
from .options import FigureOptions

FRAME_SECONDS = 1.0        # frames are recorded every second of simulated time
DEFAULT_TIMES = '0,100,300,600,1000,1500'
TRACE_COLUMNS = ['time_s', 'in_goal_fraction', 'centroid_distance_m', 'spread_m', 'goal_x_m',
                 'goal_y_m']


@dataclass(frozen=True)
class SnapshotOptions(FigureOptions):
    """The options of a snapshot figure (3, 8, dynamic goal): the trial and its animation."""

    DESTS = {'anim_format': 'format'}

    trial: int = 0
    times: str | None = None
    animate: bool = False
    anim_format: str = 'gif'
    frame_step: float | None = None
    fps: float = 20.0


def add_snapshot_arguments(parser):
    parser.add_argument('--trial', type=int, default=0,
                        help='index of the trial shown, among the seeds of --seed (default: 0)')
    parser.add_argument('--times', default=None, metavar='T1,T2,...',
                        help=f'snapshot times in s (default: {DEFAULT_TIMES}, clipped to the '
                             'trial; --quick: 6 evenly spaced)')
    parser.add_argument('--animate', action='store_true',
                        help='also write an animation of the trial')
    parser.add_argument('--format', choices=('gif', 'mp4'), default='gif',
                        help='animation format (mp4 needs imageio-ffmpeg; default: gif)')
    parser.add_argument('--frame-step', type=float, default=None, metavar='S',
                        help='simulated seconds between animation frames (default: 5; '
                             '--quick: 25)')
    parser.add_argument('--fps', type=float, default=20.0, help='animation frames per second')


def frame_every(scn) -> int:
    every = max(1, int(round(FRAME_SECONDS / scn.world.control_period)))
    return every


def frame_times(scn, n_frames: int) -> np.ndarray:
    ticks = np.minimum(np.arange(n_frames) * frame_every(scn), scn.ticks)
    return ticks * scn.world.control_period


def goal_positions(scn, times) -> np.ndarray:
    from shepherd_sim import kernels
    P = kernels.kernel_params(scn)
    return np.array([kernels.goal_at(float(t), P) for t in times], float).reshape(-1, 2)


def snapshot_times(opts: SnapshotOptions, scn) -> list[float]:
    if opts.times is None and opts.quick:
        return [float(t) for t in np.linspace(0.0, scn.duration, 6)]
    times = common.grid(opts.times, [float(t) for t in DEFAULT_TIMES.split(',')], float,
                        '--times')
    if any(t < 0 for t in times):
        raise ConfigError(f'--times must be >= 0, got {opts.times}')
    clipped = sorted({min(t, scn.duration) for t in times})
    return clipped


def record(opts: SnapshotOptions, name: str, scn, controller, key: str):
    """Frames of trial --trial (cached), as (times (F,), frames (F, N, 3), goals (F, 2))."""
    from shepherd_sim.seeding import trial_seeds
    from ..sweep import Cell, Sweep
    if opts.trial < 0:
        raise ConfigError(f'--trial={opts.trial} must be >= 0')
    seed = trial_seeds(opts.seed, opts.trial + 1)[opts.trial:]
    sw = Sweep(name, common.cache_dir(opts), seeds=seed, engine_name=opts.engine,
               jobs=opts.jobs, engine=common.engine(opts), progress=opts.progress)
    cell = Cell(key=f'{key}/trial={opts.trial}', scenario=scn,
                controller=tuple(controller.values), frame_every=frame_every(scn),
                meta={'trial': opts.trial, 'seed': int(seed[0])})
    res = sw.run([cell])[cell.key]
    frames = res.frames[0]
    times = frame_times(scn, len(frames))
    return times, frames, goal_positions(scn, times), res


def trace_rows(scn, times, frames, goals) -> list[dict]:
    """Per-frame flock measures: fraction in the goal region, centroid distance, spread."""
    m = scn.n_shepherds
    sheep = frames[:, m:, :2]
    d = np.linalg.norm(sheep - goals[:, None, :], axis=2)
    centroid = sheep.mean(axis=1)
    spread = np.sqrt(((sheep - centroid[:, None, :]) ** 2).sum(axis=2).mean(axis=1))
    frac = (d <= scn.goal_region_radius).mean(axis=1)
    cdist = np.linalg.norm(centroid - goals, axis=1)
    return [dict(zip(TRACE_COLUMNS, map(float, row)))
            for row in zip(times, frac, cdist, spread, goals[:, 0], goals[:, 1])]


def time_to_fraction(rows: list[dict], fraction: float = 0.9) -> float:
    """Return the first time with `fraction` of the sheep in the goal region (nan: never)."""
    for row in rows:
        if float(row['in_goal_fraction']) >= fraction - 1e-9:
            return float(row['time_s'])
    return float('nan')


def pick(times, frames, goals, wanted) -> list:
    """(t, pos, theta, goal) at the recorded frames nearest to the wanted times."""
    out = []
    for t in wanted:
        i = int(np.argmin(np.abs(times - t)))
        out.append((float(times[i]), frames[i, :, :2], frames[i, :, 2], goals[i]))
    return out


def draw(opts: SnapshotOptions, scn, times, frames, goals, png, title, trace=False):
    from . import style
    snaps = pick(times, frames, goals, snapshot_times(opts, scn))
    goal_trace = np.column_stack([times, goals]) if trace else None
    style.draw_snapshots(snaps, scn.n_shepherds, scn.goal_radius, scn.goal_region_radius,
                         scn.world.robot_radius, png, title=title, goal_trace=goal_trace)


def check_animation_args(opts: SnapshotOptions) -> None:
    """Reject bad animation options before any simulation runs."""
    if not opts.animate:
        return
    if (opts.frame_step is not None and opts.frame_step <= 0) or opts.fps <= 0:
        raise ConfigError('--frame-step and --fps must be > 0')
    if opts.anim_format == 'mp4':
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ConfigError('--format mp4 needs the imageio-ffmpeg package; use --format gif')


def write_animation(opts: SnapshotOptions, scn, times, frames, goals, path, title):
    from . import style
    check_animation_args(opts)
    step = opts.frame_step if opts.frame_step is not None else (25.0 if opts.quick else 5.0)
    wanted = np.arange(0.0, times[-1] + 1e-9, step)
    if wanted[-1] < times[-1]:
        wanted = np.append(wanted, times[-1])
    style.animate(pick(times, frames, goals, wanted), scn.n_shepherds, scn.goal_radius,
                  scn.goal_region_radius, scn.world.robot_radius, path, fps=opts.fps,
                  title=title)


def run_figure(opts: SnapshotOptions, figure: str, default_sheep: int) -> int:
    """Run `shepherd figure 3|8`: record, CSV, PNG, optional animation."""
    import time
    t0 = time.perf_counter()
    n_trials = common.trials(opts)
    check_animation_args(opts)
    ctrl = common.controller(opts)
    if opts.scenario.sheep is None:
        opts = replace(opts, scenario=opts.scenario.replace(sheep=default_sheep))
    scn = common.scenario(opts, ctrl.sensor_states)
    out = common.out_dir(opts)
    name = f'fig{figure}'
    times, frames, goals, res = record(opts, name, scn, ctrl, f'{ctrl.name or "controller"}')
    rows = trace_rows(scn, times, frames, goals)
    stem = out / f'fig_{figure}'
    common.write_csv(stem.with_suffix('.csv'), rows, TRACE_COLUMNS)
    success = float(res.success[0])
    t90 = time_to_fraction(rows)
    title = (f'{ctrl.name or "controller"}: m = {scn.n_shepherds}, n = {scn.n_sheep}, '
             f'success {100 * success:.0f} %')
    draw(opts, scn, times, frames, goals, stem.with_suffix('.png'), title)
    extra = f'trial {opts.trial}: success {100 * success:.1f} %, 90 % in the goal region ' + \
        ('never' if np.isnan(t90) else f'at {t90:g} s')
    if n_trials > 1:
        sw = common.sweep(opts, name, n_trials)
        from ..sweep import Cell
        cell = Cell(key=f'{ctrl.name or "controller"}/stats', scenario=scn,
                    controller=tuple(ctrl.values))
        stats = sw.run([cell])[cell.key]
        extra += f'; {n_trials} trials: {100 * stats.mean:.1f} % +- {100 * stats.std:.1f} %'
    if opts.animate:
        anim = stem.with_suffix('.' + opts.anim_format)
        write_animation(opts, scn, times, frames, goals, anim, title)
        print(f'wrote {anim}')
    common.done(stem.with_suffix('.png'), t0, extra)
    return 0
