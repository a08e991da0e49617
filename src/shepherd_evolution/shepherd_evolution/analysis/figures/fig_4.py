"""Fig. 4: mean number of shepherds detecting each object type over time (100 trials)."""
from __future__ import annotations

from dataclasses import dataclass

from .options import FigureOptions

DESCRIPTION = 'Fig. 4: shepherds detecting nothing, sheep, shepherd, goal vs time (mean of trials)'


@dataclass(frozen=True)
class Options(FigureOptions):
    """The options of `shepherd figure 4`."""

    DESTS = {'bin_seconds': 'bin'}

    bin_seconds: float = 1.0


def add_arguments(parser):
    from . import common
    common.add_common_arguments(parser, trials=100, quick_trials=10, controller='table1')
    parser.add_argument('--bin', type=float, default=1.0, metavar='S',
                        help='average the counts over bins of this many seconds (default: 1)')


def run(opts: Options) -> int:
    import time

    import numpy as np
    from shepherd_sim import paper
    from shepherd_sim.errors import ConfigError

    from . import common, style
    from ..sweep import Cell
    t0 = time.perf_counter()
    n = common.trials(opts)
    ctrl = common.controller(opts)
    scn = common.scenario(opts, ctrl.sensor_states)
    period = scn.world.control_period
    per_bin = int(round(opts.bin_seconds / period))
    if per_bin < 1:
        raise ConfigError(f'--bin={opts.bin_seconds} must be at least one control period '
                          f'({period} s)')
    cell = Cell(key=f'{ctrl.name or "controller"}/counts', scenario=scn,
                controller=tuple(ctrl.values), counts=True,
                meta={'controller': ctrl.name})
    res = common.sweep(opts, 'fig4', n).run([cell])[cell.key]
    counts = np.asarray(res.counts_mean, float)            # (T, S)
    T, S = counts.shape
    nb = T // per_bin
    binned = counts[:nb * per_bin].reshape(nb, per_bin, S).mean(axis=1)
    t = (np.arange(nb) + 1) * per_bin * period
    names = list(paper.READING_NAMES[:S])
    rows = [{'time_s': float(ti), **{k: float(v) for k, v in zip(names, row)}}
            for ti, row in zip(t, binned)]
    out = common.out_dir(opts)
    common.write_csv(out / 'fig_4.csv', rows, ['time_s'] + names)

    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 3))
    for i, name in enumerate(names):
        ax.plot(t, binned[:, i], color=style.READING_COLOURS[i], label=f'I = {i} ({name})')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('number of shepherds')
    ax.set_xlim(0, t[-1] if len(t) else scn.duration)
    ax.set_ylim(0, scn.n_shepherds)
    ax.set_title(f'{ctrl.name or "controller"}, m = {scn.n_shepherds}, n = {scn.n_sheep}, '
                 f'{n} trials')
    style.legend_beside(ax)
    style.save(fig, out / 'fig_4.png')
    avg = ', '.join(f'{k} {v:.2f}' for k, v in zip(names, counts.mean(axis=0)))
    common.done(out / 'fig_4.png', t0, f'(time-averaged shepherds: {avg})')
    return 0
