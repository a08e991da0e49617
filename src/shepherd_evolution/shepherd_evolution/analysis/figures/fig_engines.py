"""The cross-engine study (analysis/engine_study.py): engines.csv and engines.png."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

DESCRIPTION = ("cross-engine study: fast, pymunk and Enki (the paper's simulator) on Table 1's "
               'modelling, scaling and noise questions')
VARIANT_COLOURS = {'fast': '#4c72b0', 'fast_solid': '#8fa8d6', 'pymunk': '#55a868',
                   'enki': '#c44e52', 'enki_geometry': '#dd8452', 'enki_open_goal': '#937860'}


@dataclass(frozen=True)
class EnginesOptions:
    """What `shepherd figure engines` runs, parsed once from its arguments."""

    out: Path
    cache: Path
    seed: int
    jobs: int | None
    questions: tuple[str, ...]
    engines: tuple[str, ...]
    trials: int | None          # cap on every cell's trial count (tests, previews)
    duration: float | None      # instead of the study's 1500 s (tests, previews)
    progress: bool

    @classmethod
    def from_args(cls, args) -> 'EnginesOptions':
        from shepherd_sim.engines import ENGINES
        from shepherd_sim.errors import ConfigError

        from ..engine_study import QUESTIONS, REQUIRED
        from .paths import root
        questions = REQUIRED if args.questions is None else _names(
            args.questions, QUESTIONS, '--questions')
        engines = ENGINES if args.engines is None else _names(args.engines, ENGINES, '--engines')
        for name, v, lo in (('--trials', args.trials, 1), ('--jobs', args.jobs, 1)):
            if v is not None and v < lo:
                raise ConfigError(f'{name}={v} must be >= {lo}')
        if args.duration is not None and not args.duration > 0:
            raise ConfigError(f'--duration={args.duration} must be > 0')
        out = Path(args.out) if args.out else root() / 'results' / 'figures' / 'engines'
        cache = Path(args.cache) if args.cache else out / 'data'
        for d in (out, cache):
            try:
                d.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f'cannot create folder {str(d)!r}: {exc.strerror}') from None
        return cls(out=out, cache=cache, seed=args.seed, jobs=args.jobs, questions=questions,
                   engines=engines, trials=args.trials, duration=args.duration,
                   progress=not args.no_progress)


def _names(text: str, allowed, option: str) -> tuple[str, ...]:
    from shepherd_sim.errors import ConfigError
    names = tuple(x.strip() for x in text.split(',') if x.strip())
    bad = [x for x in names if x not in allowed]
    if bad or not names:
        raise ConfigError(f'{option}={text!r}: choose from {", ".join(allowed)}')
    return names


def add_arguments(parser):
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='output folder (default: results/figures/engines)')
    parser.add_argument('--cache', metavar='DIR', default=None,
                        help='folder of the cached cells (default: OUT/data)')
    parser.add_argument('--seed', type=int, default=1, help='base seed of the trials (1)')
    parser.add_argument('--jobs', type=int, default=None,
                        help='threads (fast) or processes (pymunk, enki); default: all cores')
    parser.add_argument('--questions', default=None, metavar='Q,...',
                        help='questions to run: model, scaling, noise (the required ones, '
                             'default) and more (optional cells); the table also shows every '
                             'other cell in the cache')
    parser.add_argument('--engines', default=None, metavar='E,...',
                        help='engines to run (default: all); cells of the others are taken '
                             'from the cache when there')
    parser.add_argument('--trials', type=int, default=None,
                        help="at most this many trials per cell (default: the study's counts)")
    parser.add_argument('--duration', type=float, default=None,
                        help="trial length in s (default: 1500, the paper's)")
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bar')


def run(args) -> int:
    import time
    t0 = time.perf_counter()
    opts = EnginesOptions.from_args(args)
    rows = run_study(opts)
    import datetime
    import shlex
    import sys

    from shepherd_sim.engines import engine_version

    from . import common
    from ..engine_study import COLUMNS, markdown
    common.write_csv(opts.out / 'engines.csv', rows, COLUMNS)
    plot(rows, opts.out / 'engines.png')
    engines = dict.fromkeys(r['engine'] for r in rows)
    command = 'shepherd figure engines ' + shlex.join(sys.argv[sys.argv.index('engines') + 1:]) \
        if 'engines' in sys.argv else 'shepherd figure engines'
    (opts.out / 'engines.md').write_text(markdown(
        rows, command.strip(), datetime.date.today().isoformat(),
        {e: engine_version(e) for e in engines}))
    common.done(opts.out / 'engines.csv', t0, f'and engines.png ({len(rows)} cells)')
    return 0


def run_study(opts: EnginesOptions) -> list[dict]:
    """Run the selected cells (cached ones are read), then read every other cell in the cache.

    The selection is `questions` x `engines`; the table shows every cell of the study that is
    in the cache too, so a run of one question or engine never drops the rows of the others.
    """
    import dataclasses

    from shepherd_controller.presets import load_controller
    from shepherd_sim.seeding import trial_seeds

    from ..engine_study import DELIVER_FRACTION, row, study_cells
    from ..sweep import Cell, Sweep
    cells = study_cells()
    if opts.trials is not None:
        cells = [dataclasses.replace(c, trials=min(c.trials, opts.trials)) for c in cells]
    if opts.duration is not None:
        cells = [dataclasses.replace(c, duration=opts.duration) for c in cells]
    seeds = trial_seeds(opts.seed, max(c.trials for c in cells))
    controllers = {name: load_controller(name) for name in {c.controller for c in cells}}
    chosen = {c.key for c in cells if c.question in opts.questions}

    def sweep_cell(c):
        ctrl = controllers[c.controller]
        return Cell(key=c.key, scenario=c.scenario(ctrl.sensor_states),
                    controller=tuple(ctrl.values), trials=c.trials, deliver=DELIVER_FRACTION)
    results = {}
    order = [e for e in ('enki', 'fast', 'pymunk') if e in opts.engines]
    for engine in order + [e for e in ('fast', 'pymunk', 'enki') if e not in order]:
        mine = [c for c in cells if c.variant.engine == engine]
        if not mine:
            continue
        sweep = Sweep('engines', opts.cache, seeds=seeds, engine_name=engine, jobs=opts.jobs,
                      progress=opts.progress)
        if engine in opts.engines:
            results.update(sweep.run([sweep_cell(c) for c in mine if c.key in chosen]))
        for c in mine:
            if c.key not in results:
                res = sweep.load(sweep_cell(c))
                if res is not None:
                    results[c.key] = res
    return [row(c, results[c.key]) for c in cells if c.key in results]


def plot(rows: list[dict], path: Path) -> None:
    """Success and time to deliver 90 % per condition, one bar per engine variant."""
    import math

    from . import style
    plt = style.pyplot()
    conditions = list(dict.fromkeys((r['question'], r['condition']) for r in rows))
    variants = [v for v in VARIANT_COLOURS if any(r['variant'] == v for r in rows)]
    fig, axes = plt.subplots(2, 1, figsize=(max(6.0, 0.75 * len(conditions) + 2), 6.2),
                             sharex=True)
    width = 0.8 / max(1, len(variants))
    for k, v in enumerate(variants):
        xs, ys, errs, ts = [], [], [], []
        for x, (q, cond) in enumerate(conditions):
            r = next((r for r in rows if (r['question'], r['condition'], r['variant'])
                      == (q, cond, v)), None)
            if r is None:
                continue
            xs.append(x + (k - (len(variants) - 1) / 2) * width)
            ys.append(100 * r['success_mean'])
            errs.append(100 * r['success_std'] / math.sqrt(max(1, r['trials'])))
            ts.append(r['deliver_median_s'])
        colour = VARIANT_COLOURS[v]
        axes[0].bar(xs, ys, width, yerr=errs, color=colour, label=v, capsize=1.5)
        axes[1].bar(xs, [t if t == t else 0.0 for t in ts], width, color=colour)
        for x, t in zip(xs, ts):
            if t != t:
                axes[1].text(x, 15, 'x', ha='center', va='bottom', fontsize=6, color=colour)
    axes[0].set_ylabel('success (%), mean +- s.e.')
    axes[0].set_ylim(0, 100)
    axes[1].set_ylabel('median time to 90 % (s)')
    axes[1].set_xticks(range(len(conditions)))
    axes[1].set_xticklabels([f'{q}\n{c}' for q, c in conditions], fontsize=7)
    axes[1].set_title('x: the median trial did not deliver 90 % within the trial', fontsize=7)
    fig.legend(*axes[0].get_legend_handles_labels(), loc='upper center',
               ncol=len(variants), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    style.save(fig, path)
