"""Fig. 5: success rate vs false-negative sensor noise p, on all readings and on each type."""
from __future__ import annotations

from dataclasses import dataclass

from .options import FigureOptions

DESCRIPTION = 'Fig. 5: noise analysis, success rate vs noise p on all readings and on each type'
CURVES = ('all', 'sheep', 'shepherd', 'goal')     # which readings the noise applies to
CURVE_COLOURS = {'all': 'black', 'sheep': 'tab:red', 'shepherd': 'tab:green',
                 'goal': 'tab:blue'}
QUICK_LEVELS = (0.0, 0.3, 0.5, 0.7, 1.0)      # keep 0.3 and 0.5 (the paper's statements)
COLUMNS = ['noise_on', 'p', 'trials', 'success_mean', 'success_std', 'fitness_mean',
           'fitness_std']


@dataclass(frozen=True)
class Options(FigureOptions):
    """The options of `shepherd figure 5`."""

    levels: str | None = None
    curves: str = ','.join(CURVES)


def add_arguments(parser):
    from . import common
    common.add_common_arguments(parser, trials=100, quick_trials=4, controller='table1')
    parser.add_argument('--levels', default=None, metavar='P1,P2,...',
                        help='noise levels p (default: 0, 0.1, ..., 1; --quick: '
                             f'{", ".join(map(str, QUICK_LEVELS))})')
    parser.add_argument('--curves', default=','.join(CURVES), metavar='ON,...',
                        help=f'readings the noise applies to, one curve each (default: '
                             f'{",".join(CURVES)})')


def cells(scn, ctrl, levels, curves):
    """One cell per (curve, p); p = 0 is the same noiseless cell for every curve."""
    from ..sweep import Cell
    out, seen = [], set()
    for on in curves:
        for p in levels:
            key = 'p=0.000' if p == 0 else f'{on}/p={p:.3f}'
            if key not in seen:
                seen.add(key)
                s = scn.replace(sensor_noise=float(p), sensor_noise_on='all' if p == 0 else on)
                out.append(Cell(key=key, scenario=s, controller=tuple(ctrl.values),
                                meta={'p': float(p)}))
    return out


def key_of(on, p):
    return 'p=0.000' if p == 0 else f'{on}/p={p:.3f}'


def run(opts: Options) -> int:
    import time

    from shepherd_sim import paper
    from shepherd_sim.errors import ConfigError

    from . import common
    t0 = time.perf_counter()
    common.forbid(opts, '5', ('--noise', '--noise-on'))
    n = common.trials(opts)
    ctrl = common.controller(opts)
    scn = common.scenario(opts, ctrl.sensor_states)
    levels = common.grid(opts.levels, QUICK_LEVELS if opts.quick else paper.NOISE_LEVELS, float,
                         '--levels')
    if any(not 0 <= p <= 1 for p in levels):
        raise ConfigError(f'--levels must lie within 0..1, got {opts.levels}')
    curves = common.grid(opts.curves, CURVES, str, '--curves')
    bad = [c for c in curves if c not in CURVES]
    if bad:
        raise ConfigError(f'--curves: {bad[0]!r} is not one of {", ".join(CURVES)}')
    res = common.sweep(opts, 'fig5', n).run(cells(scn, ctrl, levels, curves))
    rows = [{**res[key_of(on, p)].row(), 'noise_on': on, 'p': float(p)}
            for on in curves for p in levels]
    out = common.out_dir(opts)
    common.write_csv(out / 'fig_5.csv', rows, COLUMNS)

    draw(rows, curves, f'{ctrl.name or "controller"}, m = {scn.n_shepherds}, '
                       f'n = {scn.n_sheep}, {n} trials per point', out / 'fig_5.png')
    common.done(out / 'fig_5.png', t0)
    return 0


def draw(rows, curves, title, png) -> None:
    """Draw the success curves of fig_5.csv rows (numbers, not text) to png."""
    from . import style
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    for k, on in enumerate(curves):
        pts = [r for r in rows if r['noise_on'] == on]
        dx = (k - (len(curves) - 1) / 2) * 0.006       # keep the error bars apart
        mean = [100 * r['success_mean'] for r in pts]
        std = [100 * r['success_std'] for r in pts]
        yerr = [[min(s, y) for s, y in zip(std, mean)],            # bars clipped to 0..100 %
                [min(s, 100 - y) for s, y in zip(std, mean)]]
        ax.errorbar([r['p'] + dx for r in pts], mean, yerr=yerr, color=CURVE_COLOURS[on],
                    marker='o', ms=3, capsize=2, lw=1, label=on)
    ax.set_xlabel('noise level p')
    ax.set_ylabel('success rate (%)')
    ax.set_ylim(-3, 103)
    ax.set_xlim(-0.03, 1.03)
    ax.set_title(title)
    style.legend_beside(ax, title='noise on')
    style.save(fig, png)
