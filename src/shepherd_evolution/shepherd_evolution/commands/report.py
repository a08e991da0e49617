"""`shepherd report`: build every figure into one folder with an index.md.

The index lists the paper's figure numbers, the paper's statements beside our measured
numbers (figures/claims.py) and the exact `shepherd figure ...` command of each figure.
Figures share one cache folder (default figures/out/data), so a report reuses the cells of
earlier `shepherd figure` runs with the same settings and an interrupted report resumes.
"""
from __future__ import annotations

import shlex
import sys
import time

from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ConfigError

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
    parser.add_argument('--quick', action='store_true',
                        help='small, fast versions of every figure (a few minutes; CI)')
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='report folder (default: figures/out/report, --quick: '
                             'figures/out/report-quick)')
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
    parser.add_argument('--engine', choices=ENGINES, default='fast',
                        help='simulation engine (default: fast)')
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bars')
    from ..distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)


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


def plan(args, out, cache) -> list[tuple[str, list[str] | None, str]]:
    """[(figure, argv or None when skipped, note)] in the order of ORDER."""
    from ..analysis.figures import common, figure_module, figure_names
    names = figure_names()
    only = ORDER if args.only is None else tuple(x.strip() for x in args.only.split(','))
    bad = [x for x in only if x not in ORDER]
    if bad:
        raise ConfigError(f'--only: {bad[0]!r} is not one of {", ".join(ORDER)}')
    shared = ['--out', str(out), '--cache', str(cache), '--seed', str(args.seed),
              '--engine', args.engine]
    shared += ['--quick'] if args.quick else []
    shared += ['--jobs', str(args.jobs)] if args.jobs else []
    shared += ['--no-progress'] if args.no_progress else []
    from ..distributed.cluster import ClusterOptions
    shared += ClusterOptions.from_args(args).argv()
    for item in args.set:
        shared += ['--set', item]
    trials = ['--trials', str(args.trials)] if args.trials else []
    extended = args.extended or (common.EXTENDED if common.has_extended() else None)
    steps = []
    for name in only:
        if name not in names:
            steps.append((name, None, f'skipped: no figure module fig_{name}.py in this build'))
        elif name == '2':
            if args.evolution is None:
                steps.append((name, None, 'skipped: give --evolution RUN_DIR to include it'))
            else:
                argv = _run_dir_argv(figure_module('2'), args.evolution) + ['--out', str(out)]
                steps.append((name, argv, ''))
        elif name in ('3', '8'):
            if name == '8' and extended is None:
                steps.append((name, None, 'skipped: the extended preset is not shipped yet '
                                          '(give --extended FILE)'))
                continue
            ctrl = ['--controller', extended] if name == '8' and args.extended else []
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
    status = mod.run(args) or 0
    cluster_summary(args)
    return status


def run(args) -> int:
    from pathlib import Path

    from shepherd_sim.errors import ShepherdError

    from ..analysis.figures.paths import data_dir, figures_dir
    from ..analysis.figures.report_index import write_index
    from ..analysis.figures.report_page import write_page
    if args.trials is not None and args.trials < 1:
        raise ConfigError(f'--trials={args.trials} must be >= 1')
    from ..distributed.cluster import ClusterOptions, check_options, connect, runtime_env
    cluster = ClusterOptions.from_args(args)
    check_options(cluster)
    if cluster.address:          # once, before any figure; an unreachable address stops here
        connect(cluster.address, env=runtime_env(cluster.runtime_env))
    out = Path(args.out) if args.out else figures_dir() / ('report-quick' if args.quick
                                                           else 'report')
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f'cannot create report folder {str(out)!r}: {exc.strerror}') from None
    cache = Path(args.cache) if args.cache else data_dir(figures_dir())
    steps = plan(args, out, cache)
    t0 = time.perf_counter()
    done, failed = [], 0
    for k, (name, argv, note) in enumerate(steps, 1):
        cmd = None if argv is None else shlex.join(['shepherd', 'figure', name] + argv)
        if argv is None:
            print(f'[{k}/{len(steps)}] figure {name}: {note}', file=sys.stderr)
            done.append({'name': name, 'command': None, 'note': note, 'seconds': 0.0,
                         'error': None})
            continue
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
        done.append({'name': name, 'command': cmd, 'note': note,
                     'seconds': time.perf_counter() - t, 'error': error})
    index = write_index(out, done, quick=args.quick, titles=TITLES,
                        total=time.perf_counter() - t0)
    write_page(out, done, quick=args.quick, titles=TITLES)
    print(f'wrote {index} and {out / "report.html"} ({time.perf_counter() - t0:.0f} s, '
          f'{len([d for d in done if d["command"] and not d["error"]])} figures'
          f'{f", {failed} failed" if failed else ""})')
    return 1 if failed else 0
