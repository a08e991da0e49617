"""Why Table 1 stops herding with 15 or more shepherds: the ring, its drift, the goal seen.

For every m of the grid (default 10..20) and every flock size (default n = 20 and a single
sheep), traced trials of the longest deadline measure, per trial over its herding window
(from --settle s until the flock's centroid enters the goal region, else the end):

* ring radius: the shepherds' mean distance from the flock centroid (m, mean over the window);
* drift: how fast the centroid approaches the goal (cm/s, net over the window);
* goal visibility while pointing: of the shepherd-frames in the window whose sensor cone holds
  the goal disc (occlusion ignored), the fraction whose reading shows the goal;

and success (fraction of the sheep in the goal region) at every deadline. With the
diagnostics on (default), the same for two variants of the controller, neither of them the
paper's: its goal row straightened (vr3 = vl3), and a goal sensor that sees the goal through
robots (the 6-state sensor of Eq. 8 with the goal row for 'sheep and goal' and 'shepherd and
goal', so a goal in the cone always gives the goal row).
"""
from __future__ import annotations

from dataclasses import dataclass

DESCRIPTION = ('the m >= 15 collapse measured: ring radius, drift to the goal, goal visibility '
               'and success vs m (traced trials)')
OUT = 'scaling_mechanism'
SHEPHERDS = tuple(range(10, 21))
SHEEP = (20, 1)
SETTLE_S = 200.0          # the cage has formed by then at m = 10..15 (flock spread settled)
DIAGNOSTIC = 'goal row straightened (diagnostic)'
SEE_THROUGH = 'goal seen through robots (diagnostic)'
SUMMARY = ['ring_radius_m', 'ring_radius_sem', 'drift_cm_s', 'drift_sem', 'goal_visibility',
           'pointing_fraction', 'spread_m', 'window_s', 'arrived_fraction']


def add_arguments(parser):
    from .trace_run import add_trace_arguments
    add_trace_arguments(parser, trials=40, quick_trials=4, deadlines='1500,3000',
                        frame_seconds=1.0, out=OUT)
    parser.add_argument('--grid-m', default=','.join(map(str, SHEPHERDS)), metavar='M,...',
                        help='numbers of shepherds (default: 10..20)')
    parser.add_argument('--grid-n', default=','.join(map(str, SHEEP)), metavar='N,...',
                        help='numbers of sheep (default: 20,1)')
    parser.add_argument('--settle', type=float, default=SETTLE_S, metavar='S',
                        help=f'start of the herding window, s (default: {SETTLE_S:g})')
    parser.add_argument('--no-diagnostic', action='store_true',
                        help='leave out the two diagnostic variants')


@dataclass(frozen=True)
class MechanismOptions:
    """The options of `shepherd figure scaling_mechanism`, parsed once."""

    run: object               # TraceRunOptions
    shepherds: tuple[int, ...]
    sheep: tuple[int, ...]
    settle: float
    diagnostic: bool

    @classmethod
    def from_args(cls, args) -> 'MechanismOptions':
        from shepherd_sim.errors import ConfigError
        from .trace_run import number_list, TraceRunOptions
        run = TraceRunOptions.from_args(args)
        shepherds = number_list(args.grid_m, '--grid-m', int)
        sheep = number_list(args.grid_n, '--grid-n', int)
        for name, vals in (('--grid-m', shepherds), ('--grid-n', sheep)):
            if min(vals) < 1:
                raise ConfigError(f'{name}: {min(vals)} must be >= 1')
        if not 0 <= args.settle < run.duration:
            raise ConfigError(f'--settle={args.settle:g} must lie within 0..{run.duration:g} '
                              '(the longest deadline)')
        return cls(run, shepherds, sheep, float(args.settle), not args.no_diagnostic)


def columns(deadlines) -> list[str]:
    cols = ['controller', 'n_sheep', 'n_shepherds', 'trials']
    for d in deadlines:
        cols += [f'success_{d:g}s_mean', f'success_{d:g}s_sem']
    return cols + SUMMARY


def straightened(values) -> tuple:
    """Return the controller with its goal row (reading I = 3) driving straight: vr3 = vl3."""
    v = [float(x) for x in values]
    v[7] = v[6]
    return tuple(v)


def arc_radius(vl: float, vr: float, axle: float) -> float:
    """Radius (m) of the circle a robot drives with wheel speeds vl, vr (inf: straight)."""
    return float('inf') if vl == vr else axle / 2 * abs((vl + vr) / (vl - vr))


def seen_through(values) -> tuple:
    """Return 6-state wheel speeds that drive the goal row whenever the goal is in the cone."""
    v = tuple(float(x) for x in values[:8])
    return v + v[6:8] + v[6:8]


def series(opts: MechanismOptions, ctrl):
    """(label, wheel speeds, n, sensor states) of every curve."""
    from shepherd_sim.errors import ConfigError
    name = ctrl.name or 'controller'
    out = [(name, tuple(ctrl.values), n, ctrl.sensor_states) for n in opts.sheep]
    if opts.diagnostic:
        if ctrl.sensor_states != 4:
            raise ConfigError(f'the diagnostics vary a 4-state controller; {name!r} has '
                              f'{ctrl.sensor_states} states (pass --no-diagnostic)')
        out.append((f'{name}, {DIAGNOSTIC}', straightened(ctrl.values), opts.sheep[0], 4))
        out.append((f'{name}, {SEE_THROUGH}', seen_through(ctrl.values), opts.sheep[0], 6))
    return out


def cells(opts: MechanismOptions, ctrl):
    from shepherd_sim.config import ScenarioConfig
    from ..sweep import Cell
    out = []
    for label, values, n, states in series(opts, ctrl):
        for m in opts.shepherds:
            scn = ScenarioConfig(n_shepherds=m, n_sheep=n, duration=opts.run.duration,
                                 sensor_states=states)
            out.append(Cell(key=f'{label}/n={n}/m={m}', scenario=scn, controller=values,
                            frame_every=opts.run.frame_every(scn),
                            meta={'controller': label, 'n_sheep': n, 'n_shepherds': m}))
    return out


def row(opts: MechanismOptions, cell, res) -> dict:
    """One CSV row of a traced cell."""
    import numpy as np
    from .. import traces as tr
    scn = cell.scenario
    times = tr.frame_times(scn, cell.frame_every, res.frames.shape[1])
    sums = [tr.trial_summary(t, times, opts.settle, scn.goal_region_radius)
            for t in res.frames]
    out = {**cell.meta, 'trials': res.trials}
    for d in opts.run.deadlines:
        mean, sem = tr.mean_sem([tr.success_at(t, times, d, scn.n_sheep) for t in res.frames])
        out[f'success_{d:g}s_mean'], out[f'success_{d:g}s_sem'] = mean, sem
    out['ring_radius_m'], out['ring_radius_sem'] = tr.mean_sem([s.ring_radius for s in sums])
    drift, sem = tr.mean_sem([s.drift for s in sums])
    out['drift_cm_s'], out['drift_sem'] = 100 * drift, 100 * sem
    pointing = sum(s.pointing for s in sums)
    shepherd_frames = scn.n_shepherds * sum(
        int(round((s.end_s - s.start_s) / opts.run.frame_seconds)) + 1 for s in sums
        if s.end_s > s.start_s)
    out['goal_visibility'] = sum(s.seeing for s in sums) / pointing if pointing else np.nan
    out['pointing_fraction'] = pointing / shepherd_frames if shepherd_frames else np.nan
    out['spread_m'] = tr.mean_sem([s.spread for s in sums])[0]
    out['window_s'] = float(np.mean([s.end_s - s.start_s for s in sums]))
    out['arrived_fraction'] = float(np.mean([s.arrived for s in sums]))
    return out


def measure(opts: MechanismOptions):
    """Rows of the CSV (one per curve and m) and the controller; simulates what is not cached."""
    ctrl = opts.run.load_controller()
    todo = cells(opts, ctrl)
    res = opts.run.sweep('scaling_mechanism').run(todo)
    return [row(opts, c, res[c.key]) for c in todo], ctrl


def run(args) -> int:
    import time
    from shepherd_sim import paper
    from . import common
    t0 = time.perf_counter()
    opts = MechanismOptions.from_args(args)
    rows, ctrl = measure(opts)
    out = opts.run.out
    common.write_csv(out / 'scaling_mechanism.csv', rows, columns(opts.run.deadlines))
    arcs = {'nothing seen': arc_radius(ctrl.values[0], ctrl.values[1], paper.AXLE),
            'goal seen': arc_radius(ctrl.values[6], ctrl.values[7], paper.AXLE)}
    for what, r in arcs.items():
        print(f'{ctrl.name or "controller"}: arc radius with {what}: {r:.3f} m')
    plot(opts, rows, arcs, out / 'scaling_mechanism.png')
    for r in rows:
        succ = ', '.join(f'{100 * r[f"success_{d:g}s_mean"]:5.1f} % at {d:g} s'
                         for d in opts.run.deadlines)
        print(f'{r["controller"]:>40s} n={r["n_sheep"]:3d} m={r["n_shepherds"]:3d}: {succ}; '
              f'ring {r["ring_radius_m"]:.2f} m, drift {r["drift_cm_s"]:.3f} cm/s, '
              f'goal seen {100 * r["goal_visibility"]:.1f} % while pointing')
    common.done(out / 'scaling_mechanism.png', t0)
    return 0


def plot(opts: MechanismOptions, rows, arcs, path) -> None:
    import math
    from . import style
    plt = style.pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(7.2, 5.6))
    labels = list(dict.fromkeys((r['controller'], r['n_sheep']) for r in rows))
    colours = ('black', 'tab:red', 'tab:purple', 'tab:orange', 'tab:cyan')
    dashes = ('--', '-', ':', '-.')
    for k, (label, n) in enumerate(labels):
        pts = [r for r in rows if (r['controller'], r['n_sheep']) == (label, n)]
        m = [r['n_shepherds'] for r in pts]
        c = colours[k % len(colours)]
        name = f'{label}, n = {n}'
        for j, d in enumerate(opts.run.deadlines):
            axes[0, 0].plot(m, [100 * r[f'success_{d:g}s_mean'] for r in pts], marker='o',
                            ms=3, color=c, ls=dashes[j % len(dashes)],
                            label=f'{name}, at {d:g} s')
        axes[0, 1].plot(m, [r['ring_radius_m'] for r in pts], marker='o', ms=3, color=c,
                        label=name)
        axes[1, 0].plot(m, [r['drift_cm_s'] for r in pts], marker='o', ms=3, color=c,
                        label=name)
        axes[1, 1].plot(m, [100 * r['goal_visibility'] for r in pts], marker='o', ms=3,
                        color=c, label=name)
    for what, r in arcs.items():
        if math.isfinite(r):
            axes[0, 1].axhline(r, color='0.6', lw=0.8, ls=':')
            axes[0, 1].annotate(f'arc, {what}: {r:.2f} m', (0.02, r), xycoords=('axes fraction',
                                'data'), va='bottom', fontsize=7, color='0.4')
    axes[0, 0].set_ylabel('success (%)')
    axes[0, 0].set_ylim(-3, 103)
    axes[0, 1].set_ylabel('ring radius (m)')
    axes[0, 1].set_ylim(bottom=0)
    axes[1, 0].set_ylabel('drift to the goal (cm/s)')
    axes[1, 0].set_yscale('symlog', linthresh=0.05)
    axes[1, 1].set_ylabel('goal seen while pointing at it (%)')
    axes[1, 1].set_ylim(-3, 103)
    for ax in axes.flat:
        ax.set_xlabel('shepherds m')
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc='upper center', bbox_to_anchor=(0.5, 0.0), ncol=2)
    fig.suptitle(f'{opts.run.trials} traced trials per point; window from {opts.settle:g} s '
                 'to the flock entering the goal region')
    fig.tight_layout()
    style.save(fig, path)
