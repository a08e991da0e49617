"""`shepherd report`: every figure in one folder, report.html and index.md.

The pages hold two sections, "The paper's claims" (the paper's sentences, quoted, beside
our measured numbers: figures/claims.py) and "This project's claims", with the exact
command of each figure. By default the report simulates every figure; the figures share one
cache folder (default figures/out/data), so a report reuses the cells of earlier
`shepherd figure` runs with the same settings and an interrupted report resumes.
`--from-results DIR` simulates nothing: it builds the pages from the shipped results
(figures/report_results.py) and names every input DIR lacks.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import shlex
import sys
import time

from shepherd_sim.errors import ConfigError

from ..distributed.cluster import ClusterOptions

TITLES = {
    '2': 'Fig. 2: evolutionary dynamics',
    '3': 'Fig. 3: snapshots, Table 1 controller, 10 shepherds and 20 sheep',
    '4': 'Fig. 4: shepherds detecting each object type',
    '5': 'Fig. 5: noise analysis',
    '6': 'Fig. 6: sensitivity analysis',
    '7': 'Fig. 7: scalability, (a) 4-state and (b) extended 6-state controller',
    '8': 'Fig. 8: snapshots, extended controller, 10 shepherds and 100 sheep',
    'dynamic_goal': 'Dynamic goal (supplementary material)',
    'baselines': "Baselines: the computation-free shepherds beside Strömbom's computing dogs",
}
ORDER = ('2', '3', '4', '5', '6', '7', '8', 'dynamic_goal', 'baselines')
RUN_DIR_OPTIONS = ('--run-dir', '--run', '--evolution', '--dir')


def add_arguments(parser):
    parser.add_argument('--from-results', metavar='DIR', default=None,
                        help='build the report from the results in DIR (the shipped ones: '
                             'results), simulating nothing; a missing input is named')
    parser.add_argument('--quick', action='store_true',
                        help='small, fast versions of every figure (a few minutes; CI)')
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='report folder (default: figures/out/report, --quick: '
                             'figures/out/report-quick, --from-results: '
                             'figures/out/report-results)')
    parser.add_argument('--cache', metavar='DIR', default=None,
                        help='cache of simulation results shared by the figures (default: '
                             'figures/out/data)')
    parser.add_argument('--evolution', metavar='RUN_DIR', default=None,
                        help='evolution run folder for Fig. 2 (default: Fig. 2 is left out)')
    parser.add_argument('--extended', metavar='FILE', default=None,
                        help='6-state controller for Figs. 7(b) and 8 (default: preset extended)')
    parser.add_argument('--only', default=None, metavar='NAMES',
                        help=f'comma-separated figures to build (default: all of '
                             f'{",".join(ORDER)})')
    parser.add_argument('--trials', type=int, default=None,
                        help='trials per point for every statistical figure (default: each '
                             "figure's own)")
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help='scenario or world override passed to every figure, e.g. '
                             '--set duration=600 (repeatable)')
    parser.add_argument('--seed', type=int, default=1, help='base seed (default: 1)')
    parser.add_argument('--jobs', type=int, default=None, help='threads (default: all cores)')
    from ..analysis.figures.options import add_engine_argument
    add_engine_argument(parser)
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bars')
    from ..distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)


@dataclass(frozen=True)
class ReportOptions:
    """The options of `shepherd report`, parsed once at the command boundary."""

    from_results: Path | None
    quick: bool
    out: Path | None
    cache: Path | None
    evolution: str | None
    extended: str | None
    only: tuple[str, ...] | None
    trials: int | None
    sets: tuple[str, ...]
    seed: int
    jobs: int | None
    engine: str
    progress: bool
    cluster: ClusterOptions

    @classmethod
    def from_args(cls, args) -> 'ReportOptions':
        from ..analysis.figures.options import check_engine
        only = None if args.only is None else tuple(x.strip() for x in args.only.split(','))
        bad = [x for x in only or () if x not in ORDER]
        if bad:
            raise ConfigError(f'--only: {bad[0]!r} is not one of {", ".join(ORDER)}')
        if args.trials is not None and args.trials < 1:
            raise ConfigError(f'--trials={args.trials} must be >= 1')
        opts = cls(from_results=_path(args.from_results), quick=args.quick,
                   out=_path(args.out), cache=_path(args.cache), evolution=args.evolution,
                   extended=args.extended, only=only, trials=args.trials,
                   sets=tuple(args.set), seed=args.seed, jobs=args.jobs,
                   engine=check_engine(args.engine), progress=not args.no_progress,
                   cluster=ClusterOptions.from_args(args))
        if opts.from_results is not None:
            given = [flag for flag, value in (
                ('--quick', opts.quick), ('--cache', opts.cache), ('--evolution', opts.evolution),
                ('--extended', opts.extended), ('--only', opts.only), ('--trials', opts.trials),
                ('--set', opts.sets), ('--jobs', opts.jobs),
                ('--cluster', opts.cluster.address)) if value]
            if given:
                raise ConfigError(f'--from-results simulates nothing: {given[0]} does nothing '
                                  'with it; leave it out')
        return opts


def _path(text) -> Path | None:
    return None if text is None else Path(text)


def _run_dir_argv(mod, run_dir):
    """How fig_2 takes the evolution run folder: a positional or one of RUN_DIR_OPTIONS."""
    from ..cli import ArgumentParser
    p = ArgumentParser(prog='fig2')
    mod.add_arguments(p)
    for action in p._actions:
        if not action.option_strings and action.dest != 'help':
            return [str(run_dir)]
        for opt in RUN_DIR_OPTIONS:
            if opt in action.option_strings:
                return [opt, str(run_dir)]
    raise ConfigError('figure 2 takes no evolution run folder option; build it with '
                      '`shepherd figure 2`')


def plan(opts: ReportOptions, out, cache) -> list[tuple[str, list[str] | None, str]]:
    """[(figure, argv or None when skipped, note)] in the order of ORDER."""
    from ..analysis.figures import common, figure_module, figure_names
    names = figure_names()
    only = ORDER if opts.only is None else opts.only
    shared = ['--out', str(out), '--cache', str(cache), '--seed', str(opts.seed),
              '--engine', opts.engine]
    shared += ['--quick'] if opts.quick else []
    shared += ['--jobs', str(opts.jobs)] if opts.jobs else []
    shared += ['--no-progress'] if not opts.progress else []
    shared += opts.cluster.argv()
    for item in opts.sets:
        shared += ['--set', item]
    trials = ['--trials', str(opts.trials)] if opts.trials else []
    extended = opts.extended or (common.EXTENDED if common.has_extended() else None)
    steps = []
    for name in only:
        if name not in names:
            steps.append((name, None, f'skipped: no figure module fig_{name}.py in this build'))
        elif name == '2':
            if opts.evolution is None:
                steps.append((name, None, 'skipped: give --evolution RUN_DIR to include it'))
            else:
                argv = _run_dir_argv(figure_module('2'), opts.evolution) + ['--out', str(out)]
                steps.append((name, argv, ''))
        elif name in ('3', '8'):
            if name == '8' and extended is None:
                steps.append((name, None, 'skipped: the extended preset is not shipped yet '
                                          '(give --extended FILE)'))
                continue
            ctrl = ['--controller', extended] if name == '8' and opts.extended else []
            steps.append((name, shared + ctrl, ''))
        elif name == '7':
            if extended is None:
                steps.append((name, shared + trials + ['--sensor', '4'],
                              'panel (b) left out: the extended preset is not shipped yet '
                              '(give --extended FILE)'))
            else:
                steps.append((name, shared + trials + ['--controller', 'table1', '--controller',
                                                       extended], ''))
        elif name == 'baselines':
            tables = ['table1'] + ([extended] if extended else [])
            note = '' if extended else ('the extended controller left out: the preset is not '
                                        'shipped (give --extended FILE)')
            steps.append((name, shared + trials + ['--controllers', ','.join(
                tables + ['strombom', 'strombom_arc'])], note))
        else:
            steps.append((name, shared + trials, ''))
    return steps


def run_figure(name: str, argv: list[str]) -> int:
    from ..cli import ArgumentParser
    from ..analysis.figures import figure_module
    mod = figure_module(name)
    parser = ArgumentParser(prog=f'shepherd figure {name}')
    mod.add_arguments(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit:
        raise ConfigError(f'figure {name}: the report built invalid options {argv}') from None
    args.figure = name
    from ..analysis.figures.common import cluster_summary
    from ..analysis.figures.options import options_for
    opts = options_for(mod, args)
    status = mod.run(opts) or 0
    cluster_summary(opts)
    return status


def run(args) -> int:
    opts = ReportOptions.from_args(args)
    if opts.from_results is not None:
        return from_results(opts)
    return simulate(opts)


def _folder(opts: ReportOptions, default: str) -> Path:
    from ..analysis.figures.paths import figures_dir
    out = opts.out or figures_dir() / default
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f'cannot create report folder {str(out)!r}: {exc.strerror}') from None
    return out


def _write(out: Path, blocks, mode: str, t0: float) -> None:
    from ..analysis.figures.report_block import summary_text
    from ..analysis.figures.report_index import write_index
    from ..analysis.figures.report_page import write_page
    index = write_index(out, blocks, mode=mode, total=time.perf_counter() - t0)
    write_page(out, blocks, mode=mode)
    print(f'wrote {index} and {out / "report.html"} ({time.perf_counter() - t0:.0f} s, '
          f'{len([b for b in blocks if b.pictures])} figures; {summary_text(blocks)})')


def from_results(opts: ReportOptions) -> int:
    """Build the report from the results in opts.from_results, simulating nothing."""
    from ..analysis.figures.report_results import blocks
    t0 = time.perf_counter()
    out = _folder(opts, 'report-results')
    found = blocks(opts.from_results, out)
    mode = (f'Built from the shipped results in {opts.from_results}/ without simulating; '
            'each figure names the command, machine and date of its numbers')
    _write(out, found, mode, t0)
    return 0


def simulate(opts: ReportOptions) -> int:
    """Simulate every figure of the plan into one folder, then write the pages."""
    import datetime

    from shepherd_sim.errors import ShepherdError

    from ..analysis.figures import claims
    from ..analysis.figures.paths import data_dir, figures_dir
    from ..analysis.figures.report_block import Block, FULL_NOTE, machine, QUICK_NOTE
    from ..analysis.figures.report_index import data_files, pictures
    from ..distributed.cluster import check_options, connect, runtime_env
    check_options(opts.cluster)
    if opts.cluster.address:     # once, before any figure; an unreachable address stops here
        connect(opts.cluster.address, env=runtime_env(opts.cluster.runtime_env))
    out = _folder(opts, 'report-quick' if opts.quick else 'report')
    cache = opts.cache or data_dir(figures_dir())
    steps = plan(opts, out, cache)
    t0 = time.perf_counter()
    blocks, failed = [], 0
    for k, (name, argv, note) in enumerate(steps, 1):
        title = TITLES.get(name, name)
        if argv is None:
            print(f'[{k}/{len(steps)}] figure {name}: {note}', file=sys.stderr)
            blocks.append(Block(name=name, title=title, note=note))
            continue
        cmd = shlex.join(['shepherd', 'figure', name] + argv)
        print(f'[{k}/{len(steps)}] {cmd}', file=sys.stderr)
        t = time.perf_counter()
        error = None
        try:
            status = run_figure(name, argv)
            if status:
                error = f'exit status {status}'
        except ShepherdError as exc:
            error = ' '.join(str(exc).split())
        if error:
            failed += 1
            print(f'shepherd report: figure {name} failed: {error}', file=sys.stderr)
        check = claims.checks_of(name)
        rows = tuple(check(claims.Results.folder(out, preview=opts.quick))) \
            if check and not error else ()
        day = datetime.date.today().isoformat()
        blocks.append(Block(name=name, title=title, pictures=tuple(pictures(out, name)),
                            data=tuple(data_files(out, name)), command=cmd,
                            made=f'{machine()}, {day}', note=note, error=error, claims=rows,
                            seconds=time.perf_counter() - t))
    _write(out, blocks, QUICK_NOTE if opts.quick else FULL_NOTE, t0)
    return 1 if failed else 0
