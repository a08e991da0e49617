"""Fig. 7: scalability, success rate over numbers of shepherds m and sheep n, per controller."""
from __future__ import annotations

from dataclasses import dataclass

from .options import FigureOptions

DESCRIPTION = 'Fig. 7: scalability heatmaps over m shepherds x n sheep, 4-state and extended'
QUICK_SHEPHERDS = (5, 10, 20)
QUICK_SHEEP = (10, 50, 90)        # n > 70 with m = 10: the paper's limit of (a)
PANEL_PRESETS = {4: 'table1', 6: 'extended'}     # (a) 4-state sensor, (b) 6-state sensor
PRESET_LABELS = {'table1': 'Table 1', 'extended': 'extended'}
COLUMNS = ['panel', 'controller', 'sensor_states', 'm', 'n', 'trials', 'success_mean',
           'success_std', 'fitness_mean', 'fitness_std']


@dataclass(frozen=True)
class Options(FigureOptions):
    """The options of `shepherd figure 7`; `controller` is a tuple, one spec per panel."""

    shepherds_grid: str | None = None
    sheep_grid: str | None = None


def add_arguments(parser):
    from . import common
    common.add_common_arguments(parser, trials=100, quick_trials=2, controller=None)
    parser.add_argument('--controller', action='append', default=None, metavar='NAME|FILE',
                        help='controller of one panel; repeat for more panels (default: table1 '
                             'for --sensor 4, extended for --sensor 6, both without --sensor)')
    parser.add_argument('--shepherds-grid', default=None, metavar='M1,M2,...',
                        help='numbers of shepherds m (default: 5,10,15,20,30,40; --quick: '
                             f'{",".join(map(str, QUICK_SHEPHERDS))})')
    parser.add_argument('--sheep-grid', default=None, metavar='N1,N2,...',
                        help='numbers of sheep n (default: 10,20,...,100; --quick: '
                             f'{",".join(map(str, QUICK_SHEEP))})')


def panels(opts: Options):
    """[(tag, controller)] for the panels asked for."""
    from pathlib import Path
    from . import common
    if opts.controller:
        specs = list(opts.controller)
    elif opts.scenario.sensor is not None:
        specs = [PANEL_PRESETS[opts.scenario.sensor]]
    else:
        specs = [PANEL_PRESETS[4], PANEL_PRESETS[6]]
    out, tags = [], set()
    for spec in specs:
        ctrl = common.controller(opts, spec)
        tag = ctrl.name or Path(spec).stem
        while tag in tags:
            tag += '_'
        tags.add(tag)
        out.append((tag, ctrl))
    return out


def panel_letters(sensors) -> list[str]:
    """Return the panel letters: (a) 4-state and (b) 6-state, as in the paper.

    When the panels do not map one to one onto the two sensors: a, b, c, ... in order.
    """
    if len(set(sensors)) == len(sensors) and set(sensors) <= {4, 6}:
        return ['a' if s == 4 else 'b' for s in sensors]
    return ['abcdefgh'[k % 8] for k in range(len(sensors))]


def panel_title(letter: str, controller: str, sensor_states) -> str:
    """Return a panel's title, e.g. '(a) Table 1 / 4-state' or '(b) extended / 6-state'."""
    return f'({letter}) {PRESET_LABELS.get(controller, controller)} / {sensor_states}-state'


def draw(rows, png) -> None:
    """Draw the heatmaps of fig_7.csv rows (one panel per controller, in order) to png."""
    import numpy as np

    from . import style
    tags = list(dict.fromkeys(r['controller'] for r in rows))
    sensors = [int(next(r for r in rows if r['controller'] == t)['sensor_states'])
               for t in tags]
    plt = style.pyplot()
    fig, axes = plt.subplots(1, len(tags), figsize=(0.5 + 3.4 * len(tags), 3.0),
                             squeeze=False)
    for k, (ax, tag, letter) in enumerate(zip(axes[0], tags, panel_letters(sensors))):
        cells = [r for r in rows if r['controller'] == tag]
        ms = sorted({int(r['m']) for r in cells})
        ns = sorted({int(r['n']) for r in cells})
        rate = {(int(r['m']), int(r['n'])): 100 * float(r['success_mean']) for r in cells}
        heat = np.array([[rate.get((m, n), np.nan) for n in ns] for m in ms])
        im = ax.imshow(heat, origin='lower', aspect='auto', vmin=0, vmax=100)
        for i in range(len(ms)):
            for j in range(len(ns)):
                ax.text(j, i, f'{heat[i, j]:.0f}', ha='center', va='center', fontsize=6,
                        color='white' if heat[i, j] < 50 else 'black')
        ax.set_xticks(range(len(ns)))
        ax.set_xticklabels(ns)
        ax.set_yticks(range(len(ms)))
        ax.set_yticklabels(ms)
        ax.set_xlabel('number of sheep n')
        if k == 0:
            ax.set_ylabel('number of shepherds m')
        ax.set_title(panel_title(letter, tag, sensors[k]))
    fig.colorbar(im, ax=list(axes[0]), label='success rate (%)')
    trials = sorted({int(r['trials']) for r in rows})
    fig.suptitle(f'{"/".join(map(str, trials))} trials per cell', y=1.02)
    style.save(fig, png)


def key_of(tag, m, n):
    return f'{tag}/m={m}/n={n}'


def run(opts: Options) -> int:
    import time

    from shepherd_sim import paper
    from shepherd_sim.errors import ConfigError

    from . import common
    from ..sweep import Cell
    t0 = time.perf_counter()
    common.forbid(opts, '7', ('--shepherds', '--sheep'))
    n_trials = common.trials(opts)
    ms = common.grid(opts.shepherds_grid, QUICK_SHEPHERDS if opts.quick else
                     paper.SCALABILITY_SHEPHERDS, int, '--shepherds-grid')
    ns = common.grid(opts.sheep_grid, QUICK_SHEEP if opts.quick else paper.SCALABILITY_SHEEP,
                     int, '--sheep-grid')
    if min(ms) < 1 or min(ns) < 1:
        raise ConfigError('--shepherds-grid and --sheep-grid need counts >= 1')
    chosen = panels(opts)
    cells = []
    for tag, ctrl in chosen:
        scn = common.scenario(opts, ctrl.sensor_states)
        cells += [Cell(key=key_of(tag, m, n), scenario=scn.replace(n_shepherds=m, n_sheep=n),
                       controller=tuple(ctrl.values),
                       meta={'controller': tag, 'sensor_states': ctrl.sensor_states,
                             'm': m, 'n': n})
                  for m in ms for n in ns]
    res = common.sweep(opts, 'fig7', n_trials).run(cells)
    rows = []
    for letter, (tag, _) in zip(panel_letters([c.sensor_states for _, c in chosen]), chosen):
        rows += [{**res[key_of(tag, m, n)].row(), 'panel': letter} for m in ms for n in ns]
    out = common.out_dir(opts)
    common.write_csv(out / 'fig_7.csv', rows, COLUMNS)
    draw(rows, out / 'fig_7.png')
    common.done(out / 'fig_7.png', t0)
    return 0
