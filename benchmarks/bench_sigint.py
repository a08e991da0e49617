"""How fast SIGINT ends a sim_node while reset_world builds a large world.

    source scripts/env.sh && python benchmarks/bench_sigint.py [--runs 5] [--hogs 0]

Starts a sim_node (start_radius 10 m) in a ROS domain of its own, asks reset_world for 4998
sheep (the largest world there is: n_shepherds + n_sheep = MAX_AGENTS - 1), waits until the
reset is half-way, sends SIGINT and times the node's exit; then the same without a reset
under way. `--hogs N` keeps N CPU-bound processes running meanwhile (N = cores: one per core).
Prints the machine, the date, every run and the medians. The issue's bound is 2 s.
"""
from __future__ import annotations

import argparse
import datetime
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import tempfile
import time

SHEEP = 4998
SIM = {'n_shepherds': 1, 'n_sheep': 2, 'duration': 1.0, 'seed': 1, 'start_radius': 10.0}


def one_exit(env, domain_id, logs, during_reset: bool) -> tuple[float, float]:
    """Return (s from SIGINT to the node's exit, s the reset takes on its own)."""
    from shepherd_evolution import bringup
    from shepherd_msgs.srv import ResetWorld
    namespace = f'/sigint{os.getpid()}'
    with bringup.Bringup(env, log_dir=logs, grace=5.0) as graph:
        graph.start('sim_node', bringup.sim_command(namespace, SIM))
        client = bringup.SimClient(namespace, domain_id=domain_id, name='bench_sigint')
        try:
            client.spin_until(lambda: client.missing(0) == [], 90.0, 'the sim node')
            t0 = time.monotonic()
            done = client._reset.call_async(ResetWorld.Request(seed=3, n_sheep=SHEEP))
            client.spin_until(done.done, 120.0, 'the first reset')
            build = time.monotonic() - t0
            if during_reset:
                client._reset.call_async(ResetWorld.Request(seed=4, n_sheep=SHEEP))
                client.spin_for(build / 2)
            sim = graph.children['sim_node']
            t0 = time.monotonic()
            sim.signal(signal.SIGINT)
            code = sim.popen.wait(timeout=120)
            took = time.monotonic() - t0
            if code != 0:
                raise SystemExit(f'bench_sigint: sim_node exited with {code}')
            return took, build
        finally:
            client.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=5, help='runs of each case (5)')
    parser.add_argument('--hogs', type=int, default=0, help='CPU-bound processes beside (0)')
    args = parser.parse_args(argv)
    if args.runs < 1 or args.hogs < 0:
        parser.error('--runs must be >= 1 and --hogs >= 0')
    from shepherd_evolution import bringup
    from shepherd_evolution.analysis.engine_study import machine_summary
    print(f'machine: {machine_summary()}; {datetime.date.today().isoformat()}; load average '
          f'{os.getloadavg()[0]:.2f}; command: python benchmarks/bench_sigint.py '
          f'{" ".join(argv if argv is not None else sys.argv[1:])}'.rstrip(), flush=True)
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            for _ in range(args.hogs)]
    results = {True: [], False: []}
    try:
        with bringup.claim_domain_ids(1) as (domain_id,), \
                tempfile.TemporaryDirectory(prefix='bench-sigint-') as logs:
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                       ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
            for k in range(args.runs):
                for during in (True, False):
                    took, build = one_exit(env, domain_id, Path(logs) / f'{k}_{int(during)}',
                                           during)
                    results[during].append(took)
                    what = 'during a reset' if during else 'idle          '
                    print(f'run {k + 1}: SIGINT {what} -> exit in {took:.2f} s (the reset of '
                          f'{SHEEP} sheep takes {build:.2f} s)', flush=True)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    for during, label in ((True, 'during a reset'), (False, 'idle')):
        xs = results[during]
        print(f'{label}: median {statistics.median(xs):.2f} s, max {max(xs):.2f} s '
              f'({len(xs)} runs, {args.hogs} CPU hog(s))')
    return 0 if max(results[True]) <= 2.0 else 1


if __name__ == '__main__':
    sys.exit(main())
