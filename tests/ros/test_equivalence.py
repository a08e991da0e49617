"""A lockstep trial through real node processes is bit-identical to the in-process World."""
import numpy as np
import pytest


@pytest.mark.parametrize('processes, shepherds, executor', [
    ('container', 3, 'events'), ('separate', 4, 'events'),
    ('container', 3, 'single'),  # the fallback where rclpy has no EventsExecutor
])
def test_graph_trial_is_bit_identical_to_in_process(make_graph, ref, ros_env, processes,
                                                    shepherds, executor):
    env = dict(ros_env.env, SHEPHERD_EXECUTOR=executor)
    g = make_graph(shepherds=shepherds, sheep=5, duration=20.0, seed=11, processes=processes,
                   keep=lambda tick: True, tag=processes, env=env)
    world, outcome, states = ref.trial(g.scenario, g.seed)
    reply = g.client.reset(g.seed)
    assert reply.success, reply.message
    result = g.client.simulate(0)
    assert result.success, result.message
    trial = result.trial
    assert (result.tick, trial.ticks) == (g.scenario.ticks, g.scenario.ticks)
    assert trial.fitness == outcome.fitness            # bit for bit, not approximately
    assert trial.sheep_in_goal == outcome.in_goal
    assert trial.success_rate == outcome.success
    assert (trial.missed_deadlines, list(trial.missing_robots)) == (0, [])
    assert (trial.seed, trial.n_shepherds, trial.n_sheep) == (g.seed, shepherds, 5)
    g.client.wait_state(g.scenario.ticks)
    # every tick's state was published, and each equals the in-process one
    assert sorted(g.client.states) == list(range(g.scenario.ticks + 1))
    for tick, msg in g.client.states.items():
        ref.state_equal(msg, *states[tick])
    last = g.client.states[g.scenario.ticks]
    ref.state_equal(last, world.pos, world.theta)
    np.testing.assert_array_equal(np.frombuffer(last.reading, np.uint8), world.readings())
    # the latched TrialResult says the same
    g.client.spin_until(lambda: g.client.results, 10.0, 'trial_result')
    assert g.client.results[-1].fitness == outcome.fitness


def test_an_enki_graph_trial_is_bit_identical_to_in_process(make_graph, ref):
    """sim_node with engine enki (Enki's bodies and camera) gives the in-process Enki trial."""
    pytest.importorskip('shepherd_sim.engines.enki_library').library()
    g = make_graph(shepherds=3, sheep=5, duration=10.0, seed=5, processes='container',
                   sim_params={'engine': 'enki'}, keep=lambda tick: True, tag='enki')
    world, outcome, states = ref.trial(g.scenario, g.seed, engine='enki')
    reply = g.client.reset(g.seed)
    assert reply.success, reply.message
    result = g.client.simulate(0)
    assert result.success, result.message
    assert result.trial.fitness == outcome.fitness
    assert result.trial.sheep_in_goal == outcome.in_goal
    g.client.wait_state(g.scenario.ticks)
    for tick, msg in g.client.states.items():
        ref.state_equal(msg, *states[tick])
