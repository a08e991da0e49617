"""Soak: one sim_node process through many reset_world + full trials, m changing every reset.

    source scripts/env.sh && python benchmarks/bench_soak.py [--trials 200] [--duration 2]

Starts one sim_node and one controller_container with the largest m, then runs --trials
trials: reset_world (seed i, m cycling through --shepherds, --sheep sheep) and simulate_steps
to the end. Samples the sim process's resident memory (VmRSS), open file descriptors and
threads, the sim node's publishers and subscriptions (graph) and the wall time of each trial.
Prints the first and last --window trials side by side and the change; any growth from the
first to the last window is a leak.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import sys
import time

from shepherd_evolution import bringup


def proc_status(pid: int) -> dict:
    """VmRSS (MiB), threads and open file descriptors of a process."""
    fields = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, value = line.partition(':')
        fields[key] = value.strip()
    return {'rss': int(fields['VmRSS'].split()[0]) / 1024, 'threads': int(fields['Threads']),
            'fds': len(os.listdir(f'/proc/{pid}/fd'))}


def endpoints(client, namespace: str) -> tuple[int, int]:
    node = client.node
    ns = bringup.absolute(namespace)
    pubs = node.get_publisher_names_and_types_by_node('sim_node', ns)
    subs = node.get_subscriber_names_and_types_by_node('sim_node', ns)
    return len(pubs), len(subs)


def soak(trials: int, shepherds: list[int], sheep: int, duration: float, namespace: str):
    """Run the trials; yield one sample dict per trial."""
    params = {'n_shepherds': shepherds[0], 'n_sheep': sheep, 'duration': float(duration),
              'seed': 0}
    with bringup.Bringup() as graph:
        sim = graph.start('sim_node', bringup.sim_command(namespace, params))
        for name, argv in bringup.controller_commands('container', max(shepherds), namespace,
                                                      {'controller': 'table1'}):
            graph.start(name, argv)
        with bringup.SimClient(namespace, check=graph.check, name='bench_soak') as client:
            client.wait_ready(shepherds[0], timeout=120.0)
            for i in range(trials):
                m = shepherds[i % len(shepherds)]
                t0 = time.perf_counter()
                reply = client.reset(i, n_shepherds=m, n_sheep=sheep)
                if not reply.success:
                    raise RuntimeError(f'reset_world failed: {reply.message}')
                result = client.simulate(0)
                seconds = time.perf_counter() - t0
                if not result.success:
                    raise RuntimeError(f'trial {i}: {result.message}')
                pubs, subs = endpoints(client, namespace)
                yield dict(proc_status(sim.pid), trial=i, m=m, seconds=seconds,
                           ticks=result.tick, missed=result.trial.missed_deadlines,
                           pubs=pubs, subs=subs)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=200)
    parser.add_argument('--shepherds', type=int, nargs='+', default=[3, 5, 2, 4])
    parser.add_argument('--sheep', type=int, default=6)
    parser.add_argument('--duration', type=float, default=2.0, help='s per trial')
    parser.add_argument('--window', type=int, default=10, help='trials averaged per end')
    args = parser.parse_args(argv)
    rows = []
    for row in soak(args.trials, args.shepherds, args.sheep, args.duration,
                    f'soak_{os.getpid()}'):
        rows.append(row)
        if row['trial'] % 20 == 0:
            print(f'trial {row["trial"]:4d}: m = {row["m"]}, {row["seconds"]:.3f} s, '
                  f'RSS {row["rss"]:.1f} MiB, {row["pubs"]} publishers, {row["subs"]} '
                  f'subscriptions, {row["fds"]} fds, {row["threads"]} threads', flush=True)
    k = min(args.window, len(rows) // 3)
    half = len(rows) // 2
    first, mid, last = rows[:k], rows[half - k // 2:half - k // 2 + k], rows[-k:]
    print(f'{len(rows)} trials ({args.duration:g} s, m in {args.shepherds}, n = {args.sheep}); '
          f'median of trials 0-{k - 1}, {mid[0]["trial"]}-{mid[-1]["trial"]} and '
          f'{last[0]["trial"]}-{last[-1]["trial"]}; endpoints compared at the same m.')
    print('  The sim keeps a history per topic (transient local: 5000 world_state and /clock, '
          '1000 of the others), which fills first; growth after that is a leak.')
    for key, unit in (('rss', 'MiB'), ('seconds', 's'), ('fds', ''), ('threads', '')):
        a, b, c = (statistics.median(r[key] for r in w) for w in (first, mid, last))
        print(f'  {key:>8}: {a:10.3f} -> {b:10.3f} -> {c:10.3f} {unit:3s} (second half '
              f'{c - b:+.3f}, x{c / b:.3f})')
    for key in ('pubs', 'subs'):
        by_m = {}
        for r in first + last:
            by_m.setdefault(r['m'], []).append(r[key])
        same = all(len(set(v)) == 1 for v in by_m.values())
        print(f'  {key:>8}: ' + ', '.join(f'm={m}: {sorted(set(v))}' for m, v in
                                         sorted(by_m.items()))
              + ('' if same else '  (CHANGED)'))
    print(f'missed deadlines: {sum(r["missed"] for r in rows)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
