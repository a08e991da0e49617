"""Fig. 6: sensitivity, each controller parameter swept over [-1, 1], the others unchanged."""
from __future__ import annotations

from dataclasses import dataclass

from .options import FigureOptions

DESCRIPTION = 'Fig. 6: sensitivity analysis, success rate with one parameter swept over [-1, 1]'
QUICK_STEP = 0.5
BASE = 'unchanged'
COLUMNS = ['param', 'value', 'trials', 'success_mean', 'success_std', 'fitness_mean',
           'fitness_std']


@dataclass(frozen=True)
class Options(FigureOptions):
    """The options of `shepherd figure 6`."""

    step: float | None = None
    params: str | None = None


def add_arguments(parser):
    from shepherd_sim import paper
    from . import common
    common.add_common_arguments(parser, trials=100, quick_trials=2, controller='table1')
    parser.add_argument('--step', type=float, default=None,
                        help=f'grid step of the swept value (default: {paper.SENSITIVITY_STEP}; '
                             f'--quick: {QUICK_STEP})')
    parser.add_argument('--params', default=None, metavar='vl0,vr0,...',
                        help='parameters to sweep (default: all of the controller)')


def values(step: float):
    import numpy as np
    from shepherd_sim.errors import ConfigError
    k = 2.0 / step if step > 0 else 0.0
    if step <= 0 or step > 2 or abs(k - round(k)) > 1e-6:
        raise ConfigError(f'--step={step} must divide 2 (the range -1..1), e.g. 0.05')
    return [float(v) for v in np.round(np.linspace(-1.0, 1.0, int(round(k)) + 1), 6)]


def key_of(name, v):
    return f'{name}={v:+.3f}'


def cells(scn, ctrl, params, grid):
    from shepherd_controller.policy import label
    from ..sweep import Cell
    base = tuple(ctrl.values)
    out = [Cell(key=BASE, scenario=scn, controller=base, meta={'param': BASE, 'value': ''})]
    for i in params:
        for v in grid:
            c = list(base)
            c[i] = v
            out.append(Cell(key=key_of(label(i), v), scenario=scn, controller=tuple(c),
                            meta={'param': label(i), 'value': v}))
    return out


def run(opts: Options) -> int:
    import time

    import numpy as np
    from shepherd_controller.policy import label
    from shepherd_sim import paper
    from shepherd_sim.errors import ConfigError

    from . import common, style
    t0 = time.perf_counter()
    n = common.trials(opts)
    ctrl = common.controller(opts)
    scn = common.scenario(opts, ctrl.sensor_states)
    step = opts.step if opts.step is not None else \
        (QUICK_STEP if opts.quick else paper.SENSITIVITY_STEP)
    grid = values(step)
    names = [label(i) for i in range(len(ctrl.values))]
    chosen = common.grid(opts.params, names, str, '--params')
    bad = [p for p in chosen if p not in names]
    if bad:
        raise ConfigError(f'--params: {bad[0]!r} is not one of {", ".join(names)}')
    params = [names.index(p) for p in chosen]
    res = common.sweep(opts, 'fig6', n).run(cells(scn, ctrl, params, grid))
    rows = [r.row() for r in res.values()]
    out = common.out_dir(opts)
    common.write_csv(out / 'fig_6.csv', rows, COLUMNS)

    heat = np.array([[100 * res[key_of(names[i], v)].mean for i in params] for v in grid])
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(1.0 + 0.55 * len(params), 3.6))
    half = step / 2
    im = ax.imshow(heat, origin='lower', aspect='auto', vmin=0, vmax=100,
                   extent=(-0.5, len(params) - 0.5, -1 - half, 1 + half))
    ax.scatter(range(len(params)), [ctrl.values[i] for i in params], s=40, facecolors='none',
               edgecolors='red', linewidths=1.5, label='unchanged (controller)')
    ax.set_xticks(range(len(params)))
    ax.set_xticklabels([f'$v_{{{names[i][1]},{names[i][2:]}}}$' for i in params])
    ax.set_ylabel('parameter value')
    ax.set_title(f'{ctrl.name or "controller"}: {n} trials per cell, step {step:g}\n'
                 f'unchanged: {100 * res[BASE].mean:.0f} % success')
    fig.colorbar(im, ax=ax, label='success rate (%)')
    style.save(fig, out / 'fig_6.png')
    common.done(out / 'fig_6.png', t0)
    return 0
