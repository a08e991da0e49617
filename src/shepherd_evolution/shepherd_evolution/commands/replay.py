"""`shepherd replay FILE.mcap`: republish a recorded bag with its original timing.

Each message goes out on its recorded topic, with the recorded type and (first offered)
QoS, at its recorded log time scaled by 1/--rate; `/clock` is replayed like any other
topic, so nodes and RViz with use_sim_time follow the recording. Messages are republished
as recorded (CDR), without deserializing them. `/rosout` and `/parameter_events` are left
out unless named in --topics. A replay that falls behind (reading the next chunk of the bag,
a busy machine) goes on from there with the recorded gaps instead of sending what is late
in one burst, which a subscriber of small depth (`ros2 topic echo`: 5) would lose. Before
it exits, every matched reliable subscriber has acknowledged every message (at most
ACK_WAIT s) and a best-effort one has had LINGER s to take the last ones.
"""
from __future__ import annotations

import sys
import time

from shepherd_sim.errors import ShepherdError

SKIPPED = ('/rosout', '/parameter_events')
ACK_WAIT = 10.0  # s at most for reliable subscribers to acknowledge the last messages
#                  (a lost sample is repaired at the writer's next heartbeat: Fast DDS, 3 s)
LINGER = 1.0     # s the publishers stay after the last message for best-effort subscribers
DELAY = 1.0      # s between creating the publishers (or the live view) and the first message
SLIP = 0.01      # s behind schedule after which the schedule moves instead of catching up


def add_arguments(parser):
    parser.add_argument('file', metavar='FILE.mcap', help='a rosbag2 MCAP file')
    parser.add_argument('--rate', type=float, default=1.0, metavar='X',
                        help='playback speed factor (default: 1, real time)')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--topics', nargs='+', metavar='T', default=None,
                        help='topics (names or glob patterns) to replay; default: all')
    parser.add_argument('--delay', type=float, default=None, metavar='S',
                        help='wait S seconds after creating the publishers, so subscribers '
                             f'can connect (default: {DELAY:g})')
    parser.add_argument('--wait-for-subscribers', action='store_true',
                        help='before the --delay, wait until every replayed topic has a '
                             'subscriber (Ctrl-C to give up)')
    parser.add_argument('--domain-id', type=int, default=None, metavar='N',
                        help='ROS domain id, without --foxglove (default: ROS_DOMAIN_ID)')
    from ..recording.live_view import add_live_arguments
    add_live_arguments(parser.add_argument_group('live view (instead of ROS publishers)'))


def _plan(info, topics):
    """Topics to replay, with their types and QoS dicts."""
    import fnmatch
    chosen = {}
    for name, t in sorted(info.topics.items()):
        if topics is None:
            if name in SKIPPED:
                continue
        elif not any(name == p or fnmatch.fnmatchcase(name, p) for p in topics):
            continue
        if t.count:
            chosen[name] = t
    return chosen


def _check(args):
    """Refuse bad values and options that would do nothing (one line); the LiveOptions."""
    from ..recording.live_view import LiveOptions
    live = LiveOptions.from_args(args)
    if args.delay is not None and getattr(args, 'foxglove_wait', None) is not None:
        raise ShepherdError(f'--delay {args.delay:g} and --foxglove-wait '
                            f'{args.foxglove_wait:g}: the live view waits for its client '
                            'instead of a delay; give one of them')
    if args.foxglove is not None and args.domain_id is not None:
        raise ShepherdError(f'--domain-id {args.domain_id} does nothing with --foxglove (the '
                            'live view replays without ROS)')
    if args.foxglove is not None and args.wait_for_subscribers:
        raise ShepherdError('--wait-for-subscribers does nothing with --foxglove (the live view '
                            'has no ROS subscribers; use --foxglove-wait S)')
    if args.delay is None:
        args.delay = DELAY
    if args.delay < 0:
        raise ShepherdError(f'--delay {args.delay} must be >= 0')
    return live


def run(args) -> int:
    if not args.rate > 0:
        raise ShepherdError(f'--rate {args.rate} must be > 0')
    live = _check(args)
    from ..recording.bag_format import BagError
    from ..recording.interfaces import message_class
    from ..recording.qos import qos_profile
    from ..recording.reader import bag_info, iter_messages
    info = bag_info(args.file)
    plan = _plan(info, args.topics)
    if not plan:
        raise ShepherdError(f'{args.file}: no messages on the chosen topics '
                            f'({", ".join(args.topics) if args.topics else "all"})')
    if args.foxglove is not None:
        from ..recording.live_view import serve_replay
        return serve_replay(live, args.file, plan, _play,
                            rate=args.rate, delay=args.delay, loop=args.loop)
    import rclpy
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions

    init = {'signal_handler_options': SignalHandlerOptions.NO}
    if args.domain_id is not None:
        init['domain_id'] = args.domain_id
    context = rclpy.Context()
    rclpy.init(context=context, **init)
    try:
        node = rclpy.create_node('shepherd_replay', context=context, enable_rosout=False,
                                 start_parameter_services=False)
        pubs = {}
        for name, t in plan.items():
            try:
                cls = message_class(t.msgtype)
            except BagError as exc:
                print(f'shepherd replay: skipping {name}: {exc}', file=sys.stderr)
                continue
            pubs[name] = node.create_publisher(cls, name, qos_profile(t.qos[0] if t.qos
                                                                      else None))
        total = sum(plan[n].count for n in pubs)
        print(f'shepherd replay: {total} messages on {len(pubs)} topics, {info.duration:.1f} s '
              f'recorded, at {args.rate:g}x{" (looping)" if args.loop else ""}',
              file=sys.stderr, flush=True)
        while args.wait_for_subscribers and not all(
                p.get_subscription_count() for p in pubs.values()):
            time.sleep(0.05)
        time.sleep(args.delay)
        sent = 0
        while True:
            sent += _play(args.file, pubs, args.rate, iter_messages)
            if not args.loop:
                break
        unacked = _deliver(node, pubs, Duration)
        print(f'shepherd replay: published {sent} messages', file=sys.stderr)
        if unacked:
            print(f'shepherd replay: not every subscriber of {", ".join(unacked)} acknowledged '
                  f'the last messages within {ACK_WAIT:g} s', file=sys.stderr)
    finally:
        rclpy.shutdown(context=context)
    return 0


def _deliver(node, pubs, duration, ack_wait=ACK_WAIT, linger=LINGER) -> list[str]:
    """Wait for the subscribers to have the last messages; return the topics not acknowledged.

    Reliable subscribers acknowledge (at most `ack_wait` s for all); when a best-effort one
    is matched, the publishers stay `linger` s more, since nothing says when it has them.
    """
    from rclpy.qos import ReliabilityPolicy
    deadline = time.monotonic() + ack_wait
    unacked = [name for name, pub in pubs.items() if not pub.wait_for_all_acked(
        duration(seconds=max(0.0, deadline - time.monotonic())))]
    best_effort = any(info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                      for name in pubs for info in _subscriptions(node, name))
    if best_effort:
        time.sleep(linger)
    return unacked


def _subscriptions(node, topic: str) -> list:
    try:
        return node.get_subscriptions_info_by_topic(topic)
    except Exception:  # a graph query racing with shutdown: nothing to wait for
        return []


def _play(path, pubs, rate, iter_messages, clock=time.monotonic, sleep=time.sleep,
          slip=SLIP) -> int:
    """One pass over the bag in log-time order, paced by the recorded log times.

    Message k goes out `(log_time_k - log_time_0) / rate` s after the first, on `clock`,
    plus the time the replay fell behind: a message more than `slip` s late moves the
    schedule of every later one by its lateness (the recorded gaps are kept, no burst).
    """
    t0_wall = None
    t0_bag = None
    sent = 0
    for m in iter_messages(path, list(pubs)):
        if t0_wall is None:
            t0_wall, t0_bag = clock(), m.log_time
        due = t0_wall + (m.log_time - t0_bag) / 1e9 / rate
        delay = due - clock()
        if delay > 0:
            sleep(delay)
        elif delay < -slip:
            t0_wall -= delay
        pubs[m.topic].publish(bytes(m.data))
        sent += 1
    return sent
