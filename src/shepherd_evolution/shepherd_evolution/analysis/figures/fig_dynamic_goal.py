"""Dynamic goal: the goal moves along a line or a circle; success rate and snapshots."""
from __future__ import annotations

from dataclasses import dataclass

from .snapshots import SnapshotOptions

DESCRIPTION = 'Dynamic goal: success rate and snapshots with the goal moving on a line or circle'
MOTIONS = ('static', 'line', 'circle')
SPEED = 0.002          # m/s: 3 m over a 1500 s trial, a fraction of the flock's drift speed
HEADING = 1.5707963267948966   # rad: the line runs across the approach direction (+y)
PATH_RADIUS = 1.0      # m
COLUMNS = ['motion', 'goal_speed_m_s', 'goal_heading_rad', 'goal_path_radius_m', 'trials',
           'success_mean', 'success_std', 'fitness_mean', 'fitness_std']


@dataclass(frozen=True)
class Options(SnapshotOptions):
    """The options of `shepherd figure dynamic_goal`."""

    motions: str = ','.join(MOTIONS)
    goal_speed: float = SPEED
    goal_heading: float = HEADING
    path_radius: float = PATH_RADIUS


def add_arguments(parser):
    from . import common, snapshots
    common.add_common_arguments(parser, trials=100, quick_trials=4, controller='table1')
    parser.add_argument('--motions', default=','.join(MOTIONS), metavar='M,...',
                        help=f'goal paths, one row each: static, line, circle (default: '
                             f'{",".join(MOTIONS)})')
    parser.add_argument('--goal-speed', type=float, default=SPEED, metavar='M_PER_S',
                        help=f'speed of the goal along its path in m/s (default: {SPEED})')
    parser.add_argument('--goal-heading', type=float, default=HEADING, metavar='RAD',
                        help='direction of the line path in rad (default: pi/2)')
    parser.add_argument('--path-radius', type=float, default=PATH_RADIUS, metavar='M',
                        help=f'radius of the circle path in m (default: {PATH_RADIUS})')
    snapshots.add_snapshot_arguments(parser)


def scenario_for(scn, motion, opts):
    if motion == 'static':
        return scn.replace(goal_motion='static', goal_speed=0.0)
    return scn.replace(goal_motion=motion, goal_speed=opts.goal_speed,
                       goal_heading=opts.goal_heading, goal_path_radius=opts.path_radius)


def run(opts: Options) -> int:
    import time

    import numpy as np
    from shepherd_sim.errors import ConfigError

    from . import common, snapshots, style
    from ..sweep import Cell
    t0 = time.perf_counter()
    n = common.trials(opts)
    snapshots.check_animation_args(opts)
    ctrl = common.controller(opts)
    base = common.scenario(opts, ctrl.sensor_states)
    motions = common.grid(opts.motions, MOTIONS, str, '--motions')
    bad = [m for m in motions if m not in MOTIONS]
    if bad:
        raise ConfigError(f'--motions: {bad[0]!r} is not one of {", ".join(MOTIONS)}')
    scns = {m: scenario_for(base, m, opts) for m in motions}
    tag = ctrl.name or 'controller'
    cells = [Cell(key=f'{tag}/{m}', scenario=s, controller=tuple(ctrl.values),
                  meta={'motion': m, 'goal_speed_m_s': s.goal_speed,
                        'goal_heading_rad': s.goal_heading,
                        'goal_path_radius_m': s.goal_path_radius})
             for m, s in scns.items()]
    res = common.sweep(opts, 'dynamic_goal', n).run(cells)
    rows = [r.row() for r in res.values()]
    out = common.out_dir(opts)
    common.write_csv(out / 'fig_dynamic_goal.csv', rows, COLUMNS)

    seqs = []
    for m, s in scns.items():
        times, frames, goals, _ = snapshots.record(opts, 'dynamic_goal', s, ctrl,
                                                   f'{tag}/{m}/frames')
        snaps = snapshots.pick(times, frames, goals, snapshots.snapshot_times(opts, s))
        trace = np.column_stack([times, goals]) if m != 'static' else None
        seqs.append((f'{m}: {100 * res[f"{tag}/{m}"].mean:.0f} %', snaps, trace))
        if opts.animate:
            anim = out / f'fig_dynamic_goal_{m}.{opts.anim_format}'
            snapshots.write_animation(opts, s, times, frames, goals, anim, f'{tag}, {m} goal')
            print(f'wrote {anim}')
    style.draw_snapshot_rows(seqs, base.n_shepherds, base.goal_radius, base.goal_region_radius,
                             base.world.robot_radius, out / 'fig_dynamic_goal.png',
                             title=f'{tag}, m = {base.n_shepherds}, n = {base.n_sheep}: mean '
                                   f'success over {n} trials, goal speed {opts.goal_speed:g} m/s')
    summary = ', '.join(f'{r["motion"]} {100 * r["success_mean"]:.1f} %' for r in rows)
    common.done(out / 'fig_dynamic_goal.png', t0, f'(success: {summary})')
    return 0
