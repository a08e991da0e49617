"""Fast (numba) vs pymunk engine on the paper's scenario, measured in one run.

    python benchmarks/bench_engines.py [--trials 40] [--pymunk-trials 2] [--duration 1500]

Prints numba compile/cache-load time (not counted), fast-engine trials/s on all cores (and
without contact resolution, to show its share),
pymunk trials/s on all cores, and their ratio. m = 10, n = 20, dt = 0.01 s, Table 1.
"""
import argparse
import os
import time

from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.engines import make_engine
from shepherd_sim.seeding import trial_seeds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=40)
    ap.add_argument('--pymunk-trials', type=int, default=2)
    ap.add_argument('--duration', type=float, default=paper.T_TRIAL)
    args = ap.parse_args()
    scn = ScenarioConfig(duration=args.duration)
    fast = make_engine('fast')
    t = time.perf_counter()
    fast.run(scn.replace(duration=1.0), paper.TABLE1, trial_seeds(0, 1))
    compile_s = time.perf_counter() - t
    t = time.perf_counter()
    fast.run(scn, paper.TABLE1, trial_seeds(1, args.trials))
    fast_rate = args.trials / (time.perf_counter() - t)
    # where the time goes: the same trials with robots passing through each other
    t = time.perf_counter()
    fast.run(scn.replace(collisions='none'), paper.TABLE1, trial_seeds(1, args.trials))
    free_rate = args.trials / (time.perf_counter() - t)
    ref = make_engine('pymunk')
    t = time.perf_counter()
    ref.run(scn, paper.TABLE1, trial_seeds(1, args.pymunk_trials))
    ref_rate = args.pymunk_trials / (time.perf_counter() - t)
    print(f'cores: {os.cpu_count()}, scenario m={scn.n_shepherds} n={scn.n_sheep} '
          f'{scn.duration:g} s, dt={scn.world.dt} s')
    print(f'numba compile / cache load (not counted): {compile_s:.1f} s')
    print(f'fast engine:   {fast_rate:8.2f} trials/s ({args.trials} trials)')
    print(f'fast, no contacts: {free_rate:8.2f} trials/s (contacts take '
          f'{100 * (1 - fast_rate / free_rate):.0f} % of the time)')
    print(f'pymunk engine: {ref_rate:8.3f} trials/s ({args.pymunk_trials} trials)')
    print(f'ratio fast / pymunk: {fast_rate / ref_rate:.0f}x')


if __name__ == '__main__':
    main()
