"""Faults: dead and restarted controllers, bad commands, other sims nearby."""
import math
import time

import numpy as np

from shepherd_msgs.msg import LineOfSight, WheelCommand
from shepherd_sim import conversions as conv
from shepherd_sim import paper
from shepherd_sim.conversions import world_state_arrays
from shepherd_sim.world import World

TIMEOUT = 0.05  # s, lockstep deadline where only the test's own commands are late
LIVE_TIMEOUT = 0.2  # s, deadline with live controllers: ample on two busy cores
LOST_AFTER = 4.0  # s without a command before a robot counts as lost (default 15 s); longer
# than the 3 s after which Fast DDS resends a dropped sample, which a busy machine sees


def _pose(msg, i):
    pos, theta, _ = world_state_arrays(msg)
    return pos[i].copy(), float(theta[i])


def test_killed_controller_missed_deadlines_then_restart_resumes(make_graph):
    g = make_graph(shepherds=3, sheep=5, duration=30.0, seed=2, processes='separate',
                   sim_params={'timeout': LIVE_TIMEOUT, 'lost_after': LOST_AFTER},
                   keep=lambda tick: True, tag='kill')
    c = g.client
    assert c.reset(g.seed).success
    first = c.simulate(40)
    assert (first.tick, first.trial.missed_deadlines) == (40, 0)

    g.graph.kill('shepherd_1')                         # a crash, not a clean exit
    t0 = time.monotonic()
    held = c.simulate(5)                               # on_missing = hold (the default)
    assert held.success and held.tick == 45
    assert time.monotonic() - t0 >= LOST_AFTER         # waited before declaring it lost
    assert held.trial.missed_deadlines == 5            # every tick, each counted once
    assert list(held.trial.missing_robots) == ['shepherd_1']
    moved = _pose(c.states[40], 1), _pose(c.states[45], 1)
    assert moved[0][1] != moved[1][1]                  # kept turning on its last command

    results = c.set_parameters('sim_node', {'on_missing': 'stop'})
    assert results[0].successful, results[0].reason
    stopped = c.simulate(5)
    assert stopped.trial.missed_deadlines == 10
    assert _pose(c.states[46], 1)[1] == _pose(c.states[50], 1)[1]   # wheels at zero

    g.graph.restart('shepherd_1')
    missed, deadline = stopped.trial.missed_deadlines, time.monotonic() + 60.0
    while True:  # the new process needs a moment to start; the sim keeps stepping meanwhile
        chunk = c.simulate(5)
        if chunk.trial.missed_deadlines == missed:
            break
        missed = chunk.trial.missed_deadlines
        assert time.monotonic() < deadline and not chunk.tick == g.scenario.ticks
    rest = c.simulate(0)                               # to the end of the trial
    assert rest.success and rest.tick == g.scenario.ticks
    # it answers again (a rare late tick of a busy machine aside), and moves again
    assert rest.trial.missed_deadlines - missed <= 2
    end = g.scenario.ticks
    assert _pose(c.states[end - 10], 1)[1] != _pose(c.states[end], 1)[1]
    g.graph.check()                                    # the sim and the others still run


def test_bad_commands_are_clipped_or_dropped_never_crash(make_graph, ros_env):
    """The test is the controller: NaN, inf, out-of-range, stale and future-tick commands."""
    g = make_graph(shepherds=2, sheep=3, duration=5.0, seed=4, controllers=False,
                   sim_params={'timeout': TIMEOUT, 'lost_after': TIMEOUT}, tag='bad')
    c = g.client
    node = c.node
    pubs = [node.create_publisher(WheelCommand, conv.robot_topic(i, conv.WHEEL_CMD),
                                  conv.LOCKSTEP_QOS) for i in range(2)]
    for i in range(2):
        node.create_subscription(LineOfSight, conv.robot_topic(i, conv.LINE_OF_SIGHT),
                                 lambda msg: None, conv.LOCKSTEP_QOS)
    c.spin_until(lambda: all(p.get_subscription_count() for p in pubs), 30.0, 'the sim')
    assert c.reset(g.seed).success
    nan, inf = math.nan, math.inf
    # per tick: what each robot sends as (tick offset, left, right), and what the sim applies
    script = [
        ([(0, 0.5, 0.5), (0, 0.2, -0.3)], [(0.5, 0.5), (0.2, -0.3)]),
        ([(0, nan, 0.5), (0, 5.0, -7.0)], [(0.5, 0.5), (1.0, -1.0)]),     # dropped, clipped
        ([(0, 0.1, 0.9), (-1, 0.7, 0.7)], [(0.1, 0.9), (1.0, -1.0)]),     # stale tick
        ([(0, inf, 0.0), (6, 0.3, 0.3)], [(0.1, 0.9), (1.0, -1.0)]),      # inf, future tick
        ([(0, -1.5, 0.25), (0, 0.3, 0.3)], [(-1.0, 0.25), (0.3, 0.3)]),   # clipped
    ] + [([(0, 0.4, 0.6), (0, -0.2, 0.8)], [(0.4, 0.6), (-0.2, 0.8)])] * 5
    world = World(g.scenario, g.seed)
    for tick, (sent, applied) in enumerate(script):
        for pub, (offset, left, right) in zip(pubs, sent):
            pub.publish(WheelCommand(tick=tick + offset, left=left, right=right))
        if tick < len(script) - 1:
            reply = c.step(1)
            assert reply.success and reply.tick == tick + 1, reply.message
        else:
            result = c.simulate(1)
        world.step(np.array(applied, dtype=np.float64))
    assert result.tick == len(script)
    assert result.trial.missed_deadlines == 3          # ticks 1, 2 and 3
    assert list(result.trial.missing_robots) == ['shepherd_0', 'shepherd_1']
    state = c.wait_state(len(script))
    pos, theta, _ = world_state_arrays(state)
    np.testing.assert_array_equal(pos, world.pos)
    np.testing.assert_array_equal(theta, world.theta)
    g.graph.check()
    log = g.graph.children['sim_node'].log_path.read_text()
    for text in ('shepherd_0, tick 1: non-finite wheel command (nan, 0.5) dropped',
                 'shepherd_1, tick 1: wheel command (5.0, -7.0) outside [-1, 1] clipped to '
                 '(1.0, -1.0)',
                 'shepherd_1: wheel command for tick 1 dropped (current tick 2)',
                 'tick 1: no command from shepherd_0 for 0.05 s (lost_after): declared lost',
                 'tick 1: no command from lost shepherd_0; held their last command'):
        assert text in log


def test_two_sims_in_namespaces_and_domains_do_not_cross_talk(make_graph, ref, other_domain_id):
    """Run three graphs at once, each with another controller.

    A and B share the domain, C has A's namespace in another domain: cross-talk would mix
    their commands and break the equivalence with the in-process trials.
    """
    zero_turn = {'controller_values': [0.3, 0.9] * 4}
    spin = {'controller_values': [-0.5, 0.5] * 4}
    a = make_graph(shepherds=2, sheep=3, duration=8.0, seed=5, tag='a')
    b = make_graph(shepherds=2, sheep=3, duration=8.0, seed=6, tag='b',
                   controller_params=zero_turn)
    c = make_graph(shepherds=2, sheep=3, duration=8.0, seed=7, namespace=a.namespace,
                   controller_params=spin, domain_id=other_domain_id)
    for g, values in ((a, None), (b, zero_turn), (c, spin)):
        controller = values['controller_values'] if values else paper.TABLE1
        world, outcome, _ = ref.trial(g.scenario, g.seed, controller)
        assert g.client.reset(g.seed).success
        result = g.client.simulate(0)
        assert result.trial.fitness == outcome.fitness
        assert result.trial.missed_deadlines == 0
        ref.state_equal(g.client.wait_state(g.scenario.ticks), world.pos, world.theta)
        for i in range(2):
            wheel = f'{g.namespace}/{conv.robot_topic(i, conv.WHEEL_CMD)}'
            sight = f'{g.namespace}/{conv.robot_topic(i, conv.LINE_OF_SIGHT)}'
            assert g.client.node.count_publishers(wheel) == 1
            assert g.client.node.count_subscribers(sight) == 1
