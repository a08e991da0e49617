"""Hostile input on the sim node's interfaces: each is refused with one line, the node goes on.

One test per defect of issue 26: a bad topic name that crashed the next reset, a reset that
could never be placed and hung the executor, non-finite and huge goals, a ResetWorld default
that changed the noise, step_world refused on a paused run, a refused action goal that told
nothing, a controller's index and seed unchecked, bad params files at start-up, and an
unexpected exception in a callback. The real `ros2` command line (tests/ros/ros2cli.py) sends
the README's own reset_world example.
"""
import math
import signal
import subprocess

import pytest

from shepherd_evolution import bringup
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.spawn import max_robots
from tests.ros import ros2cli

NOISE = 0.3


def _refused(result, needle):
    """Assert a refused parameter set or service call whose reason is one line with needle."""
    reason = getattr(result, 'reason', None) or getattr(result, 'message', '')
    ok = getattr(result, 'successful', getattr(result, 'success', None))
    assert ok is False, reason
    assert needle in reason and '\n' not in reason, reason


def test_a_bad_topic_or_frame_name_is_refused_and_reset_still_works(make_graph):
    g = make_graph(shepherds=1, sheep=2, duration=1.0, controllers=False, tag='names')
    c = g.client
    for name, value, needle in (
            ('clock_topic', 'not a topic!!', "clock_topic='not a topic!!' is not a ROS topic "
             'name'),
            ('clock_topic', '{nope}/clock', 'unknown substitution'),
            ('frame_id', '/world', "frame_id='/world' is not a frame id"),
            ('frame_id', '', "frame_id='' is not a frame id")):
        result, = c.set_parameters('sim_node', {name: value})
        _refused(result, needle)
    assert c.get_parameters('sim_node', ['clock_topic']) == {'clock_topic': '/clock'}
    reply = c.reset(2)
    assert reply.success, reply.message
    g.graph.check()                                    # the sim still runs


def test_an_unplaceable_reset_fails_fast_and_a_long_one_blocks_nothing(make_graph):
    g = make_graph(shepherds=1, sheep=2, duration=1.0, controllers=False, tag='place')
    c = g.client
    fit = max_robots(ScenarioConfig().start_radius, ScenarioConfig().world.robot_radius)
    reply = c.reset(1, n_sheep=100000)
    _refused(reply, f'at most {fit} fit')
    result, = c.set_parameters('sim_node', {'n_sheep': 100000})
    _refused(result, f'at most {fit} fit')
    # a reset that takes seconds (4000 robots) runs beside the executor: pause and a
    # parameter get are answered while it builds, then the reset succeeds
    result, = c.set_parameters('sim_node', {'start_radius': 10.0})
    assert result.successful, result.reason
    from shepherd_msgs.srv import ResetWorld
    pending = c._reset.call_async(ResetWorld.Request(seed=3, n_sheep=4000))
    assert c.pause(True).success
    assert c.get_parameters('sim_node', ['n_shepherds']) == {'n_shepherds': 1}
    assert not pending.done()                          # answered while the world was built
    busy = c.step(1)
    _refused(busy, 'busy: reset_world is building a new trial')
    c.spin_until(pending.done, 120.0, 'the long reset')
    assert pending.result().success, pending.result().message
    # Ctrl-C while a long reset builds ends the node
    c._reset.call_async(ResetWorld.Request(seed=4, n_sheep=4000))
    c.spin_for(0.5)
    sim = g.graph.children['sim_node']
    sim.signal(signal.SIGINT)
    assert sim.popen.wait(timeout=20) == 0


def test_a_non_finite_or_huge_goal_is_refused_and_the_world_stays_finite(make_graph):
    g = make_graph(shepherds=1, sheep=2, duration=1.0, controllers=False, tag='goal')
    c = g.client
    _refused(c.reset(1, set_goal=True, goal_x=math.inf, goal_y=-math.inf),
             'goal_x=inf must be finite')
    _refused(c.reset(1, set_goal=True, goal_x=1e300), 'goal_x=1e+300 must be <= 100000.0')
    assert 'start_radius' not in c.reset(1, set_goal=True, goal_x=1e300).message
    _refused(c.reset(1, goal_x=2.0), 'needs set_goal: true')
    for value, needle in ((math.inf, 'goal_x=inf must be finite'),
                          (math.nan, 'goal_x=nan is not a number'),
                          (-1e300, 'goal_x=-1e+300 must be >= -100000.0')):
        result, = c.set_parameters('sim_node', {'goal_x': value})
        _refused(result, needle)
    assert c.reset(1, set_goal=True, goal_x=3.0, goal_y=-1.0).success
    state = c.wait_state(0)
    assert (state.goal_x, state.goal_y) == (3.0, -1.0)
    assert all(math.isfinite(v) for v in [*state.x, *state.y, *state.theta])


def test_a_reset_with_only_a_seed_keeps_the_noise(make_graph, ref, ros2, ros_env):
    """The README's `ros2 service call /reset_world ... "{seed: 4}"` on a noisy sim."""
    g = make_graph(shepherds=2, sheep=3, duration=3.0, seed=1, tag='keep',
                   sim_params={'sensor_noise': NOISE})
    env = dict(ros_env.env, PYTHONPATH=ros2.env.get('PYTHONPATH', ''), PATH=ros2.env['PATH'])
    done = ros2cli.Ros2(ros2.exe, env, ros2.origin).run(
        'service', 'call', f'{g.namespace}/reset_world', 'shepherd_msgs/srv/ResetWorld',
        '{seed: 4}', timeout=120)
    assert done.returncode == 0 and 'success=True' in done.stdout, done.stdout + done.stderr
    c = g.client
    assert c.get_parameters('sim_node', ['sensor_noise']) == {'sensor_noise': NOISE}
    result = c.simulate(0)                               # the noisy trial, exactly
    scn = ScenarioConfig(n_shepherds=2, n_sheep=3, duration=3.0, sensor_noise=NOISE)
    _, outcome, _ = ref.trial(scn, 4)
    assert result.trial.fitness == outcome.fitness
    assert c.reset(5, set_noise=True, noise_p=0.0).success   # the flag sets it
    assert c.get_parameters('sim_node', ['sensor_noise']) == {'sensor_noise': 0.0}


def test_step_world_steps_a_paused_autostart_run(make_graph):
    # the autostart run waits for its controllers (discovery_timeout), so the pause comes
    # first however slowly the graph is discovered; the controllers start after it
    g = make_graph(shepherds=2, sheep=3, duration=3.0, tag='autostep', controllers=False,
                   sim_params={'autostart': True, 'discovery_timeout': 600.0})
    c = g.client
    assert c.pause(True, timeout=60.0).success
    for name, argv in bringup.controller_commands('container', 2, g.namespace,
                                                  {'controller': 'table1'}):
        g.graph.start(name, argv)
    c.wait_ready(2, timeout=90.0)
    c.spin_for(1.0)                                    # paused: the run does not start
    start = c.step(0).tick
    assert start == 0
    reply = c.step(4)
    assert (reply.success, reply.tick) == (True, start + 4), reply.message
    c.spin_for(1.0)
    assert c.step(0).tick == start + 4                 # paused again after the steps
    assert c.pause(False).success
    c.spin_until(lambda: c.results and c.results[-1].ticks == 30, 60.0, 'the trial result')


def test_a_refused_simulate_steps_goal_tells_why(make_graph):
    from rclpy.action import ActionClient
    from shepherd_msgs.action import SimulateSteps
    g = make_graph(shepherds=1, sheep=2, duration=0.5, tag='refuse')
    c = g.client
    assert c.simulate(0).tick == 5                     # the trial is over
    action = ActionClient(c.node, SimulateSteps, 'simulate_steps')
    c.spin_until(action.server_is_ready, 30.0, 'simulate_steps')
    sent = action.send_goal_async(SimulateSteps.Goal(steps=3))
    c.spin_until(sent.done, 10.0, 'the goal response')
    assert sent.result().accepted
    result = sent.result().get_result_async()
    c.spin_until(result.done, 10.0, 'the result')
    answer = result.result().result
    assert not answer.success and answer.message.startswith('the trial is over'), answer
    action.destroy()
    log = g.graph.children['sim_node'].log_path.read_text()
    assert 'simulate_steps goal refused: the trial is over' in log


def test_a_controller_checks_index_and_seed(make_graph, ros_env):
    g = make_graph(shepherds=1, sheep=2, duration=1.0, processes='separate', tag='cidx')
    c = g.client
    for values, needle in (({'index': -7}, 'index=-7 must be an integer >= 0, or -1'),
                           ({'seed': -1}, 'seed=-1 must be an integer >= 0'),
                           ({'index': 2.5}, 'index=2.5 must be an integer')):
        result, = c.set_parameters('shepherd_0/controller_node', values)
        _refused(result, needle)
    done = subprocess.run(['controller_node', '--ros-args', '-p', 'seed:=-1'], env=ros_env.env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [
        'controller_node: seed=-1 must be an integer >= 0'], done.stderr
    g.graph.check()


@pytest.mark.parametrize('content, needle', [
    ('sim_node:\n  ros__parameters:\n    n_sheep: many\n', "n_sheep='many' must be an integer"),
    ('sim_node:\n  ros__parameters:\n    n_sheepz: 3\n',
     "unknown parameter 'n_sheepz' (from --params-file or -p) for /sim_node; did you mean "
     'n_sheep?'),
    ('sim_node:\n  ros__parameters:\n    n_sheep: [1, 2\n', 'invalid YAML'),
    ('sim_node:\n  ros__parameters:\n    goal_x: [1, "a"]\n', 'Sequence should be of same type'),
    ('sim_node:\n  ros__parameters:\n    world:\n      dt: .inf\n', 'world.dt=inf must be finite'),
    (None, 'cannot read params file'),
], ids=['wrong type', 'unknown key', 'invalid YAML', 'mixed list', 'infinite', 'missing file'])
def test_a_bad_params_file_at_start_up_is_one_line(content, needle, ros_env, tmp_path):
    path = tmp_path / 'sim.yaml'
    if content is not None:
        path.write_text(content)
    done = subprocess.run(['sim_node', '--ros-args', '--params-file', str(path)],
                          env=ros_env.env, capture_output=True, text=True, timeout=120)
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert done.returncode == 2, done.stdout + done.stderr
    assert len(lines) == 1 and lines[0].startswith('sim_node: ') and needle in lines[0], lines
    assert ', at /' not in lines[0]                    # no C source locations of rcl


def test_an_unexpected_exception_in_a_callback_is_a_refusal(monkeypatch):
    """In-process: a failing step inside a service, the parameter callback and a topic."""
    import rclpy
    import rclpy.node
    from rcl_interfaces.msg import SetParametersResult
    from rclpy.parameter import Parameter
    from shepherd_msgs.srv import ResetWorld
    from shepherd_sim import conversions, ros_params, sim_node
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '-p', 'n_shepherds:=1', '-p', 'n_sheep:=1',
                     '-p', 'duration:=1.0'], context=context)
    monkeypatch.setattr(rclpy.node, 'get_default_context', lambda: context)
    try:
        node = sim_node.SimNode()

        def boom(*args):
            raise RuntimeError('boom\nsecond line')
        service = next(s for s in node.services if s.srv_name.endswith('reset_world'))
        monkeypatch.setattr(conversions, 'reset_changes', boom)
        call = service.callback(ResetWorld.Request(seed=1), ResetWorld.Response())
        with pytest.raises(StopIteration) as stop:     # done at once: nothing awaited
            call.send(None)
        reply = stop.value.value
        assert not reply.success
        assert reply.message == 'reset_world failed: RuntimeError: boom second line'
        monkeypatch.setattr(ros_params, 'from_node', boom)
        result = node._on_set_parameters([Parameter('n_sheep', value=2)])
        assert isinstance(result, SetParametersResult) and not result.successful
        assert 'RuntimeError: boom' in result.reason
        sub = next(s for s in node.subscriptions if s.topic_name.endswith('shepherd_0/wheel_cmd'))
        sub.callback(object())                          # not a WheelCommand: dropped
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
