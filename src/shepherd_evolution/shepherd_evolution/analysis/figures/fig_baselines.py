"""Baselines: the computation-free controllers beside Strömbom's computing dogs (issue 21).

Success rate and median time to deliver over m x n (baselines_grid.csv/.png), robustness at
one (m, n) (baselines_robustness.csv/.png) and what each shepherd needs per control step
(baselines_needs.csv); baselines_summary.md holds the tables of docs/BASELINES.md. Cells
are cached (resumable); the headline point and the grid's corners run first.
analysis/baselines.py holds the cells and the definitions.
"""
from __future__ import annotations

from dataclasses import dataclass

from .options import FigureOptions

DESCRIPTION = ("baselines: Table 1 and the extended controller vs Strömbom's dog and its "
               'multi-dog variant (success, time to deliver, robustness, needs)')
QUICK_M = (1, 10)
QUICK_N = (10, 20)
QUICK_LEVELS = (0.0, 0.3, 0.6)
QUICK_SIGMAS = (0.0, 5.0)
QUICK_RANGES = (float('inf'), 0.5)


@dataclass(frozen=True)
class Options(FigureOptions):
    """The options of `shepherd figure baselines`."""

    controllers: str = ''
    grid_m: str | None = None
    grid_n: str | None = None
    levels: str | None = None
    sigmas: str | None = None
    ranges: str | None = None
    part: str = 'all'
    cached_only: bool = False


def add_arguments(parser):
    from .. import baselines as b
    from . import common
    common.add_common_arguments(parser, trials=100, quick_trials=4, controller=None)
    parser.add_argument('--controllers', default=','.join(b.CONTROLLERS), metavar='NAME,...',
                        help=f'presets compared (default: {",".join(b.CONTROLLERS)})')
    parser.add_argument('--grid-m', default=None, metavar='M1,M2,...',
                        help=f'shepherds m of the grid (default: {",".join(map(str, b.GRID_M))};'
                             f' --quick: {",".join(map(str, QUICK_M))})')
    parser.add_argument('--grid-n', default=None, metavar='N1,N2,...',
                        help=f'sheep n of the grid (default: {",".join(map(str, b.GRID_N))}; '
                             f'--quick: {",".join(map(str, QUICK_N))})')
    parser.add_argument('--levels', default=None, metavar='P1,...',
                        help='false-negative noise p of the table controllers (default: 0, 0.1,'
                             ' ..., 1)')
    parser.add_argument('--sigmas', default=None, metavar='CM1,...',
                        help='position noise sigma of the dogs, cm (default: '
                             f'{",".join(f"{s:g}" for s in b.SIGMAS_CM)})')
    parser.add_argument('--ranges', default=None, metavar='M1,...',
                        help='sensing radius of the dogs, m (default: '
                             f'{",".join(f"{r:g}" for r in b.RANGES_M)})')
    parser.add_argument('--part', choices=('all', 'grid', 'robustness'), default='all',
                        help='run the grid, the robustness study or both (default: all)')
    parser.add_argument('--cached-only', action='store_true',
                        help='simulate nothing: tables and plots of the cached cells, the '
                             'missing ones listed (and left empty)')


def _options(opts: Options):
    import math

    from shepherd_sim import paper
    from shepherd_sim.errors import ConfigError

    from .. import baselines as b
    from . import common
    common.forbid(opts, 'baselines', ('--noise', '--noise-on', '--sensor'))
    names = common.grid(opts.controllers, b.CONTROLLERS, str, '--controllers')
    ms = common.grid(opts.grid_m, QUICK_M if opts.quick else b.GRID_M, int, '--grid-m')
    ns = common.grid(opts.grid_n, QUICK_N if opts.quick else b.GRID_N, int, '--grid-n')
    if min(ms) < 1 or min(ns) < 1:
        raise ConfigError(f'--grid-m and --grid-n must be >= 1, got {ms} and {ns}')
    levels = common.grid(opts.levels, QUICK_LEVELS if opts.quick else paper.NOISE_LEVELS,
                         float, '--levels')
    if any(not 0 <= p <= 1 for p in levels):
        raise ConfigError(f'--levels must lie within 0..1, got {opts.levels}')
    sigmas = common.grid(opts.sigmas, QUICK_SIGMAS if opts.quick else b.SIGMAS_CM, float,
                         '--sigmas')
    if any(not 0 <= s < math.inf for s in sigmas):
        raise ConfigError(f'--sigmas must be >= 0 cm, got {opts.sigmas}')
    ranges = common.grid(opts.ranges, QUICK_RANGES if opts.quick else b.RANGES_M, float,
                         '--ranges')
    if any(not r > 0 for r in ranges):
        raise ConfigError(f'--ranges must be > 0 m, got {opts.ranges}')
    return names, ms, ns, levels, sigmas, ranges


def run(opts: Options) -> int:
    import time

    from .. import baselines as b
    from . import common
    t0 = time.perf_counter()
    n_trials = common.trials(opts)
    names, ms, ns, levels, sigmas, ranges = _options(opts)
    controllers = {name: common.controller(opts, name) for name in names}
    base = common.scenario(opts, None)
    m0, n0 = base.n_shepherds, base.n_sheep
    cells = []
    if opts.part in ('all', 'grid'):
        cells += b.grid_cells(base, controllers, [(m, n) for m in ms for n in ns])
    if opts.part in ('all', 'robustness'):
        seen = {c.key for c in cells}
        cells += [c for c in b.robust_cells(base, controllers, m0, n0, levels, sigmas, ranges)
                  if c.key not in seen and not seen.add(c.key)]
    sweep = common.sweep(opts, 'baselines', n_trials)
    if opts.cached_only:
        res = {c.key: sweep.load(c) for c in cells}
        missing = [k for k, r in res.items() if r is None]
        print(f'{len(cells) - len(missing)} of {len(cells)} cells cached; missing: '
              f'{", ".join(missing) if missing else "none"}')
    else:      # the grid first: the sweep batches cells of one scenario and kind together
        grid_cells = [c for c in cells if 'perturbation' not in c.meta]
        res = sweep.run(grid_cells)
        res.update(sweep.run([c for c in cells if 'perturbation' in c.meta]))
    out = common.out_dir(opts)
    written = []
    if opts.part in ('all', 'grid'):
        grid = [b.summary(res[b.grid_key(name, m, n)], {'controller': name, 'm': m, 'n': n})
                for name in names for m in ms for n in ns]
        common.write_csv(out / 'baselines_grid.csv', grid, b.GRID_COLUMNS)
        draw_grid(out / 'baselines_grid.png', grid, names, ms, ns, n_trials, base.duration)
        written.append(out / 'baselines_grid.png')
    if opts.part in ('all', 'robustness'):
        robust = [b.summary(res[c.key], c.meta) for c in
                  b.robust_cells(base, controllers, m0, n0, levels, sigmas, ranges)]
        common.write_csv(out / 'baselines_robustness.csv', robust, b.ROBUST_COLUMNS)
        draw_robustness(out / 'baselines_robustness.png', robust, names, m0, n0, n_trials)
        written.append(out / 'baselines_robustness.png')
    needs = [b.needs(name, m0, n0) for name in names]
    common.write_csv(out / 'baselines_needs.csv', needs, b.NEEDS_COLUMNS)
    (out / 'baselines_summary.md').write_text(b.markdown(
        grid if opts.part in ('all', 'grid') else [],
        robust if opts.part in ('all', 'robustness') else [], names))
    for path in written:
        common.done(path, t0)
    return 0


def draw_grid(path, rows, names, ms, ns, n_trials, duration):
    """Two rows of heat maps, one column per controller: success (%) and median time (s).

    A cell not run (yet) is blank with a dot; a time cell whose median is beyond the trial
    (more than half the trials never delivered) is grey with a dash.
    """
    import matplotlib
    import numpy as np

    from .. import baselines as b
    from . import style
    plt = style.pyplot()
    fig, axes = plt.subplots(2, len(names), figsize=(2.6 * len(names) + 0.8, 4.8),
                             squeeze=False, sharex=True, sharey=True)
    at = {(r['controller'], r['m'], r['n']): r for r in rows}
    for k, name in enumerate(names):
        ran = np.array([[at[name, m, n]['trials'] > 0 for n in ns] for m in ms])
        succ = np.array([[100 * at[name, m, n]['success_mean'] for n in ns] for m in ms])
        time_s = np.array([[at[name, m, n]['deliver_median_s'] for n in ns] for m in ms])
        for ax, data, vmax, cmap in ((axes[0, k], succ, 100, 'viridis'),
                                     (axes[1, k], time_s, duration, 'magma_r')):
            cm = matplotlib.colormaps[cmap].copy()
            cm.set_bad('0.85')
            shown = np.ma.masked_invalid(np.where(ran, data, np.nan))
            ax.imshow(shown, origin='lower', aspect='auto', vmin=0, vmax=vmax, cmap=cm)
            for i in range(len(ms)):
                for j in range(len(ns)):
                    v = data[i, j]
                    if not ran[i, j]:
                        ax.add_patch(matplotlib.patches.Rectangle(
                            (j - 0.5, i - 0.5), 1, 1, color='white', zorder=2))
                        text, colour = '·', '0.5'
                    elif np.isnan(v):
                        text, colour = '—', 'black'
                    else:
                        text = f'{v:.0f}'
                        dark = v < 0.5 * vmax if cmap == 'viridis' else v > 0.5 * vmax
                        colour = 'white' if dark else 'black'
                    ax.text(j, i, text, ha='center', va='center', fontsize=7, color=colour,
                            zorder=3)
            ax.set_xticks(range(len(ns)))
            ax.set_xticklabels(ns)
            ax.set_yticks(range(len(ms)))
            ax.set_yticklabels(ms)
        axes[0, k].set_title(b.SHORT_LABELS.get(name, name))
        axes[1, k].set_xlabel('sheep n')
    axes[0, 0].set_ylabel('shepherds m\nsuccess rate (%)')
    axes[1, 0].set_ylabel(f'shepherds m\nmedian time to {b.DELIVER_FRACTION:.0%} (s)')
    fig.suptitle(f'{n_trials} trials per cell of {duration:g} s; time: median over the trials, '
                 f'— = more than half never delivered, · = not run', fontsize=8)
    style.save(fig, path)


def draw_robustness(path, rows, names, m, n, n_trials):
    """Success rate vs each perturbation: p for the tables; sigma and radius for the dogs."""
    import math

    from .. import baselines as b
    from . import style
    plt = style.pyplot()
    parts = [p for p in b.PERTURBATIONS if any(r['perturbation'] == p for r in rows)]
    fig, axes = plt.subplots(1, len(parts), figsize=(3.2 * len(parts), 3.0), squeeze=False,
                             sharey=True)
    for ax, part in zip(axes[0], parts):
        for name in names:
            pts = [r for r in rows if r['controller'] == name and r['perturbation'] == part]
            if not pts:
                continue
            xs = [r['value'] for r in pts]
            if part == 'sensing_range_m':      # infinity drawn at the right end, labelled
                finite = [x for x in xs if math.isfinite(x)] or [1.0]
                xs = [x if math.isfinite(x) else 2 * max(finite) for x in xs]
            ax.plot(xs, [100 * r['success_mean'] for r in pts], marker='o', ms=3,
                    color=b.COLOURS.get(name), label=b.LABELS.get(name, name))
        ax.set_xlabel(b.PERTURBATIONS[part])
        if part == 'sensing_range_m':
            ax.set_xscale('log')
            ticks = sorted({r['value'] for r in rows if r['perturbation'] == part})
            finite = [t for t in ticks if math.isfinite(t)] or [1.0]
            ax.set_xticks([t if math.isfinite(t) else 2 * max(finite) for t in ticks])
            ax.set_xticklabels(['∞' if not math.isfinite(t) else f'{t:g}' for t in ticks])
            ax.minorticks_off()
        ax.set_ylim(-3, 103)
    axes[0, 0].set_ylabel('success rate (%)')
    style.legend_below(fig, axes[0])
    fig.suptitle(f'robustness at m = {m}, n = {n}, {n_trials} trials per point', fontsize=9)
    style.save(fig, path)
