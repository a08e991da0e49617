"""Fuzz the running graph with Hypothesis (tests/ros/fuzz.py), then check a normal trial.

A bounded run for CI (about a minute: EXAMPLES examples of up to STEPS inputs each, the
examples fixed by derandomize); benchmarks/bench_fuzz.py runs the same machine for longer.
The graph runs in a ROS domain of its own.
"""
from hypothesis import HealthCheck, settings
from hypothesis.stateful import run_state_machine_as_test

from tests.ros.fuzz import machine, reference_trial, Target

EXAMPLES = 12
STEPS = 25
SIM = {'n_shepherds': 2, 'n_sheep': 3, 'duration': 2.0, 'seed': 3, 'timeout': 0.2,
       'lost_after': 4.0}


def test_fuzzed_graph_stays_alive_finite_and_then_gives_the_reference(
        make_graph, ref, other_domain_id):
    counts = ('n_shepherds', 'n_sheep', 'duration', 'seed')
    node_params = {k: v for k, v in SIM.items() if k not in counts}
    g = make_graph(shepherds=SIM['n_shepherds'], sheep=SIM['n_sheep'],
                   duration=SIM['duration'], seed=SIM['seed'], processes='separate',
                   domain_id=other_domain_id, sim_params=node_params, tag='fuzz')
    target = Target(g.graph, g.client, SIM, SIM['n_shepherds'])
    run_state_machine_as_test(machine(target), settings=settings(
        max_examples=EXAMPLES, stateful_step_count=STEPS, deadline=None, database=None,
        derandomize=True, suppress_health_check=list(HealthCheck)))
    print(f'fuzz: {target.inputs} inputs')
    assert target.inputs >= EXAMPLES
    reference_trial(target, ref.trial, g.scenario, g.seed)
