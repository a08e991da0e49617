"""Cost of the Ray path: one generation in-process and on a cluster, and the paper's protocol.

    source scripts/env.sh && python benchmarks/bench_cluster.py [--trials 10] [--duration 300]

One generation: lambda = 20 candidates (the first CMA-ES population) x N trials of m = 10
shepherds and n = 20 sheep, evaluated exactly as `shepherd evolve` does, (1) in-process on
all cores, (2) with `--cluster local` (a private Ray instance, one 1-CPU task per chunk) and
(3) on a simulated 2-node cluster (ray.cluster_utils, the cores split between two nodes).
Each pair is timed A/B interleaved, `--repeats` times, after one warm-up of each; the ratio
of the medians is the overhead (target <= 1.10 for `--cluster local`). Every cluster
result is checked to equal the in-process one.

The projection of the paper's protocol (30 runs x 80 generations x 20 x 50 trials of
1500 s, then 30 x 100 post-evaluation trials) on K nodes of c cores: the 30 runs proceed
together, so a generation round is 30,000 trials over P = K c CPUs, at least one trial
long: wall = overhead x t_trial x (80 ceil(30000 / P) + ceil(3000 / P)), with t_trial the
measured core-seconds of one 1500-s trial (from the in-process CPU time, i.e. idle cores;
the wall-clock figure under the current load is printed beside it).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time

import numpy as np

os.environ.setdefault('RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER', '0')   # loopback only

from shepherd_evolution.config import EvolutionConfig  # noqa: E402
from shepherd_evolution.evaluation import EngineEvaluator  # noqa: E402
from shepherd_evolution.evolve import generation_seeds, new_strategy  # noqa: E402
from shepherd_sim import paper  # noqa: E402

TARGET = 1.10
PROTOCOL = {'runs': 30, 'generations': 80, 'popsize': 20, 'trials': 50, 'post_trials': 100}


def cpu_seconds() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(evaluate, genomes, seeds):
    t0, c0 = time.perf_counter(), cpu_seconds()
    fit, succ = evaluate(genomes, seeds, per_trial=True)
    return time.perf_counter() - t0, cpu_seconds() - c0, fit


def compare(local, remote, genomes, seeds, repeats):
    """Interleaved A/B: medians of wall (and in-process CPU) seconds; equality checked."""
    timed(local, genomes, seeds)
    _, _, ref = timed(local, genomes, seeds)
    _, _, got = timed(remote, genomes, seeds)
    if not np.array_equal(ref, got):
        raise SystemExit('bench_cluster: the cluster result differs from the in-process one')
    a, b, cpu = [], [], []
    for _ in range(repeats):
        w, c, _ = timed(local, genomes, seeds)
        a.append(w)
        cpu.append(c)
        w, _, got = timed(remote, genomes, seeds)
        b.append(w)
        if not np.array_equal(ref, got):
            raise SystemExit('bench_cluster: the cluster result differs from the in-process one')
    return statistics.median(a), statistics.median(b), statistics.median(cpu)


def projection(t_trial, overhead, nodes, cores):
    p = PROTOCOL
    per_round = p['runs'] * p['popsize'] * p['trials']
    post = p['runs'] * p['post_trials']
    out = {}
    for k in nodes:
        for c in cores:
            P = k * c
            out[f'{k}x{c}'] = overhead * t_trial * (
                p['generations'] * math.ceil(per_round / P) + math.ceil(post / P))
    return out


def hours(s: float) -> str:
    return f'{s / 3600:.1f} h' if s >= 3600 else f'{s / 60:.0f} min'


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--trials', type=int, default=10, help='trials per candidate (default: 10)')
    ap.add_argument('--duration', type=float, default=300.0,
                    help='simulated seconds per trial in the sample (default: 300)')
    ap.add_argument('--repeats', type=int, default=3, help='A/B pairs per comparison (3)')
    ap.add_argument('--nodes', default='1,2,4,8,16,30', help='K of the projection')
    ap.add_argument('--cores', default='2,8,32', help='c of the projection')
    ap.add_argument('--no-two-node', action='store_true', help='skip the simulated 2-node case')
    ap.add_argument('--json', action='store_true', help='print one JSON line')
    args = ap.parse_args(argv)
    if args.trials < 1 or args.repeats < 1 or not args.duration > 0:
        ap.error('--trials and --repeats must be >= 1 and --duration > 0')
    import ray

    from shepherd_evolution.distributed.cluster import connect
    from shepherd_evolution.distributed.ray_evaluator import ClusterEngine

    full = EvolutionConfig()
    cfg = EvolutionConfig.from_dict(dict(full.to_dict(), trials=args.trials, scenario=dict(
        full.scenario.to_dict(), duration=args.duration)))
    genomes = np.array(new_strategy(cfg, 0).ask())
    seeds = generation_seeds(cfg, 0, 0)
    cores = os.cpu_count() or 1
    local = EngineEvaluator(cfg.scenario, 'fast', cores)
    r = {'sample_trials': int(seeds.size), 'sample_duration_s': args.duration, 'cores': cores,
         'load_start': os.getloadavg()[0], 'repeats': args.repeats}

    temp = tempfile.mkdtemp(prefix='rb', dir='/tmp')
    try:
        connect('local', num_cpus=cores, temp_dir=temp)
        a, b, cpu = compare(local, EngineEvaluator(cfg.scenario, ClusterEngine()), genomes,
                            seeds, args.repeats)
        ray.shutdown()
        r.update(inprocess_s=a, local_s=b, local_ratio=b / a, inprocess_cpu_s=cpu)
        if not args.no_two_node:
            from ray.cluster_utils import Cluster
            node = {'node_ip_address': '127.0.0.1', 'temp_dir': temp, 'include_dashboard': False}
            half = max(1, cores // 2)
            cluster = Cluster(initialize_head=True, head_node_args={
                **node, 'num_cpus': half, '_system_config': {'worker_niceness': 0}})
            cluster.add_node(num_cpus=max(1, cores - half), **node)
            cluster.wait_for_nodes()
            ray.init(address=cluster.address, log_to_driver=False, logging_level='warning')
            engine = ClusterEngine()
            a2, b2, _ = compare(local, EngineEvaluator(cfg.scenario, engine), genomes, seeds,
                                args.repeats)
            r.update(inprocess2_s=a2, two_node_s=b2, two_node_ratio=b2 / a2,
                     two_node_trials=dict(engine.stats.trials))
            ray.shutdown()
            cluster.shutdown()
    finally:
        shutil.rmtree(temp, ignore_errors=True)

    scale = paper.T_TRIAL / args.duration
    t_idle = r['inprocess_cpu_s'] / seeds.size * scale        # core-s of one 1500-s trial
    t_wall = r['inprocess_s'] * cores / seeds.size * scale
    over = max(1.0, r['local_ratio'])
    nodes = [int(x) for x in args.nodes.split(',')]
    cs = [int(x) for x in args.cores.split(',')]
    r.update(trial_core_s_idle=t_idle, trial_core_s_wall=t_wall, overhead_used=over,
             projection_s=projection(t_idle, over, nodes, cs), ok=r['local_ratio'] <= TARGET,
             load_end=os.getloadavg()[0])
    if args.json:
        print(json.dumps(r))
        return 0
    print(f'{cores} cores, load {r["load_start"]:.1f} -> {r["load_end"]:.1f} (shared machine); '
          f'one generation = {seeds.size} trials of {args.duration:g} s, median of '
          f'{args.repeats} interleaved pairs:')
    print(f'  in-process {r["inprocess_s"]:.2f} s, --cluster local {r["local_s"]:.2f} s: '
          f'overhead ratio {r["local_ratio"]:.3f} '
          f'({"within" if r["ok"] else "OVER"} the {TARGET:.2f} target)')
    if 'two_node_s' in r:
        split = ', '.join(f'{v}' for v in sorted(r['two_node_trials'].values()))
        print(f'  in-process {r["inprocess2_s"]:.2f} s, simulated 2-node cluster '
              f'{r["two_node_s"]:.2f} s: ratio {r["two_node_ratio"]:.3f} '
              f'(trials per node over the timed calls: {split})')
    print(f'one 1500-s trial: {t_idle:.3f} core-s on idle cores ({t_wall:.3f} core-s of wall '
          f'under this load); the paper\'s protocol ({PROTOCOL["runs"]} x '
          f'{PROTOCOL["generations"]} x {PROTOCOL["popsize"]} x {PROTOCOL["trials"]} trials '
          f'+ post-evaluation), overhead {over:.3f}:')
    print('  K nodes x c cores: ' + ', '.join(f'{k}: {hours(v)}'
                                              for k, v in r['projection_s'].items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
