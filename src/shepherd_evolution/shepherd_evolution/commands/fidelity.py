"""`shepherd fidelity`: the evidence table of docs/FIDELITY.md."""
from __future__ import annotations

from pathlib import Path
import sys

from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ConfigError


def add_arguments(parser):
    parser.add_argument('--trials', type=int, default=100,
                        help='trials per variant (default: 100)')
    parser.add_argument('--seed', type=int, default=1,
                        help='base seed, the same for every variant')
    parser.add_argument('--controller', default='table1', help='preset or YAML (default: table1)')
    parser.add_argument('--variants', nargs='+', metavar='NAME',
                        help='variants to run (default: all; see --list)')
    parser.add_argument('--list', action='store_true', help='list the variants and exit')
    parser.add_argument('--csv', type=Path, help='write the table as CSV here')
    parser.add_argument('--engine', choices=ENGINES, default='fast')
    from ..distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)


def run(args) -> int:
    from shepherd_controller.presets import load_controller

    from ..analysis.fidelity import VARIANTS, run_variant, write_csv
    if args.list:
        for name, (desc, _) in VARIANTS.items():
            print(f'{name:24s} {desc}')
        return 0
    names = args.variants or list(VARIANTS)
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise ConfigError(f'unknown variant {unknown[0]!r}; see shepherd fidelity --list')
    if args.trials < 1:
        raise ConfigError(f'--trials={args.trials} must be >= 1')
    from ..distributed.cluster import ClusterOptions, cluster_engine
    controller = load_controller(args.controller)
    cluster = cluster_engine(ClusterOptions.from_args(args), args.engine)
    print('| variant | what changes | success % (mean +- sd) | spread cm | centroid-goal cm |')
    print('|---|---|---|---|---|')
    if cluster is not None:       # every variant at once; the table when all are back
        from tqdm import tqdm

        from ..analysis.fidelity import run_variants_on_cluster
        with tqdm(total=len(names) * args.trials, unit='trial', file=sys.stderr,
                  desc=f'fidelity on {cluster.describe()}', dynamic_ncols=True) as bar:
            results = run_variants_on_cluster(names, controller, args.trials, args.seed,
                                              cluster, progress=lambda n: bar.update(n - bar.n))
    else:
        results = (run_variant(name, controller, args.trials, args.seed, args.engine)
                   for name in names)
    rows = []
    for r in results:
        rows.append(r)
        print(f'| {r.name} | {r.description} | {100 * r.success_mean:.1f} +- '
              f'{100 * r.success_std:.1f} | {100 * r.spread_mean:.0f} | '
              f'{100 * r.centroid_distance_mean:.0f} |', flush=True)
        if args.csv:
            write_csv(rows, args.csv)
    print(f'({args.trials} trials per variant, controller {controller.name or args.controller}, '
          f'seed {args.seed}, m=10, n=20, 1500 s)', file=sys.stderr)
    if cluster is not None:
        print(cluster.summary(), file=sys.stderr)
    return 0
