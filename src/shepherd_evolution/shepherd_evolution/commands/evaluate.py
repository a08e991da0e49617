"""`shepherd evaluate`: a controller on seeded trials, mean and std of success and fitness."""
from __future__ import annotations

import json
import math
import sys
import time

from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ConfigError

from ..scenario_args import add_scenario_arguments, scenario_from_args


def add_arguments(parser):
    parser.add_argument('--controller', default='table1',
                        help='preset name (table1, extended, strombom, strombom_arc, ...) or '
                             'controller YAML file (default: table1)')
    parser.add_argument('--trials', type=int, default=100, help='number of trials (default: 100)')
    parser.add_argument('--seed', type=int, default=1, help='base seed of the trials (default: 1)')
    parser.add_argument('--engine', choices=ENGINES, default='fast',
                        help='simulation engine (default: fast)')
    parser.add_argument('--jobs', type=int, default=None,
                        help='threads (fast) or processes (pymunk, enki); default: all cores')
    parser.add_argument('--json', action='store_true',
                        help='print one JSON object instead of text')
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bar')
    add_scenario_arguments(parser)
    from ..distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)


def kind_params(controller) -> dict:
    """Return a computing kind's parameters by name, JSON-safe (an infinite range as "inf")."""
    from shepherd_sim.kinds import PARAM_NAMES
    return {k: v if math.isfinite(v) else str(v) for k, v in zip(PARAM_NAMES, controller.params)}


def run(args) -> int:
    from shepherd_controller.presets import load_controller
    from shepherd_sim.engines import check_scenario, make_engine
    from shepherd_sim.seeding import trial_seeds
    from tqdm import tqdm

    if args.trials < 1:
        raise ConfigError(f'--trials={args.trials} must be >= 1')
    if args.jobs is not None and args.jobs < 1:
        raise ConfigError(f'--jobs={args.jobs} must be >= 1')
    from ..distributed.cluster import ClusterOptions, cluster_engine
    controller = load_controller(args.controller)
    scn = scenario_from_args(args, sensor_states=controller.sensor_states)
    check_scenario(args.engine, scn)
    cluster = cluster_engine(ClusterOptions.from_args(args), args.engine)
    engine = cluster or make_engine(args.engine, args.jobs)
    seeds = trial_seeds(args.seed, args.trials)
    t0 = time.perf_counter()
    bar = tqdm(total=args.trials, unit='trial', disable=args.no_progress or args.json,
               file=sys.stderr, desc=f'{controller.name or args.controller} m={scn.n_shepherds} '
                                     f'n={scn.n_sheep}')
    done = [0]

    def progress(n):
        bar.update(n - done[0])
        done[0] = n
    res = engine.run(scn, controller, seeds, progress=progress)
    bar.close()
    s = res.summary()
    params = {'kind': controller.kind, 'params': kind_params(controller)} \
        if hasattr(controller, 'kind') else {'values': list(controller.values)}
    s.update(controller=controller.name or args.controller, **params,
             engine=args.engine, seed=args.seed, n_shepherds=scn.n_shepherds, n_sheep=scn.n_sheep,
             sensor_states=scn.sensor_states, seconds=time.perf_counter() - t0)
    if cluster is not None:
        labels = cluster.node_labels()
        s['cluster'] = {'address': args.cluster, 'trials_per_node': {
            labels.get(k, k): v for k, v in cluster.stats.trials.items()}, 'cpus_per_node': {
            labels.get(k, k): v for k, v in cluster.node_cpus().items()}, 'nice_per_node': {
            labels.get(k, k): {'given': g, 'ran_at': n}
            for k, (g, n) in cluster.priority.items()}}
    if args.json:
        print(json.dumps(s))
        return 0
    sensing = f'{controller.kind} (world state)' if 'kind' in s else \
        f'{scn.sensor_states}-state sensor'
    print(f'controller {s["controller"]}: m={scn.n_shepherds} shepherds, n={scn.n_sheep} sheep, '
          f'{sensing}, {args.trials} trials of {scn.duration:g} s '
          f'({args.engine} engine, seed {args.seed})')
    print(f'success rate  {100 * s["success_mean"]:6.1f} % +- {100 * s["success_std"]:.1f} %  '
          '(sheep within the goal region at the end)')
    print(f'fitness F(T)  {s["fitness_mean"]:.4e} +- {s["fitness_std"]:.2e}  '
          '(Eq. 6, lower is better)')
    print(f'flock spread  {100 * s["spread_mean"]:6.1f} cm RMS; '
          f'centroid {100 * s["centroid_distance_mean"]:.1f} cm from the goal')
    print(f'time          {s["seconds"]:.1f} s ({args.trials / s["seconds"]:.1f} trials/s)')
    if cluster is not None:
        print(cluster.summary())
    return 0
