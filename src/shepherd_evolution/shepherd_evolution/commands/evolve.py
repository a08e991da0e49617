"""`shepherd evolve`: the paper's CMA-ES experiment (Optimization Method, Results).

Config precedence: paper defaults < --quick < --config FILE < explicit options. With
--resume the saved DIR/config.yaml is the base and options may not change it.
"""
from __future__ import annotations

import sys

from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ShepherdError

# option -> dotted config key
OPTIONS = {'runs': 'runs', 'generations': 'generations', 'trials': 'trials',
           'popsize': 'popsize', 'sigma0': 'sigma0', 'post_trials': 'post_trials',
           'seed': 'seed', 'engine': 'engine', 'sensor': 'scenario.sensor_states',
           'shepherds': 'scenario.n_shepherds', 'sheep': 'scenario.n_sheep',
           'duration': 'scenario.duration'}


def add_arguments(parser):
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='run directory (must be empty or missing unless --resume)')
    parser.add_argument('--runs', type=int, metavar='R', help='independent evolutions (30)')
    parser.add_argument('--generations', type=int, metavar='G', help='generations per run (80)')
    parser.add_argument('--trials', type=int, metavar='N', help='trials per candidate (50)')
    parser.add_argument('--sensor', type=int, choices=(4, 6),
                        help='sensor states: 4 (Eq. 1, 8 genes) or 6 (Eq. 8, 12 genes); 4')
    parser.add_argument('--shepherds', type=int, metavar='M', help='shepherds m (10)')
    parser.add_argument('--sheep', type=int, metavar='N', help='sheep n (20)')
    parser.add_argument('--duration', type=float, metavar='S', help='trial length T, s (1500)')
    parser.add_argument('--popsize', type=int, metavar='L', help='CMA-ES lambda (20)')
    parser.add_argument('--sigma0', type=float, metavar='S', help='CMA-ES sigma^(0) (0.72)')
    parser.add_argument('--post-trials', type=int, metavar='K',
                        help='post-evaluation trials per final best (100; 0 = none)')
    parser.add_argument('--seed', type=int, metavar='S', help='base seed of the experiment (1)')
    parser.add_argument('--engine', choices=ENGINES, help='simulation engine (fast)')
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help='override a scenario or world key, e.g. --set sheep_u=0 '
                             '(repeatable)')
    parser.add_argument('--config', metavar='FILE.yaml',
                        help='EvolutionConfig YAML or evolution_node parameter file')
    parser.add_argument('--quick', action='store_true',
                        help='tiny smoke-test experiment: 2 runs x 3 generations x 10 trials, '
                             'popsize 6, m=4, n=8, 60 s')
    parser.add_argument('--jobs', type=int, metavar='N', help='engine threads (all cores)')
    parser.add_argument('--resume', action='store_true',
                        help='continue the (killed) experiment in --out')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    from ..distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)


def resolve(args):
    """(EvolutionConfig, resume?) from the options."""
    from pathlib import Path

    from ..config import EvolutionConfig
    from ..experiment import QUICK, load_config_dict, merge, saved_config
    from ..node_params import unflatten

    given = {OPTIONS[k]: getattr(args, k) for k in OPTIONS if getattr(args, k) is not None}
    given.update(_set_items(args.set))
    saved = saved_config(Path(args.out)) if args.resume else None
    if saved is not None:
        if args.quick or args.config:
            raise ShepherdError('--resume uses the saved config.yaml; drop --quick/--config')
        base = saved.to_dict()
    else:
        base = EvolutionConfig().to_dict()
        if args.quick:
            base = merge(base, QUICK)
        if args.config:
            base = merge(base, load_config_dict(args.config))
    return EvolutionConfig.from_dict(merge(base, unflatten(given)))


def _set_items(items) -> dict:
    """--set KEY=VALUE items as dotted config keys (scenario.KEY or scenario.world.KEY)."""
    import dataclasses

    import yaml
    from shepherd_sim.config import ScenarioConfig, WorldConfig
    scenario = {f.name for f in dataclasses.fields(ScenarioConfig)} - {'world'}
    world = {f.name for f in dataclasses.fields(WorldConfig)}
    out = {}
    for item in items:
        key, sep, value = item.partition('=')
        key = key.strip()
        if not sep:
            raise ShepherdError(f'--set {item!r} must be KEY=VALUE')
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ShepherdError(f'--set {item!r}: the value is not valid YAML') from None
        if key in scenario:
            out[f'scenario.{key}'] = value
        elif key in world:
            out[f'scenario.world.{key}'] = value
        else:
            raise ShepherdError(f'--set: unknown key {key!r} (scenario or world keys only)')
    return out


def run(args) -> int:
    from pathlib import Path

    from ..distributed.cluster import ClusterOptions, check_options

    if args.jobs is not None and args.jobs < 1:
        raise ShepherdError(f'--jobs {args.jobs} must be >= 1')
    cluster = ClusterOptions.from_args(args)
    check_options(cluster)
    cfg = resolve(args)
    out = Path(args.out)

    from ..evaluation import EngineEvaluator
    from ..experiment import completed_generations, prepare, run_experiment

    extra = {'jobs': args.jobs}
    if cluster.address:
        from ..distributed.cluster import cluster_engine
        engine = cluster_engine(cluster, cfg.engine)   # connect before touching --out
        extra['cluster'] = {'address': cluster.address, 'task_cpus': cluster.task_cpus,
                            'chunk': cluster.chunk, 'runtime_env': cluster.runtime_env}
    cfg = prepare(out, cfg, resume=args.resume, extra=extra)
    done = completed_generations(out, cfg) if args.resume else 0
    if cluster.address:
        return _run_on_cluster(args, cfg, out, done, engine)
    evaluate = EngineEvaluator(cfg.scenario, cfg.engine, args.jobs)
    total = cfg.runs * cfg.generations
    bar = _progress(total, done, args.quiet)

    def progress(rec):
        bar.set_postfix_str(f'run {rec.run + 1}/{cfg.runs} gen {rec.generation}/'
                            f'{cfg.generations} best {rec.best:.4g}', refresh=False)
        bar.update(1)

    try:
        res = run_experiment(cfg, out, evaluate, resume=args.resume, progress=progress)
    finally:
        bar.close()
    _print_result(cfg, out, res)
    return 0


def _run_on_cluster(args, cfg, out, done, engine) -> int:
    """Every run at once, one CMA-ES driver thread per run; one bar over the cluster's trials."""
    from ..evaluation import EngineEvaluator
    from ..experiment import run_experiment

    per_gen = cfg.popsize * cfg.trials
    total = cfg.runs * (cfg.generations * per_gen + cfg.post_trials)
    bar = _progress(total, done * per_gen, args.quiet, unit='trial')
    engine.on_trials = bar.update
    engine.concurrency = cfg.runs       # chunks sized for all runs' generations at once
    bar.set_description(f'evolve on {engine.describe()}')
    gens = [done]

    def progress(rec):
        gens[0] += 1
        if gens[0] >= cfg.runs * cfg.generations:
            engine.concurrency = 1      # the post-evaluation: one call
        bar.set_postfix_str(f'{gens[0]}/{cfg.runs * cfg.generations} generations, '
                            f'run {rec.run + 1} gen {rec.generation} best {rec.best:.4g}',
                            refresh=False)

    try:
        res = run_experiment(cfg, out, EngineEvaluator(cfg.scenario, engine),
                             resume=args.resume, progress=progress, concurrent=True)
    finally:
        bar.close()
    _print_result(cfg, out, res)
    print(engine.summary())
    return 0


def _print_result(cfg, out, res) -> None:
    chosen = res.results[res.best]
    line = f'best: run {chosen.run}, final fitness {chosen.final_fitness:.4g}'
    if res.post:
        p = res.post[res.best]
        line += (f'; post-evaluation over {cfg.post_trials} trials: fitness '
                 f'{p.fitness_mean:.4g}, success {p.success_mean:.3f}')
    print(line)
    print(f'wrote {out / "best.yaml"}')


def _progress(total, done, quiet, unit='gen'):
    from tqdm import tqdm
    return tqdm(total=total, initial=done, unit=unit, desc='evolve', file=sys.stderr,
                disable=quiet, dynamic_ncols=True, smoothing=0.1)
