"""The live view (`--foxglove`) seen by a real Foxglove WebSocket client; animations.

`shepherd run --foxglove 127.0.0.1:0` serves on an ephemeral port and prints it; the client
subscribes to `/world_state` and `/scene` and decodes both (CDR with the ros2msg schema,
protobuf with the advertised descriptor set). Their poses must be the in-process engine's
for the same tick, the server must go away with the run and leave the port free.
"""
import json
import math
import os
import re
import socket
import subprocess
import threading
import time

import numpy as np
from PIL import Image
import pytest

from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig

from .foxglove_client import LEGACY_SUBPROTOCOL, protobuf_class, SUBPROTOCOL, watch
from .load import busy_cores

SCENARIO = dict(n_shepherds=3, n_sheep=5, duration=10.0)
SEED = 2


def _start(argv, env):
    """Popen a command that announces `live view: ws://HOST:PORT`; return (proc, url)."""
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    lines = []
    for line in proc.stdout:
        lines.append(line)
        m = re.match(r'live view: (ws://[\d.]+:(\d+)) ', line)
        if m:
            return proc, m.group(1), int(m.group(2)), lines
    proc.wait(timeout=30)
    pytest.fail(f'no live view announced: {"".join(lines)} {proc.stderr.read()}')


def _finish(proc, lines, timeout=180):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    return ''.join(lines) + out, err


def _port_is_free(port):
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(('127.0.0.1', port))
    return True


def _world_states(capture, topic):
    from rclpy.serialization import deserialize_message
    from shepherd_msgs.msg import WorldState
    return {m.tick: m for m in (deserialize_message(data, WorldState)
                                for _, data in capture.messages.get(topic, []))}


def _scenes(capture):
    cls = protobuf_class(capture.channels['/scene'])
    out = {}
    for _, data in capture.messages.get('/scene', []):
        update = cls.FromString(data)
        robots = {e.id: e for e in update.entities}['robots']
        tick = int({kv.key: kv.value for kv in robots.metadata}['tick'])
        out[tick] = robots
    return out


def _check_scene(robots, n_agents, pos, theta, n_shepherds=SCENARIO['n_shepherds']):
    discs = list(robots.cylinders)[:n_agents]
    for k, disc in enumerate(discs):
        p, q = disc.pose.position, disc.pose.orientation
        assert (p.x, p.y) == (pos[k, 0], pos[k, 1])
        yaw = 2 * math.atan2(q.z, q.w)
        assert math.isclose(math.remainder(yaw - theta[k], 2 * math.pi), 0.0, abs_tol=1e-9)
    assert len(robots.arrows) == n_agents
    assert len(robots.cylinders) == n_agents + n_shepherds     # + a reading cap each


def test_run_streams_the_trial_to_a_foxglove_client(ros_env, ref, tmp_path):
    ns = f'live_{ros_env.domain_id}'
    bag, gif = tmp_path / 'trial.mcap', tmp_path / 'trial.gif'
    argv = ['shepherd', 'run', '--shepherds', '3', '--sheep', '5', '--duration', '10',
            '--seed', str(SEED), '--namespace', ns, '--foxglove', '127.0.0.1:0',
            '--foxglove-wait', '60', '--animate', str(gif),
            '--frame-step', '1']
    proc, url, port, lines = _start(argv, ros_env.env)
    state_topic = f'/{ns}/world_state'
    try:
        capture = watch(url, [state_topic, f'/{ns}/trial_result', '/reading_counts', '/scene'])
        out, err = _finish(proc, lines)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert _port_is_free(port)               # the server went away with the run
    assert (capture.close_code, capture.close_reason) == (1001, 'the trial is over')

    ch = capture.channels[state_topic]
    assert (ch['encoding'], ch['schemaEncoding'], ch['schemaName']) == \
        ('cdr', 'ros2msg', 'shepherd_msgs/msg/WorldState')
    assert 'float64[] x' in ch['schema'] and 'MSG: builtin_interfaces/Time' in ch['schema']
    assert f'/{ns}/shepherd_0/line_of_sight' in capture.channels
    scn = ScenarioConfig(**SCENARIO)
    _, outcome, expected = ref.trial(scn, SEED)
    states = _world_states(capture, state_topic)
    scenes = _scenes(capture)
    # --foxglove-wait held the trial until the client subscribed: nothing is missing.
    assert set(states) == set(scenes) == set(range(scn.ticks + 1))
    for tick, msg in states.items():
        ref.state_equal(msg, *expected[tick])
    for tick, robots in scenes.items():
        _check_scene(robots, scn.n_agents, *expected[tick])
    counts = [json.loads(data) for _, data in capture.messages['/reading_counts']]
    assert len(counts) == len(capture.messages['/scene'])     # both from each world state
    for c in counts:
        readings = list(states[c['tick']].reading)
        assert [c[name] for name in paper.READING_NAMES] == [
            readings.count(k) for k in range(len(paper.READING_NAMES))]
    from rclpy.serialization import deserialize_message
    from shepherd_msgs.msg import TrialResult
    result = deserialize_message(capture.messages[f'/{ns}/trial_result'][-1][1], TrialResult)
    assert result.fitness == outcome.fitness
    assert f'fitness F = {outcome.fitness:.6g} ' in out

    # What the client received, as a bag (the recorder's writer): every tick, for sure.
    _bag_of(capture, bag, [state_topic, f'/{ns}/trial_result'],
            ['shepherd_msgs/msg/WorldState', 'shepherd_msgs/msg/TrialResult'])
    frames = Image.open(gif).n_frames
    assert frames == 11                     # t = 0, 1, ..., 10 s
    replayed = tmp_path / 'replayed.gif'
    done = subprocess.run(['shepherd', 'animate', str(bag), str(replayed), '--frame-step', '1',
                           '--no-progress'], env=ros_env.env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert Image.open(replayed).n_frames == frames
    mp4 = tmp_path / 'replayed.mp4'
    done = subprocess.run(['shepherd', 'animate', str(bag), str(mp4), '--frame-step', '2',
                           '--fps', '10', '--no-progress'], env=ros_env.env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    import imageio.v2 as imageio
    reader = imageio.get_reader(str(mp4))
    assert (reader.count_frames(), reader.get_meta_data()['fps']) == (6, 10.0)  # 0, 2, ..., 10 s

    # The bag, replayed into a live view: the same world states, the same scenes.
    proc, url, port, lines = _start(['shepherd', 'replay', str(bag), '--rate', '20',
                                     '--foxglove', '127.0.0.1:0', '--foxglove-wait', '60'],
                                    ros_env.env)
    try:
        again = watch(url, [state_topic, '/scene'])
        _finish(proc, lines)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert _port_is_free(port)
    assert (again.close_code, again.close_reason) == (1001, 'the replay is over')
    replayed_states = _world_states(again, state_topic)
    assert set(replayed_states) == set(_scenes(again)) == set(range(scn.ticks + 1))
    for tick, msg in replayed_states.items():
        ref.state_equal(msg, *expected[tick])
    for tick, robots in _scenes(again).items():
        _check_scene(robots, scn.n_agents, *expected[tick])


def test_a_client_there_from_the_start_misses_nothing(ros_env, ref):
    """Subscribing to each channel as soon as it is advertised, as the Foxglove app does.

    The client connects when the server is announced, before the graph is up: it sees
    /scene at once and the ROS channels seconds later. --foxglove-wait must hold the trial
    until those are advertised and subscribed, and the server must deliver the trial's end
    before it closes. Five runs in a row (the failure was 3 in 5 before).
    """
    scn = ScenarioConfig(n_shepherds=2, n_sheep=3, duration=2.0)
    seed = 5
    _, outcome, _ = ref.trial(scn, seed)
    from rclpy.serialization import deserialize_message
    from shepherd_msgs.msg import LineOfSight, TrialResult
    for run in range(5):
        ns = f'early_{ros_env.domain_id}_{run}'
        topics = ['/scene', f'/{ns}/world_state', f'/{ns}/shepherd_1/line_of_sight',
                  f'/{ns}/trial_result']
        proc, url, port, lines = _start(
            ['shepherd', 'run', '--shepherds', '2', '--sheep', '3', '--duration', '2',
             '--seed', str(seed), '--namespace', ns, '--foxglove', '127.0.0.1:0',
             '--foxglove-wait', '60'], ros_env.env)
        try:
            capture = watch(url, topics, eager=True)
            _finish(proc, lines)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert _port_is_free(port)
        assert (capture.close_code, capture.close_reason) == (1001, 'the trial is over'), run
        assert set(_scenes(capture)) == set(range(scn.ticks + 1)), run
        assert set(_world_states(capture, topics[1])) == set(range(scn.ticks + 1)), run
        sight = [deserialize_message(d, LineOfSight).tick for _, d in capture.messages[topics[2]]]
        assert sorted(sight) == list(range(scn.ticks)), run
        results = [deserialize_message(d, TrialResult) for _, d in capture.messages[topics[3]]]
        assert [r.fitness for r in results] == [outcome.fitness], run
        assert capture.order[-1] == topics[3], run    # after every message of its trial


def _after_trial_start(proc, seconds, err: list):
    """Return an Event set `seconds` s after `shepherd run` shows its trial progress bar.

    Its stderr is read in a thread, into `err` (bytes chunks).
    """
    started = threading.Event()

    def read():
        while True:
            chunk = os.read(proc.stderr.fileno(), 4096)
            if not chunk:
                return
            err.append(chunk)
            if b'trial:' in b''.join(err[-2:]) and not started.is_set():
                threading.Timer(seconds, started.set).start()
    threading.Thread(target=read, daemon=True).start()
    return started


@pytest.mark.parametrize('subprotocol', [SUBPROTOCOL, LEGACY_SUBPROTOCOL])
def test_a_late_subscriber_gets_the_trial_from_tick_0(ros_env, ref, subprotocol):
    """Subscribing 3 s into the trial, with every core busy: what it missed, then the rest.

    Every tick of /world_state, /scene and one line_of_sight from tick 0, each in order,
    then the trial_result after all of them. Some came before the subscription (kept by
    the view); the rest came live, unless a busy machine finished the trial first (the
    hand-over from kept to live is test_a_late_subscriber_gets_what_each_channel_kept_in_
    order_then_live). A client that offers only `foxglove.websocket.v1`, as
    Foxglove Studio 1.x and Lichtblick do, is served the same.
    """
    from rclpy.serialization import deserialize_message
    from shepherd_msgs.msg import LineOfSight, TrialResult
    # 4000 ticks: a trial that a fast machine runs in the 3 s before the client connects ends
    # and closes the view first (refused once in CI with 1000 ticks)
    scn = ScenarioConfig(n_shepherds=3, n_sheep=5, duration=400.0)
    seed = 3
    _, outcome, expected = ref.trial(scn, seed)
    ns = f'late_{ros_env.domain_id}_{subprotocol.split(".")[1]}'
    topics = [f'/{ns}/world_state', f'/{ns}/shepherd_1/line_of_sight', '/scene',
              f'/{ns}/trial_result']
    with busy_cores():
        proc = subprocess.Popen(
            ['shepherd', 'run', '--shepherds', '3', '--sheep', '5', '--duration', '400',
             '--seed', str(seed), '--namespace', ns, '--foxglove', '127.0.0.1:0'],
            env=ros_env.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            for line in proc.stdout:
                m = re.match(r'live view: (ws://[\d.]+:\d+) ', line)
                if m:
                    break
            assert m, line
            err = []
            started = _after_trial_start(proc, 3.0, err)
            assert started.wait(240), 'the trial did not start'
            capture = watch(m.group(1), topics, timeout=300, subprotocol=subprotocol)
            assert proc.wait(timeout=300) == 0, b''.join(err)[-2000:].decode(errors='replace')
        finally:
            if proc.poll() is None:
                proc.kill()
    assert (capture.close_code, capture.close_reason) == (1001, 'the trial is over')
    states = [deserialize_message(d, _world_state_type()) for _, d in capture.messages[topics[0]]]
    ticks = [s.tick for s in states]
    # the sim may publish its reset's tick-0 state twice (the same state): one kept
    assert [t for k, t in enumerate(ticks) if k == 0 or t != ticks[k - 1]] == \
        list(range(scn.ticks + 1))
    for msg in states:
        ref.state_equal(msg, *expected[msg.tick])
    sight = [deserialize_message(d, LineOfSight).tick for _, d in capture.messages[topics[1]]]
    assert sight == list(range(scn.ticks))
    assert sorted(set(_scenes(capture))) == list(range(scn.ticks + 1))
    results = [deserialize_message(d, TrialResult) for _, d in capture.messages[topics[3]]]
    assert [r.fitness for r in results] == [outcome.fitness]
    assert capture.order[-1] == topics[3]          # after every message of its trial
    log_times = [t for _, msgs in capture.messages.items() for t, _ in msgs]
    assert min(log_times) < capture.subscribed_at      # late: the first messages were kept


def _world_state_type():
    from shepherd_msgs.msg import WorldState
    return WorldState


def test_attach_waits_until_every_trial_topic_is_advertised(ros_env):
    """A topic the graph shows late (discovery under load) is advertised before tick 0."""
    from argparse import Namespace
    from types import SimpleNamespace

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from shepherd_msgs.msg import WorldState

    from shepherd_evolution.recording import live_view

    from .conftest import unique_namespace
    topic = f'{unique_namespace("late")}/world_state'
    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        tap, graph = (rclpy.create_node(name, context=context) for name in ('tap', 'graph'))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(tap)
        spins = []

        def spin_for(seconds):
            spins.append(seconds)
            if len(spins) == 20:              # the topic shows up 20 spins into the wait
                graph.create_publisher(WorldState, topic, 10)
            executor.spin_once(timeout_sec=seconds)
        client = SimpleNamespace(node=tap, spin_for=spin_for)
        options = live_view.LiveOptions.from_args(
            Namespace(foxglove='127.0.0.1:0', foxglove_wait=None))
        with live_view.open_live(options, ScenarioConfig()) as live:
            live.attach(client, [topic])
            assert len(spins) >= 20 and topic in live.view.channels
    finally:
        rclpy.try_shutdown(context=context)


def test_the_tap_subscribes_to_a_topic_seen_through_subscribers_once_it_has_a_publisher(
        ros_env):
    """A controller's line_of_sight subscription shows the topic before the sim publishes it.

    Subscribed then, with nothing offered, the tap guessed best effort, and a run under load
    lost 42 of 1000 readings; now it waits for the publisher and matches its reliable QoS.
    """
    import rclpy
    from rclpy.qos import ReliabilityPolicy
    from shepherd_msgs.msg import LineOfSight
    from shepherd_sim import conversions as conv

    from shepherd_evolution.recording.live_view import LiveView, RosTap

    from .conftest import unique_namespace
    topic = f'{unique_namespace("tapqos")}/shepherd_0/line_of_sight'
    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        node, graph = (rclpy.create_node(name, context=context) for name in ('client', 'graph'))
        graph.create_subscription(LineOfSight, topic, lambda m: None, conv.LOCKSTEP_QOS)
        with LiveView('127.0.0.1:0') as view:
            tap = RosTap(node, view, period=3600.0)
            try:
                deadline = time.monotonic() + 30.0
                while topic not in dict(graph.get_topic_names_and_types()) or \
                        topic not in dict(tap.node.get_topic_names_and_types()):
                    assert time.monotonic() < deadline, 'the topic never showed'
                    time.sleep(0.05)
                tap.discover()
                assert topic not in tap.subs           # no publisher: nothing to match yet
                graph.create_publisher(LineOfSight, topic, conv.LOCKSTEP_QOS)
                deadline = time.monotonic() + 30.0
                while topic not in tap.subs:
                    assert time.monotonic() < deadline, 'the publisher never showed'
                    time.sleep(0.05)
                    tap.discover()
                assert tap.subs[topic].qos_profile.reliability == ReliabilityPolicy.RELIABLE
            finally:
                tap.close()
    finally:
        rclpy.try_shutdown(context=context)


def test_close_delivers_everything_published_before_it_then_1001():
    """foxglove-sdk's stop() alone dropped the tail of its queue (946 of 1000 arrived)."""
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import String

    from shepherd_evolution.recording.live_view import LiveView
    n, pad = 2000, 'x' * 1000
    view = LiveView('127.0.0.1:0')
    view.channel('/padded', 'std_msgs/msg/String')

    def produce():
        try:
            assert view.wait_for_viewer(60.0, settle=0.0)
            for i in range(n):
                view.publish('/padded', 'std_msgs/msg/String',
                             serialize_message(String(data=f'{i} {pad}')))
        finally:
            view.close('done')
    producer = threading.Thread(target=produce)
    producer.start()
    capture = watch(view.url, ['/padded'], eager=True)
    producer.join()
    got = [int(deserialize_message(data, String).data.split()[0])
           for _, data in capture.messages['/padded']]
    assert got == list(range(n))
    assert (capture.close_code, capture.close_reason) == (1001, 'done')
    assert _port_is_free(view.port)


def test_a_late_subscriber_gets_what_each_channel_kept_in_order_then_live():
    """Without a graph: 200 states kept, then a subscriber, then 200 live; every one."""
    from rclpy.serialization import deserialize_message, serialize_message
    from shepherd_msgs.msg import TrialResult, WorldState

    from shepherd_evolution.recording.live_view import COUNTS_TOPIC, LiveView, SCENE_TOPIC
    view = LiveView('127.0.0.1:0')
    states = [serialize_message(WorldState(tick=k, x=[0.1 * k], y=[0.0], theta=[0.0],
                                           kind=[0], reading=[k % 4]))
              for k in range(400)]
    view.publish('/world_state', 'shepherd_msgs/msg/WorldState', states[0])
    view.new_trial()                                    # the start-up state is forgotten
    for data in states[:200]:
        view.publish('/world_state', 'shepherd_msgs/msg/WorldState', data)
    view.publish('/trial_result', 'shepherd_msgs/msg/TrialResult',
                 serialize_message(TrialResult(ticks=399)))      # held: its trial goes on

    def produce():
        try:
            assert view.wait_for_viewer(60.0, settle=0.0)
            for data in states[200:]:
                view.publish('/world_state', 'shepherd_msgs/msg/WorldState', data)
        finally:
            view.close('done')
    producer = threading.Thread(target=produce)
    producer.start()
    topics = ['/world_state', SCENE_TOPIC, COUNTS_TOPIC, '/trial_result']
    capture = watch(view.url, topics)
    producer.join()
    ticks = [deserialize_message(d, WorldState).tick for _, d in capture.messages[topics[0]]]
    assert ticks == list(range(400))
    assert sorted(_scenes(capture)) == list(range(400))
    assert [json.loads(d)['tick'] for _, d in capture.messages[COUNTS_TOPIC]] == \
        list(range(400))
    assert capture.order[:3] == topics[:3]     # merged in the order published
    assert capture.order[-1] == '/trial_result' and capture.order.count('/trial_result') == 1


def test_history_keeps_the_newest_bytes_of_a_channel():
    from shepherd_evolution.recording.live_relay import ENTRY_BYTES, History
    h = History(limit=10 * (ENTRY_BYTES + 100))
    for k in range(25):
        h.add((k, k, bytes(100), None))
    assert [e[0] for e in h.entries] == list(range(15, 25)) and h.dropped == 15
    h.add((25, 25, bytes(100), len))                  # derived: counts only its bookkeeping
    assert [e[0] for e in h.entries] == list(range(16, 26))
    assert h.bytes == 9 * (ENTRY_BYTES + 100) + ENTRY_BYTES
    h.clear()
    assert not h.entries and h.bytes == 0


@pytest.mark.parametrize('command', [['run', '--shepherds', '2', '--duration', '1'],
                                     ['replay', 'missing-is-checked-later.mcap']])
def test_a_port_in_use_is_a_one_line_error(ros_env, command, tmp_path):
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        if command[0] == 'replay':
            bag = tmp_path / 'b.mcap'
            _tiny_bag(bag)
            command = ['replay', str(bag)]
        done = subprocess.run(['shepherd', *command, '--foxglove', f'127.0.0.1:{port}'],
                              env=ros_env.env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.startswith(f'shepherd {command[0]}: --foxglove 127.0.0.1:{port}: ')
    assert 'in use' in done.stderr and done.stderr.count('\n') == 1, done.stderr


def test_bad_addresses_are_rejected(ros_env):
    for value in ('127.0.0.1:99999', 'host:port'):
        done = subprocess.run(['shepherd', 'run', '--foxglove', value], env=ros_env.env,
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and 'expected [HOST:]PORT' in done.stderr, done.stderr
        assert done.stderr.count('\n') == 1


def _bag_of(capture, path, topics, types):
    from shepherd_evolution.recording.writer import BagWriter
    with BagWriter(path) as w:
        for topic, msgtype in zip(topics, types):
            w.add_topic(topic, msgtype)
        for log_time, data, topic in sorted((t, d, topic) for topic in topics
                                            for t, d in capture.messages[topic]):
            w.write(topic, data, log_time)


def _tiny_bag(path):
    from shepherd_msgs.msg import WorldState

    from shepherd_evolution.recording.writer import BagWriter
    with BagWriter(path) as w:
        w.add_topic('/world_state', 'shepherd_msgs/msg/WorldState')
        w.write_message('/world_state', WorldState(tick=0), 1)



def test_scene_of_one_state_draws_robots_readings_goal_and_time():
    from types import SimpleNamespace

    from foxglove.messages import SceneUpdate
    from matplotlib.colors import to_rgba

    from shepherd_evolution.analysis.figures import style
    from shepherd_evolution.recording.scene import reading_counts, SceneBuilder

    from .foxglove_client import message_class
    state = SimpleNamespace(tick=37, sim_time=3.7, x=[0.5, 1.0, 2.0, 2.5], y=[0.0, 1.0, -1.0, 0.2],
                            theta=[0.0, 1.0, -2.0, 3.0], kind=[0, 0, 1, 1], reading=[2, 3],
                            goal_x=0.25, goal_y=-0.5, goal_radius=0.222, goal_region_radius=1.0)
    schema = SceneUpdate.get_schema()
    update = message_class(schema.data, schema.name).FromString(
        SceneBuilder(paper.r).update(state).encode())
    entities = {e.id: e for e in update.entities}
    robots, goal, clock = entities['robots'], entities['goal'], entities['sim_time']
    _check_scene(robots, 4, np.column_stack([state.x, state.y]), state.theta, n_shepherds=2)

    def colour(c):
        return (c.r, c.g, c.b)
    assert [colour(c.color) for c in robots.cylinders[:4]] == [
        to_rgba(style.SHEPHERD_COLOUR)[:3]] * 2 + [to_rgba(style.SHEEP_COLOUR)[:3]] * 2
    caps = robots.cylinders[4:]                         # one per shepherd, its reading
    assert [colour(c.color) for c in caps] == [to_rgba(style.READING_COLOURS[r])[:3]
                                              for r in state.reading]
    assert [(c.pose.position.x, c.pose.position.y) for c in caps] == [(0.5, 0.0), (1.0, 1.0)]
    disc, region = goal.cylinders[0], goal.lines[0]
    assert (disc.pose.position.x, disc.pose.position.y, disc.size.x) == (0.25, -0.5, 0.444)
    radii = {round(math.hypot(p.x - 0.25, p.y + 0.5), 12) for p in region.points}
    assert radii == {1.0} and len(region.points) % 2 == 0    # a dashed circle: a line list
    assert '3.7 s' in clock.texts[0].text and 'tick 37' in clock.texts[0].text
    assert (update.entities[0].timestamp.seconds, update.entities[0].timestamp.nanos) == \
        (3, 700000000)
    counts = reading_counts(state, paper.READING_NAMES)
    assert counts['shepherd'] == 1 and counts['goal'] == 1 and counts['nothing'] == 0


def test_shipped_layout_is_the_generated_one_and_shows_the_live_topics():
    from pathlib import Path

    from shepherd_evolution.recording import layout, live_view
    shipped = Path(__file__).resolve().parents[2] / layout.SHIPPED
    assert shipped.read_text() == layout.layout_json(), \
        'run: python -m shepherd_evolution.recording.layout'
    text = json.dumps(json.loads(shipped.read_text()))
    assert live_view.SCENE_TOPIC in text and layout.TRIAL_RESULT in text
    for name in paper.READING_NAMES:
        assert f'{live_view.COUNTS_TOPIC}.{name}' in text
    panels = [m for m in ('"ThreeDee"', '"Plot"', '"RawMessages"') if m in text]
    assert len(panels) == 3


def test_animation_errors_are_one_line(ros_env, tmp_path):
    from shepherd_msgs.msg import TrialResult

    from shepherd_evolution.recording.writer import BagWriter
    no_states = tmp_path / 'results.mcap'
    with BagWriter(no_states) as w:
        w.add_topic('/trial_result', 'shepherd_msgs/msg/TrialResult')
        w.write_message('/trial_result', TrialResult(), 1)
    for argv, needle in (
            (['run', '--animate', 'trial.png'], "'trial.png': the file name must end in .gif"),
            (['run', '--animate', 'a.gif', '--fps', '0'], '--fps 0 must be > 0'),
            (['animate', str(tmp_path / 'none.mcap'), 'a.gif'], 'no such bag'),
            (['animate', str(no_states), 'a.gif'], 'no shepherd_msgs/WorldState messages')):
        done = subprocess.run(['shepherd', *argv], env=ros_env.env, capture_output=True,
                              text=True, timeout=60, cwd=tmp_path)
        assert done.returncode == 2 and needle in done.stderr, (argv, done.stderr)
        assert done.stderr.count('\n') == 1
    assert not list(tmp_path.glob('*.gif'))
