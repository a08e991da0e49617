"""reset_world, pause and step_world, and the sim node's parameter checks."""
import subprocess

from shepherd_sim import conversions as conv
from shepherd_sim.config import ScenarioConfig


def _one_line_error(argv, env, needle):
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    assert 'Traceback' not in done.stderr + done.stdout
    lines = [ln for ln in done.stderr.splitlines() if ln.startswith(argv[0] + ':')]
    assert len(lines) == 1 and needle in lines[0], done.stderr
    return lines[0]


def test_reset_changes_counts_topics_and_parameters(make_graph, ref):
    g = make_graph(shepherds=3, sheep=5, duration=6.0, seed=1, tag='reset')
    c = g.client
    bad = c.reset(3, sensor_states=5)
    assert not bad.success and 'sensor_states=5' in bad.message
    reply = c.reset(9, n_shepherds=2, n_sheep=4, noise_p=0.0, noise_on='sheep')
    assert reply.success and reply.tick == 0, reply.message
    state = c.wait_state(0)
    assert (len(state.x), len(state.reading), list(state.kind)) == (6, 2, [0, 0, 1, 1, 1, 1])
    params = c.get_parameters('sim_node', ['n_shepherds', 'n_sheep', 'seed', 'sensor_noise_on'])
    assert params == {'n_shepherds': 2, 'n_sheep': 4, 'seed': 9, 'sensor_noise_on': 'sheep'}
    gone = f'{g.namespace}/{conv.robot_topic(2, conv.LINE_OF_SIGHT)}'
    c.spin_until(lambda: c.node.count_publishers(gone) == 0, 20.0, f'{gone} to go')
    # a trial with the new counts (the container's third node now idles) is still exact
    result = c.simulate(0)
    scn = ScenarioConfig(n_shepherds=2, n_sheep=4, duration=6.0, sensor_noise_on='sheep')
    world, outcome, _ = ref.trial(scn, 9)
    assert result.trial.fitness == outcome.fitness and result.trial.missed_deadlines == 0
    assert c.reset(10, n_shepherds=4).success
    new = f'{g.namespace}/{conv.robot_topic(3, conv.LINE_OF_SIGHT)}'
    c.spin_until(lambda: c.node.count_publishers(new) == 1, 20.0, f'{new} to appear')


def test_pause_step_world_and_busy(make_graph):
    g = make_graph(shepherds=2, sheep=3, duration=3.0, seed=2, tag='pause')
    c = g.client
    assert c.pause(True).success
    reply = c.step(7)                                  # steps a paused world
    assert (reply.success, reply.tick) == (True, 7), reply.message
    assert c.step(0).tick == 7
    assert c.pause(False).message.startswith('running from tick 7')
    c.wait_state(30)                                   # ran to the end by itself
    assert c.wait_state(30).tick == 30
    late = c.step(1)
    assert not late.success and 'trial is over' in late.message
    assert c.reset(2).success and c.step(3).tick == 3


def test_bad_parameters_at_start_and_at_run_time(make_graph, ros_env):
    env = ros_env.env
    _one_line_error(['sim_node', '--ros-args', '-p', 'n_sheep:=0'], env, 'n_sheep=0 must be >= 1')
    _one_line_error(['sim_node', '--ros-args', '-p', 'mode:=fast'], env,
                    "mode='fast' is not allowed; choose one of: lockstep, realtime")
    _one_line_error(['sim_node', '--ros-args', '-p', 'world.dt:=0.03'], env,
                    'must be an integer multiple')
    g = make_graph(shepherds=2, sheep=3, duration=2.0, tag='params')
    c = g.client
    for values, reason in (({'timeout': -1.0}, 'timeout=-1.0 must be > 0'),
                           ({'n_sheep': 0}, 'n_sheep=0 must be >= 1'),
                           ({'lost_after': 0.0}, 'lost_after=0.0 must be > 0'),
                           ({'on_missing': 'panic'}, "on_missing='panic' is not allowed"),
                           ({'duration': 'long'}, "duration='long' must be a number")):
        result, = c.set_parameters('sim_node', values)
        assert not result.successful and reason in result.reason, result.reason
    assert c.get_parameters('sim_node', ['timeout']) == {'timeout': 0.5}
    result, = c.set_parameters('sim_node', {'duration': 1})  # an int for a float is fine
    assert result.successful
    assert c.reset(1).success and c.simulate(0).tick == 10  # parameters apply at reset


def test_sigterm_stops_the_sim_cleanly(make_graph):
    import signal
    g = make_graph(shepherds=1, sheep=1, duration=1.0, controllers=False, tag='term')
    assert g.client.pause(True).success  # it is up and spinning
    sim = g.graph.children['sim_node']
    sim.signal(signal.SIGTERM)
    assert sim.popen.wait(timeout=20) == 0


def test_realtime_autostart_runs_the_trial_by_itself(make_graph):
    g = make_graph(shepherds=2, sheep=3, duration=2.0, tag='rt',
                   sim_params={'mode': 'realtime', 'real_time_factor': 10.0, 'autostart': True})
    c = g.client
    c.spin_until(lambda: c.results and c.results[-1].ticks == 20, 60.0, 'the trial result')
    assert c.results[-1].missed_deadlines <= 20
    # after a reset, autostart runs the next trial too
    assert c.reset(3).success
    c.spin_until(lambda: c.results[-1].seed == 3, 60.0, 'the second trial result')


def test_cancel_simulate_steps_and_visualisation_topics(make_graph):
    from geometry_msgs.msg import PoseArray
    from rosgraph_msgs.msg import Clock
    from shepherd_msgs.action import SimulateSteps
    from visualization_msgs.msg import MarkerArray
    g = make_graph(shepherds=2, sheep=3, duration=50.0, controllers=False, tag='cancel',
                   sim_params={'timeout': 0.1, 'discovery_timeout': 0.0, 'publish_every': 2,
                               'clock_topic': 'clock'})
    c = g.client
    got = {'markers': [], 'shepherds/poses': [], 'sheep/poses': [], 'clock': []}
    for name, kind in (('markers', MarkerArray), ('shepherds/poses', PoseArray),
                       ('sheep/poses', PoseArray), ('clock', Clock)):
        c.node.create_subscription(kind, name, got[name].append, 10)
    from rclpy.action import ActionClient
    action = ActionClient(c.node, SimulateSteps, 'simulate_steps')
    c.spin_until(action.server_is_ready, 30.0, 'simulate_steps')
    c.spin_for(1.0)  # let the visualisation subscriptions match
    sent = action.send_goal_async(SimulateSteps.Goal(steps=0))
    c.spin_until(sent.done, 10.0, 'goal accepted')
    c.spin_until(lambda: len(got['markers']) >= 2, 20.0, 'markers')  # ticks every 0.1 s
    canceled = sent.result().cancel_goal_async()
    c.spin_until(canceled.done, 10.0, 'cancel')
    result = sent.result().get_result_async()
    c.spin_until(result.done, 10.0, 'the canceled result')
    answer = result.result().result
    assert not answer.success and answer.message.startswith('canceled at tick')
    assert answer.trial.missed_deadlines == answer.tick  # nobody answers in this test
    assert c.step(1).success                             # idle again, not busy
    markers = got['markers'][-1].markers
    assert {m.header.frame_id for m in markers} == {'world'}
    assert len(got['shepherds/poses'][-1].poses) == 2 and len(got['sheep/poses'][-1].poses) == 3
    assert got['clock'] and got['clock'][-1].clock.nanosec % 100_000_000 == 0
    action.destroy()
