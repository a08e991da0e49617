"""Fig. 2: evolutionary dynamics, from the logs of `shepherd evolve`.

For every generation: the best fitness F(T) of the generation (Eq. 6 averaged over the N
trials; lower is better) over the runs: the median (solid line), the mean (dashed, with more
than one run) and the minimum and maximum as the envelope, on a logarithmic fitness axis
(F spans five or more decades from the first generation to a shepherding controller).
Reads DIR/run_*/log.jsonl, or DIR/log.jsonl of a single run, only, no simulation; runs that
were stopped early count for the generations they finished.
"""
from __future__ import annotations

from dataclasses import dataclass

DESCRIPTION = 'Fig. 2: best fitness per generation, median and mean over runs, min-max envelope'


def add_arguments(parser):
    parser.add_argument('run_dir', metavar='DIR', help='run directory of shepherd evolve')
    parser.add_argument('--out', default=None, metavar='PNG',
                        help='output picture (.png), or a folder for fig_2.png; the numbers go '
                             'to the same name with .csv (default: figures/out/fig_2.png)')
    parser.add_argument('--linear', action='store_true',
                        help='linear fitness axis (default: logarithmic)')


@dataclass(frozen=True)
class Options:
    """The options of `shepherd figure 2`, parsed once at the command boundary."""

    run_dir: str
    out: str | None = None
    linear: bool = False

    @classmethod
    def from_args(cls, args) -> 'Options':
        return cls(args.run_dir, args.out, args.linear)


def load_logs(run_dir) -> dict:
    """Read the logs of a run folder: run name -> list of GenerationRecord dicts.

    A folder of many runs holds DIR/run_*/log.jsonl; a folder of one run (`evolve --runs 1`)
    holds DIR/log.jsonl.
    """
    import json
    from pathlib import Path

    from shepherd_sim.errors import ConfigError
    d = Path(run_dir)
    if not d.is_dir():
        raise ConfigError(f'{str(d)!r} is not a run directory')
    paths = sorted(d.glob('run_*/log.jsonl')) or sorted(d.glob('log.jsonl'))
    runs = {}
    for path in paths:
        try:
            rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        except (OSError, ValueError) as exc:
            raise ConfigError(f'{path}: unreadable log ({" ".join(str(exc).split())})') \
                from None
        if rows:
            runs[path.parent.name if path.parent != d else d.name] = rows
    if not runs:
        raise ConfigError(f'no log.jsonl or run_*/log.jsonl with a finished generation in '
                          f'{str(d)!r}')
    return runs


def dynamics(runs: dict) -> list[dict]:
    """Summarise each generation: runs, mean/min/max/median of its best fitness."""
    import numpy as np
    by_gen: dict[int, list[float]] = {}
    for rows in runs.values():
        for r in rows:
            by_gen.setdefault(int(r['generation']), []).append(float(r['best']))
    out = []
    for g in sorted(by_gen):
        v = np.array(by_gen[g])
        out.append({'generation': g, 'runs': len(v), 'best_mean': float(v.mean()),
                    'best_min': float(v.min()), 'best_max': float(v.max()),
                    'best_median': float(np.median(v))})
    return out


def _paths(opts: Options):
    from pathlib import Path

    from shepherd_sim.errors import ConfigError

    from .paths import figures_dir
    out = Path(opts.out) if opts.out else figures_dir() / 'fig_2.png'
    if out.suffix.lower() != '.png':
        out = out / 'fig_2.png'
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f'cannot create {str(out.parent)!r}: {exc.strerror}') from None
    return out, out.with_suffix('.csv')


def draw(rows: list[dict], runs: int, png, linear: bool = False) -> None:
    """Draw the dynamics rows of `runs` runs: median, and mean and envelope of many."""
    from . import style
    g = [r['generation'] for r in rows]
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 3))
    many = runs > 1
    if many:
        ax.fill_between(g, [r['best_min'] for r in rows], [r['best_max'] for r in rows],
                        color='tab:blue', alpha=0.25, lw=0, label='min-max over runs')
        ax.plot(g, [r['best_mean'] for r in rows], color='tab:blue', ls='--', lw=1,
                label='mean')
    ax.plot(g, [r['best_median'] for r in rows], color='tab:blue',
            label=f'best fitness, median of {runs} runs' if many else 'best fitness')
    ax.set_xlabel('generation')
    ax.set_ylabel('fitness F(T) (Eq. 6, lower is better)')
    ax.set_xlim(1, max(g[-1], 2))
    from matplotlib.ticker import MaxNLocator
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if not linear:
        ax.set_yscale('log')
    # above the axes: the band of many runs fills the plot, and one run's curve its corners
    ax.legend(loc='lower center', bbox_to_anchor=(0.5, 1.0), ncol=3, frameon=False,
              fontsize='small')
    style.save(fig, png)


COLUMNS = ['generation', 'runs', 'best_mean', 'best_min', 'best_max', 'best_median']


def run(opts: Options) -> int:
    import time

    from . import common
    t0 = time.perf_counter()
    runs = load_logs(opts.run_dir)
    rows = dynamics(runs)
    png, csv = _paths(opts)
    common.write_csv(csv, rows, COLUMNS)
    draw(rows, len(runs), png, opts.linear)
    last = rows[-1]
    where = (f'median of {last["runs"]} runs, range {last["best_min"]:.4g}..'
             f'{last["best_max"]:.4g}' if last['runs'] > 1 else '1 run')
    common.done(png, t0, f'(generation {last["generation"]}: best {last["best_median"]:.4g}, '
                f'{where}; numbers in {csv.name})')
    return 0
