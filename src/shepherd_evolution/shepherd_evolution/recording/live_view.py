"""The live view: a Foxglove WebSocket server fed by a running graph or a replayed bag.

`LiveView(address)` serves the Foxglove WebSocket protocol (foxglove-sdk, behind the relay of
live_relay.py) on HOST:PORT and publishes

* `/scene` (`foxglove.SceneUpdate`, see scene.py): robots, goal, goal region, sim time;
* `/reading_counts` (JSON): tick, sim_time and how many shepherds read nothing, sheep,
  shepherd, goal (and the 6-state readings), every tick: Fig. 4 live;
* every ROS topic it is given (`/world_state`, `/shepherd_<i>/line_of_sight`,
  `/trial_result`, ...) as a channel of schema encoding `ros2msg` (the `.msg` text with its
  dependencies, as recording/writer.py writes it into bags) and message encoding `cdr`: the
  bytes as published, so a layout works on live data and on recorded bags alike.

`publish(topic, msgtype, cdr)` is the single entry: `RosTap` feeds it from a live graph
(raw subscriptions on an existing rclpy node, every visible topic, QoS matched to the
publishers), `shepherd replay --foxglove` from a bag. The scene and the counts are made
from the `shepherd_msgs/msg/WorldState` messages that pass through, when they are sent.

A late viewer misses nothing: every channel keeps the current trial's messages (the newest
HISTORY_BYTES of them, IMAGE_HISTORY_BYTES for images; the scene and the counts are rebuilt
from the kept world states), and a subscription gets them first, in the order published,
then the live stream. A channel's trial starts over when its stamps go back (a reset), and
at `new_trial()`. A `shepherd_msgs/msg/TrialResult` is held back until `release_results()`
(the graph delivered the rest of its trial), the next trial's first world state, or
`close()`: it comes after every message of its trial, so a client may stop reading there.
`close(reason)` delivers what was published, closes every client with 1001 and the reason,
stops the server and frees the port.
"""
from __future__ import annotations

from dataclasses import dataclass
import errno
import functools
import json
import sys
import time

from shepherd_sim import paper
from shepherd_sim.errors import ShepherdError

DEFAULT_HOST = '127.0.0.1'
DEFAULT_PORT = 8765
DEFAULT_ADDRESS = f'{DEFAULT_HOST}:{DEFAULT_PORT}'
SCENE_TOPIC = '/scene'
COUNTS_TOPIC = '/reading_counts'
WORLD_STATE_TYPE = 'shepherd_msgs/msg/WorldState'
RESULT_TYPE = 'shepherd_msgs/msg/TrialResult'
IMAGE_TYPES = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage')
HISTORY_BYTES = 64 * 2 ** 20        # kept per channel (a paper trial's world_state: 13 MB)
IMAGE_HISTORY_BYTES = 8 * 2 ** 20   # kept per image channel
SKIPPED = ('/rosout', '/parameter_events')
SETTLE = 1.0               # s without a new subscription or channel: the client is set up
COMPLETE_WAIT = 30.0       # s at most for the rest of a trial after its trial_result


def parse_address(text: str, option: str = '--foxglove') -> tuple[str, int]:
    """'[HOST:]PORT' -> (host, port); ShepherdError naming the value otherwise."""
    host, sep, port = str(text).strip().rpartition(':')
    if not sep:
        host = DEFAULT_HOST
    host = host.strip('[]') or DEFAULT_HOST
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not 0 <= number <= 65535:
        raise ShepherdError(f'{option} {text!r}: expected [HOST:]PORT with PORT in 0..65535 '
                            f'(default {DEFAULT_ADDRESS})')
    return host, number


def counts_schema() -> dict:
    """JSON schema of the /reading_counts messages."""
    props = {'tick': {'type': 'integer'}, 'sim_time': {'type': 'number'}}
    props.update({name: {'type': 'integer'} for name in paper.READING_NAMES})
    return {'type': 'object', 'title': 'shepherd.ReadingCounts', 'properties': props}


def history_bytes(msgtype: str) -> int:
    """Bytes of the current trial a channel of this type keeps."""
    return IMAGE_HISTORY_BYTES if msgtype in IMAGE_TYPES else HISTORY_BYTES


class _Derive:
    """Build the scene and the counts of a CDR world state (in the relay's thread)."""

    def __init__(self, robot_radius: float, frame_id: str):
        from .scene import SceneBuilder
        self.builder = SceneBuilder(robot_radius, frame_id)
        self.last = (None, None)            # (cdr, state): both are made from one state

    def state(self, data: bytes):
        if self.last[0] is not data:
            from rclpy.serialization import deserialize_message
            from shepherd_msgs.msg import WorldState
            self.last = (data, deserialize_message(data, WorldState))
        return self.last[1]

    def scene(self, data: bytes) -> bytes:
        return self.builder.update(self.state(data)).encode()

    def counts(self, data: bytes) -> bytes:
        from .scene import reading_counts
        return json.dumps(reading_counts(self.state(data), paper.READING_NAMES)).encode()


class LiveView:
    """A Foxglove WebSocket server with the scene, the counts and raw ROS channels.

    The SDK server listens on a private loopback port behind a `Relay` on HOST:PORT (see
    live_relay.py), which keeps the trial for late subscribers and delivers everything
    before `close()` closes the clients with a status code.
    """

    def __init__(self, address: str = DEFAULT_ADDRESS, *, robot_radius: float = paper.r,
                 frame_id: str = 'world', name: str = 'shepherd', option: str = '--foxglove'):
        import threading

        import foxglove
        from foxglove.channels import SceneUpdateChannel

        from .live_relay import Relay
        host, port = parse_address(address, option)
        self.context = foxglove.Context()
        self.server = foxglove.start_server(name=name, host='127.0.0.1', port=0,
                                            context=self.context)
        try:
            self.relay = Relay(host, port, self.server.port)
        except OSError as exc:
            self.server.stop()
            reason = exc.strerror or str(exc)
            if exc.errno == errno.EADDRINUSE:
                reason = f'port {port} is already in use'
            raise ShepherdError(f'{option} {host}:{port}: cannot serve the live view there '
                                f'({reason}); choose another [HOST:]PORT') from None
        self.host = host
        self.scene_channel = SceneUpdateChannel(SCENE_TOPIC, context=self.context)
        self.counts_channel = foxglove.Channel(COUNTS_TOPIC, schema=counts_schema(),
                                               context=self.context)
        derive = _Derive(robot_radius, frame_id)
        self.derived = ((self.scene_channel.id(), derive.scene),
                        (self.counts_channel.id(), derive.counts))
        for cid, _ in self.derived:
            self.relay.configure(cid, HISTORY_BYTES)
        self.channels: dict[str, object] = {}
        self.stamp_offsets: dict[str, int | None] = {}
        self.stamps: dict[str, int] = {}       # topic -> last stamp (ns)
        self.held: list[tuple] = []            # trial results not sent yet
        self.lock = threading.Lock()
        self.advertised = time.monotonic()   # when the last channel was added
        self.states = 0           # world states published
        self.closed = False

    @property
    def port(self) -> int:
        return self.relay.port

    @property
    def url(self) -> str:
        return f'ws://{self.host}:{self.port}'

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def channel(self, topic: str, msgtype: str):
        """Return the ros2msg/cdr channel of a ROS topic (advertised on first use)."""
        import foxglove

        from .interfaces import message_definition, normalize_type
        from .stamps import stamp_offset
        with self.lock:
            ch = self.channels.get(topic)
            if ch is None:
                msgtype = normalize_type(msgtype)
                schema = foxglove.Schema(name=msgtype, encoding='ros2msg',
                                         data=message_definition(msgtype).encode())
                ch = foxglove.Channel(topic, schema=schema, message_encoding='cdr',
                                      context=self.context)
                self.relay.configure(ch.id(), history_bytes(msgtype))
                self.stamp_offsets[topic] = stamp_offset(msgtype)
                self.channels[topic] = ch
                self.advertised = time.monotonic()
            return ch

    def publish(self, topic: str, msgtype: str, data: bytes, log_time: int | None = None,
                keep: bool = True):
        """Send one CDR message; a WorldState also makes the scene and the counts.

        `keep=False`: to the subscribers only, not kept for later ones (not the trial's).
        """
        if self.closed:
            return
        ch = self.channel(topic, msgtype)
        data = bytes(data)
        log_time = time.time_ns() if log_time is None else int(log_time)
        kind = ch.schema_name()
        with self.lock:
            if kind == RESULT_TYPE and keep:
                self.held.append((ch.id(), log_time, data, self._went_back(topic, data)))
                return
            new_trial = self._went_back(topic, data) if keep else False
            if kind == WORLD_STATE_TYPE:
                if new_trial:
                    self._release()          # the results of the trial before, after it
                self.relay.publish(ch.id(), log_time, data, self.derived, new_trial, keep)
                self.states += 1
            else:
                self.relay.publish(ch.id(), log_time, data, (), new_trial, keep)

    def _went_back(self, topic: str, data: bytes) -> bool:
        """Whether the message's stamp is before the topic's last one (a new trial)."""
        from .stamps import read_stamp
        offset = self.stamp_offsets.get(topic)
        stamp = read_stamp(data, offset) if offset is not None else None
        if stamp is None:
            return False
        last = self.stamps.get(topic)
        self.stamps[topic] = stamp
        return last is not None and stamp < last

    def release_results(self) -> None:
        """Send the trial results held back: the rest of their trial was published."""
        with self.lock:
            self._release()

    def _release(self) -> None:
        for cid, log_time, data, new_trial in self.held:
            self.relay.publish(cid, log_time, data, (), new_trial, True)
        self.held = []

    def new_trial(self) -> None:
        """Forget what the channels kept: a late subscriber gets the trial from here on."""
        with self.lock:
            self._release()
            self.stamps.clear()
            self.relay.new_trial()

    def wait_for_viewer(self, seconds: float, spin=time.sleep, settle: float = SETTLE) -> bool:
        """Wait until a client has subscribed to what it asked for; spin(dt) meanwhile.

        That is: some channel is subscribed, and neither the subscriptions nor the channels
        changed for `settle` s (a client subscribes when it sees a channel advertised). Give
        up after `seconds` s without any subscription (False), or after `seconds` + 10
        `settle` s of subscriptions that keep changing.
        """
        deadline = time.monotonic() + seconds
        while True:
            now = time.monotonic()
            if self.relay.watched_any():
                if now - max(self.relay.changed, self.advertised) >= settle or \
                        now >= deadline + 10 * settle:
                    return True
            elif now >= deadline:
                return False
            spin(0.05)

    def new_session(self) -> None:
        """Tell the clients that time starts over (a replay loop); a new trial."""
        self.new_trial()
        self.server.clear_session()

    def close(self, reason: str = 'the live view is closing') -> None:
        """Deliver what was published, close every client (1001, `reason`), free the port.

        Idempotent. A client that takes nothing for the relay's DELIVERY_TIMEOUT is closed
        anyway, with a warning on stderr.
        """
        if self.closed:
            return
        self.release_results()
        self.closed = True
        try:
            late = self.relay.close(reason)
        finally:
            for ch in [self.scene_channel, self.counts_channel, *self.channels.values()]:
                ch.close()
            self.server.stop()
            self.relay.shutdown()
        if late:
            print(f'live view: {late} client(s) had not received everything when the view '
                  'closed', file=sys.stderr)


class RosTap:
    """Forward every visible topic of a live graph to a LiveView, from a node of its own.

    The node lives in the context of `node` (the caller's) and is spun by a thread of its own,
    so that the caller's node answers its own callbacks however much the tap has to forward.
    Topics are found by discovery every `period` s and subscribed raw (CDR), once a publisher
    is known, with a QoS that matches the publishers (recording/qos.py), as the recorder
    does; hidden topics, `/rosout` and `/parameter_events` are left out. Messages published
    before `since_ns` (time.time_ns(); None: none) go to the view's subscribers but are not
    kept. The tap reports its progress as a recorder does (progress.py), so a lockstep sim
    holds its next tick while the tap lags: the view gets every message of a lockstep trial,
    however busy the machine.
    """

    def __init__(self, node, view: LiveView, period: float = 0.25, depth: int = 5000):
        import threading

        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = node.context
        self.node = rclpy.create_node('shepherd_live_view', context=self.context,
                                      enable_rosout=False, start_parameter_services=False)
        self.view, self.depth = view, depth
        self.lock = threading.Lock()
        self.subs: dict[str, object] = {}
        self.forwarded = 0
        self.received: dict[str, int] = {}       # topic -> messages forwarded
        self.offsets: dict[str, int | None] = {}
        self.stamps: dict[str, list[int]] = {}   # topic -> stamps of its current trial
        self.last: dict[str, bytes] = {}         # topic -> its last message
        self.since_ns: int | None = None
        from .progress import ProgressReport
        # a lockstep sim holds its next tick while the tap lags, as for a recorder
        self.progress = ProgressReport(self.node, self._last_stamps)
        self.discover()
        self.timer = self.node.create_timer(period, self.discover)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.stopping = False
        self.thread = threading.Thread(target=self._spin, name='live-view-tap', daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            while not self.stopping and self.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:
            if self.context.ok() and not self.stopping:
                raise                      # not the end of the context: a real error

    def discover(self) -> None:
        with self.lock:
            self._discover()

    def _discover(self) -> None:
        from .bag_format import BagError
        from .interfaces import message_class
        from .qos import matching_qos, offered_qos
        from .recorder import is_hidden
        from .stamps import stamp_offset
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subs or not types or is_hidden(topic) or topic in SKIPPED:
                continue
            offered = offered_qos(self.node, topic)
            if not offered:
                # seen through subscribers only: their QoS says nothing (a best-effort guess
                # loses messages under load); wait for a publisher
                continue
            try:
                cls = message_class(types[0])
                self.view.channel(topic, types[0])
            except BagError as exc:
                self.node.get_logger().warning(f'live view: not showing {topic}: {exc}')
                self.subs[topic] = None
                continue
            qos = matching_qos(offered, self.depth)
            self.offsets[topic] = stamp_offset(types[0])
            callback = functools.partial(self._forward, topic, types[0])
            self.subs[topic] = self.node.create_subscription(cls, topic, callback, qos, raw=True)

    def _forward(self, topic, msgtype, data, info):
        from .stamps import read_stamp
        published = (info.get('source_timestamp') if info else None) or time.time_ns()
        if self.since_ns is not None and published < self.since_ns:
            self.view.publish(topic, msgtype, data, keep=False)
            return
        self.forwarded += 1
        self.received[topic] = self.received.get(topic, 0) + 1
        self.last[topic] = data
        offset = self.offsets.get(topic)
        stamp = read_stamp(data, offset) if offset is not None else None
        if stamp is not None:
            seen = self.stamps.setdefault(topic, [])
            if seen and stamp < seen[-1]:
                seen.clear()              # the stamps went back: a new trial
            seen.append(stamp)
        self.view.publish(topic, msgtype, data)
        if stamp is not None:
            self.progress.changed()

    def _last_stamps(self) -> list[tuple[str, int]]:
        return [(t, s[-1] if s else -1) for t, s in list(self.stamps.items())]

    def wait_complete(self, result_topic: str, spin, limit: float = COMPLETE_WAIT) -> list:
        """Wait until every topic forwarded has each tick of the trial just ended.

        The trial is the one of the last message of `result_topic`; at most `limit` s, then
        return what is missing (`lost_ticks`).
        """
        from rclpy.serialization import deserialize_message
        from shepherd_msgs.msg import TrialResult

        from .completeness import lost_ticks, result_namespace, trial_expected
        trial = deserialize_message(bytes(self.last[result_topic]), TrialResult)
        if trial.ticks == 0:
            return []
        end = time.monotonic() + limit
        while True:
            expected, period = trial_expected(trial, result_namespace(result_topic),
                                              self.stamps, self.subs.__contains__)
            expected = {t: ticks for t, ticks in expected.items() if self.subs.get(t)}
            lost = lost_ticks(self.stamps, expected, period)
            if not lost or time.monotonic() >= end:
                return lost
            spin(0.05)

    def wait_discovered(self, topics, spin, limit: float = 10.0) -> list[str]:
        """Spin and discover until every one of `topics` is forwarded; return the missing."""
        end = time.monotonic() + limit
        while True:
            missing = [t for t in topics if t not in self.subs]
            if not missing or time.monotonic() >= end:
                return missing
            spin(0.05)
            self.discover()

    def wait_for(self, topic: str, count: int, spin, limit: float = 10.0) -> bool:
        """Spin until `count` messages of `topic` were forwarded (at most `limit` s)."""
        end = time.monotonic() + limit
        while self.received.get(topic, 0) < count:
            if time.monotonic() >= end:
                return False
            spin(0.05)
        return True

    def wait_matched(self, spin, limit: float = 5.0) -> bool:
        """Spin until every subscription is matched with its publishers (at most `limit` s).

        A subscription shows in the graph before the publishers' side has matched it; what
        they publish meanwhile (the state of tick 0 at a reset) would not reach the view.
        """
        end = time.monotonic() + limit
        while any(sub is not None and sub.get_publisher_count() == 0
                  and self.node.count_publishers(topic) > 0
                  for topic, sub in self.subs.items()):
            if time.monotonic() >= end:
                return False
            spin(0.05)
        return True

    def drain(self, spin, quiet: float = 0.2, limit: float = 2.0) -> None:
        """Spin until no message has come for `quiet` s (at most `limit` s).

        The client's own subscriptions see the end of a trial first; the last messages of
        the graph may still be queued for ours.
        """
        end = time.monotonic() + limit
        while time.monotonic() < end:
            seen = self.forwarded
            spin(quiet)
            if self.forwarded == seen:
                return

    def close(self) -> None:
        """Tell the sims the tap is gone, stop the thread and destroy the node (idempotent)."""
        self.progress.close()
        self.stopping = True
        if self.thread.is_alive():
            self.thread.join(5.0)
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        except Exception:  # already gone with the context
            pass


# --- `shepherd run --foxglove` -----------------------------------------------------------

def add_live_arguments(group, *, wait: bool = True) -> None:
    group.add_argument('--foxglove', nargs='?', const=DEFAULT_ADDRESS, default=None,
                       metavar='[HOST:]PORT',
                       help='serve a live view to the Foxglove app (WebSocket) on HOST:PORT '
                            f'(default {DEFAULT_ADDRESS}; port 0: any free port)')
    if wait:
        group.add_argument('--foxglove-wait', type=float, default=None, metavar='S',
                           help='with --foxglove: wait up to S s for a Foxglove client, then '
                                'until it has subscribed to what it asks for (no change for '
                                f'{SETTLE:g} s), before the first message (default: no wait)')


@dataclass(frozen=True)
class LiveOptions:
    """--foxglove [HOST:]PORT and --foxglove-wait S, parsed once by the command."""

    address: str | None          # where to serve the live view; None: no live view
    wait: float = 0.0            # s to wait for a client before the first message (0: none)

    @classmethod
    def from_args(cls, args) -> 'LiveOptions':
        """Parse the options; a bad wait, or one without --foxglove, is one line."""
        wait = getattr(args, 'foxglove_wait', None)
        if wait is None:
            return cls(args.foxglove)
        if args.foxglove is None:
            raise ShepherdError(f'--foxglove-wait {wait:g} needs --foxglove (there is no live '
                                'view to wait for)')
        if not wait >= 0:
            raise ShepherdError(f'--foxglove-wait {wait:g} must be >= 0')
        return cls(args.foxglove, float(wait))


def announce(view: LiveView) -> None:
    """Print where the live view is served, on one line of stdout."""
    from .layout import SHIPPED, SHIPPED_CLASSIC
    print(f'live view: {view.url} (Foxglove: Open connection > Foxglove WebSocket; layout '
          f'{SHIPPED}, for Lichtblick and Studio 1.x {SHIPPED_CLASSIC})', flush=True)


def _wait_for_viewer(view: LiveView, wait: float, spin=time.sleep) -> None:
    if wait > 0 and not view.wait_for_viewer(wait, spin):
        print(f'live view: no client subscribed within {wait:g} s; starting', file=sys.stderr,
              flush=True)


class _LiveRun:
    """The live view of `shepherd run`: started before the graph, fed by the SimClient.

    `attach` forwards every topic of the graph, advertised before the trial starts, and
    with --foxglove-wait holds the trial until the client has subscribed; the view keeps the
    trial from there for later subscribers. `finish` forwards the rest of the trial, then
    its `trial_result`, before the view closes.
    """

    def __init__(self, view: LiveView | None, wait: float):
        self.view, self.wait, self.tap = view, wait, None
        self.before: dict[str, int] = {}       # messages per topic forwarded before the trial

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if self.tap is not None:
            self.tap.close()
        if self.view is not None:
            self.view.close('the trial is over' if exc_type is None else
                            'the run stopped')
        return False

    def attach(self, client, topics=()) -> None:
        """Forward the graph's topics (`topics` at least) through the client's node."""
        if self.view is None:
            return
        self.tap = RosTap(client.node, self.view)
        missing = self.tap.wait_discovered(topics, client.spin_for)
        if missing:
            print(f'live view: not showing {", ".join(missing)} (not in the graph)',
                  file=sys.stderr, flush=True)
        self.tap.wait_matched(client.spin_for)
        _wait_for_viewer(self.view, self.wait, client.spin_for)
        self.view.new_trial()
        self.tap.since_ns = time.time_ns()   # the sim's start-up state is not the trial's
        self.before = dict(self.tap.received)

    def finish(self, client, result_topic: str | None = None) -> None:
        """After the trial: forward the rest of it, then `result_topic`, then what is queued.

        The trial result comes once every topic forwarded has each of the trial's ticks (at
        most COMPLETE_WAIT s; what is missing then is named on stderr).
        """
        if self.tap is None:
            return
        from .completeness import describe
        if result_topic is not None and result_topic in self.tap.subs:
            if not self.tap.wait_for(result_topic, self.before.get(result_topic, 0) + 1,
                                     client.spin_for):
                print(f'live view: {result_topic} did not arrive', file=sys.stderr, flush=True)
            else:
                lost = self.tap.wait_complete(result_topic, client.spin_for)
                if lost:
                    print(f'live view: not every tick arrived: {describe(lost)}',
                          file=sys.stderr, flush=True)
        self.tap.drain(client.spin_for)
        self.view.release_results()
        self.tap.close()


def open_live(options: LiveOptions, scenario) -> _LiveRun:
    """Open the live view asked for by --foxglove (a no-op without it), before any node."""
    if options.address is None:
        return _LiveRun(None, 0.0)
    view = LiveView(options.address, robot_radius=scenario.world.robot_radius)
    announce(view)
    return _LiveRun(view, options.wait)


# --- `shepherd replay --foxglove` --------------------------------------------------------

class _Forward:
    """A publisher look-alike for the replay loop: publish(cdr) goes to the live view."""

    def __init__(self, view: LiveView, topic: str, msgtype: str):
        self.view, self.topic, self.msgtype = view, topic, msgtype

    def publish(self, data: bytes) -> None:
        self.view.publish(self.topic, self.msgtype, data)


def serve_replay(options: LiveOptions, path, plan: dict, play, *, rate: float, delay: float,
                 loop: bool) -> int:
    """Replay a bag into a live view, without a ROS graph.

    `play(path, sinks, rate, iter_messages)` paces the messages as `shepherd replay` does;
    without --foxglove-wait the first message goes `delay` s after the view opened.
    """
    from .reader import iter_messages
    with LiveView(options.address) as view:
        announce(view)
        from .bag_format import BagError
        sinks = {}
        for name, t in plan.items():
            try:
                view.channel(name, t.msgtype)            # advertise before the first message
            except BagError as exc:
                print(f'shepherd replay: skipping {name}: {exc}', file=sys.stderr)
                continue
            sinks[name] = _Forward(view, name, t.msgtype)
        total = sum(plan[name].count for name in sinks)
        if options.wait > 0:
            _wait_for_viewer(view, options.wait)
        else:
            time.sleep(delay)
        print(f'shepherd replay: {total} messages on {len(sinks)} topics to {view.url}, at '
              f'{rate:g}x{" (looping)" if loop else ""}', file=sys.stderr, flush=True)
        sent = 0
        while True:
            sent += play(path, sinks, rate, iter_messages)
            view.release_results()       # after every other message of the pass
            if not loop:
                break
            view.new_session()
        view.close('the replay is over')
        print(f'shepherd replay: sent {sent} messages', file=sys.stderr)
    return 0
