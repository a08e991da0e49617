"""Fuzz a running sim graph for long: the machine of tests/ros/fuzz.py, many more inputs.

    source scripts/env.sh && python benchmarks/bench_fuzz.py [--inputs 10000] [--steps 50]

Starts a sim_node and one controller_node per shepherd in a ROS domain of their own, then
runs the Hypothesis state machine of tests/ros/fuzz.py in batches (random seeds, --steps
inputs per example at most) until --inputs inputs were sent: random ResetWorld, StepWorld,
pause and SimulateSteps requests, parameter sets of every sim and controller parameter, and
WheelCommands, each followed by the invariants (alive, a parameter get answered within 2 s,
world_state finite, refusals one line). Prints the inputs tried, the wall time and every
failure with its shrunk example; finally a normal trial must give the in-process fitness F.
Exit status 1 if anything failed.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time
import traceback

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # tests.ros.fuzz: the machine the CI test runs too

SIM = {'n_shepherds': 2, 'n_sheep': 3, 'duration': 2.0, 'seed': 3, 'timeout': 0.2,
       'lost_after': 4.0}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--inputs', type=int, default=10000, help='inputs to send at least')
    parser.add_argument('--steps', type=int, default=50, help='inputs per example at most')
    parser.add_argument('--batch', type=int, default=20, help='examples per Hypothesis run')
    args = parser.parse_args(argv)
    if args.inputs < 1 or args.steps < 1 or args.batch < 1:
        parser.error('--inputs, --steps and --batch must be >= 1')
    from hypothesis import HealthCheck, settings
    from hypothesis.stateful import run_state_machine_as_test
    from shepherd_evolution import bringup
    from shepherd_sim.config import ScenarioConfig
    from tests.ros.conftest import reference
    from tests.ros.fuzz import machine, reference_trial, Target

    namespace = f'/fuzz{os.getpid()}'
    failures = []
    target = None
    t0 = time.monotonic()
    with bringup.claim_domain_ids(1) as (domain_id,), \
            tempfile.TemporaryDirectory(prefix='bench-fuzz-') as logs:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        with bringup.Bringup(env, log_dir=logs, grace=5.0) as graph:
            graph.start('sim_node', bringup.sim_command(namespace, SIM))
            for name, argv_ in bringup.controller_commands('separate', SIM['n_shepherds'],
                                                          namespace, {'controller': 'table1'}):
                graph.start(name, argv_)
            client = bringup.SimClient(namespace, domain_id=domain_id, check=graph.check,
                                       name='bench_fuzz')
            try:
                client.wait_ready(SIM['n_shepherds'], timeout=120.0)
                target = Target(graph, client, SIM, SIM['n_shepherds'])
                fuzz = machine(target)
                batches = 0
                while target.inputs < args.inputs:
                    batches += 1
                    try:
                        run_state_machine_as_test(fuzz, settings=settings(
                            max_examples=args.batch, stateful_step_count=args.steps,
                            deadline=None, database=None,
                            suppress_health_check=list(HealthCheck)))
                    except Exception:   # noqa: B902 (report every failure, go on)
                        failures.append(traceback.format_exc())
                        print(f'FAILURE after {target.inputs} inputs:\n{failures[-1]}',
                              flush=True)
                    print(f'{target.inputs} inputs, {batches} batches, '
                          f'{time.monotonic() - t0:.0f} s', flush=True)
                scn = ScenarioConfig(n_shepherds=SIM['n_shepherds'], n_sheep=SIM['n_sheep'],
                                     duration=SIM['duration'])
                try:
                    reference_trial(target, reference, scn, SIM['seed'])
                    print('after the fuzzing: a normal trial gives the in-process fitness F')
                except Exception:   # noqa: B902
                    failures.append(traceback.format_exc())
                    print(f'FAILURE of the trial after the fuzzing:\n{failures[-1]}')
            finally:
                client.close()
    elapsed = time.monotonic() - t0
    inputs = target.inputs if target is not None else 0
    print(f'inputs tried: {inputs}; failures: {len(failures)}; '
          f'wall time {elapsed:.0f} s ({inputs / elapsed:.1f} inputs/s)')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
