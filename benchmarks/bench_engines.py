"""Fast (numba), pymunk and Enki engines on the paper's scenario, measured in one run.

    python benchmarks/bench_engines.py [--trials 40] [--pymunk-trials 2] [--enki-trials 8]
                                       [--duration 1500] [--no-cold] [--no-limits]
                                       [--pymunk-only]

Prints the numba compile time into an empty cache and the cache-load time (neither counted:
the warm-up runs both kernel paths, one world per thread and lane groups, before anything is
timed), fast-engine trials/s on all cores, wall clock (and without contact resolution, to
show its share), pymunk trials/s on all cores, Enki trials/s on all cores (one process per
core, started and warmed before the timing; Enki with its camera and a solid goal), and the
ratios. m = 10, n = 20, dt = 0.01 s,
Table 1. The wall-clock rates are the figures; quote them only from an idle machine (load
below 0.5). A secondary line gives the rate from the CPU time of the engine's threads
divided by their number: an estimate, which on a loaded machine overstates what idle cores
give (threads that wait for a core cost no CPU time but still hold up the trial batch).

Then the limit analysis (engine_limits.py): every phase of the lane-group tick timed on one
thread on caged flocks at mid-trial, what each phase attains at best on this machine (vector
throughput for the sensor and the sheep forces, native C++ ports with the engine's digits for
the other phases, the contacts' dependent chain included) and the engine's share of that
attainable speed.
"""
import argparse
import os
import resource
import time

from shepherd_sim import lanes, paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.engines import make_engine
from shepherd_sim.seeding import trial_seeds

import engine_limits


def cpu_seconds() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def rates(engine, scn, trials):
    """Trials/s: wall clock, and from the CPU time of the engine's threads (an estimate)."""
    t, c = time.perf_counter(), cpu_seconds()
    engine.run(scn, paper.TABLE1, trial_seeds(1, trials))
    wall, cpu = time.perf_counter() - t, cpu_seconds() - c
    return trials / wall, trials / (cpu / engine.jobs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=40)
    ap.add_argument('--pymunk-trials', type=int, default=2)
    ap.add_argument('--enki-trials', type=int, default=8)
    ap.add_argument('--duration', type=float, default=paper.T_TRIAL)
    ap.add_argument('--no-cold', action='store_true', help='skip the cold-cache compile')
    ap.add_argument('--no-limits', action='store_true', help='skip the limit analysis')
    ap.add_argument('--pymunk-only', action='store_true',
                    help='time the pymunk engine alone (its trials/s and s per trial)')
    args = ap.parse_args()
    if args.pymunk_only:
        pymunk_alone(ScenarioConfig(duration=args.duration), args.pymunk_trials)
        return
    cold_s = None if args.no_cold else engine_limits.cold_compile_seconds()
    scn = ScenarioConfig(duration=args.duration)
    fast = make_engine('fast')
    t = time.perf_counter()
    fast.warm_up(scn)                # one world and lane groups: no kernel loads while timed
    compile_s = time.perf_counter() - t
    fast_rate, fast_idle = rates(fast, scn, args.trials)
    # where the time goes: the same trials with robots passing through each other
    free_rate, free_idle = rates(fast, scn.replace(collisions='none'), args.trials)
    ref = make_engine('pymunk')
    t = time.perf_counter()
    ref.run(scn, paper.TABLE1, trial_seeds(1, args.pymunk_trials))
    ref_rate = args.pymunk_trials / (time.perf_counter() - t)
    enki = make_engine('enki')
    enki_scn = scn.replace(goal_solid=True)
    enki.run(enki_scn.replace(duration=1.0), paper.TABLE1, trial_seeds(2, enki.jobs))  # warm
    enki_rate, _ = rates(enki, enki_scn, args.enki_trials)   # CPU time: in the workers
    print(f'cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} at the start '
          f'(quote figures only below 0.5), scenario m={scn.n_shepherds} n={scn.n_sheep} '
          f'{scn.duration:g} s, dt={scn.world.dt} s')
    if cold_s is not None:
        print(f'numba compile into an empty cache (not counted): {cold_s[0]:.1f} s wall, '
              f'{cold_s[1]:.1f} s CPU')
    print(f'numba cache load, both kernel paths (not counted): {compile_s:.1f} s')
    print(f'fast engine:   {fast_rate:8.2f} trials/s wall clock ({args.trials} trials)')
    print(f'fast, no contacts: {free_rate:8.2f} trials/s wall clock (contacts take '
          f'{100 * (1 - fast_rate / free_rate):.0f} % of the time)')
    print(f'  secondary, from the CPU time of the threads (an estimate, not a measurement): '
          f'{fast_idle:.2f} trials/s, no contacts {free_idle:.2f}')
    print(f'pymunk engine: {ref_rate:8.3f} trials/s ({args.pymunk_trials} trials)')
    print(f'enki engine:   {enki_rate:8.3f} trials/s wall clock ({args.enki_trials} trials, '
          f'{enki.jobs} processes)')
    print(f'ratio fast / pymunk: {fast_rate / ref_rate:.0f}x, fast / enki: '
          f'{fast_rate / enki_rate:.0f}x, enki / pymunk: {enki_rate / ref_rate:.1f}x')
    if not args.no_limits:
        limits(scn, fast_idle)


def pymunk_alone(scn, trials):
    """Print pymunk trials/s on all cores (a warm-up trial of 1 s first loads its kernels)."""
    ref = make_engine('pymunk')
    ref.run(scn.replace(duration=1.0), paper.TABLE1, trial_seeds(1, 1))
    load = os.getloadavg()[0]
    t = time.perf_counter()
    ref.run(scn, paper.TABLE1, trial_seeds(1, trials))
    wall = time.perf_counter() - t
    print(f'cores: {os.cpu_count()}, load average {load:.2f} at the start, scenario '
          f'm={scn.n_shepherds} n={scn.n_sheep} {scn.duration:g} s, dt={scn.world.dt} s')
    print(f'pymunk engine: {trials / wall:8.3f} trials/s ({trials} trials on {ref.jobs} '
          f'processes, {wall:.1f} s wall clock)')


def limits(scn, fast_rate):
    """Every phase of the engine's tick against what this machine allows (engine_limits.py)."""
    table = as_table(paper.TABLE1, scn.sensor_states)
    phases, limit = engine_limits.print_phases(scn, table, trial_seeds(1, lanes.LANES))
    cores = os.cpu_count()
    ticks = scn.ticks
    best = sum(ns for ns, _ in limit.values())
    print(f'  a whole trial takes {cores / fast_rate:.3f} s of one thread (CPU-time estimate); '
          f'{ticks} ticks at the attainable {best:.0f} ns per world would take '
          f'{ticks * best * 1e-9:.3f} s')


if __name__ == '__main__':
    main()
