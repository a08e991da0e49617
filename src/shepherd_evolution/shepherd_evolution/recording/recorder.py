"""`Recorder`: the topics of a live ROS graph, raw, into a `BagWriter`, reporting its progress.

While it records, the recorder publishes shepherd_msgs/RecorderProgress on
`/recorder_progress` (progress.py): for every stamped topic (`stamps`), the stamp of the last
message written. A lockstep sim_node waits for it (`shepherd_sim.recorder_gate`), so a
recording of a lockstep trial is complete whatever the load.
"""
from __future__ import annotations

import fnmatch
import functools
import threading
import time
from typing import Iterable

from .bag_format import BagError, BagMessage
from .interfaces import message_class
from .progress import ProgressReport
from .qos import matching_qos, offered_qos
from .stamps import read_stamp, stamp_offset
from .writer import BagWriter


def is_hidden(topic: str) -> bool:
    """Tell whether a part of the topic name starts with '_' (ROS hides those)."""
    return any(part.startswith('_') for part in topic.split('/') if part)


class Recorder:
    """Record topics of a live ROS graph into a BagWriter, through an existing node.

    `topics=None` records every visible topic (hidden ``_...`` names excluded) found by
    discovery every `discovery_period` s, each with its discovered type; otherwise only the
    named topics (names or glob patterns). A topic is subscribed once a publisher of it is
    known, with the QoS its publishers offer (reliable, and transient local so that the
    publishers' history arrives, when all of them offer it). Messages are taken raw (CDR), never
    deserialized. `stop_on`: a topic-name suffix; the first message on a matching topic
    published after the recorder started (a latched result of an earlier trial does not
    count) ends the recording (`done` is set; `on_stop` is called). `since_start` drops every
    message published before the recorder started (stale latched messages). Log times are
    the wall-clock receive times, publish times the publishers' source timestamps, both in
    ns. `stamps[topic]` lists the stamps of the messages written since the topic's stamps
    last went back (a reset: a new trial); `progress=False` publishes no progress. Call
    `close()` to finish the file.
    """

    def __init__(self, node, path, topics: Iterable[str] | None = None, *,
                 exclude: Iterable[str] = (), stop_on: str | None = None,
                 discovery_period: float = 0.25, flush_period: float = 1.0,
                 depth: int = 5000, compression: str = 'zstd', on_stop=None,
                 since_start: bool = False, progress: bool = True):
        self.node = node
        self.start_ns = time.time_ns()
        self.since_start = since_start
        self.writer = BagWriter(path, compression=compression, flush_period=flush_period)
        self.path = self.writer.path
        self.patterns = list(topics) if topics else None
        self.exclude = list(exclude)
        self.stop_on = stop_on.strip('/') if stop_on else None
        self._closed = False
        self.depth = depth
        self.on_stop = on_stop
        self.done = threading.Event()
        self.stop_message: BagMessage | None = None  # the message that ended the recording
        self._subs: dict[str, object] = {}
        self._offsets: dict[str, int | None] = {}
        self.stamps: dict[str, list[int]] = {}
        self._lock = threading.Lock()
        self._progress = ProgressReport(node, self._last_stamps) if progress else None
        self.discover()
        self._discovery = node.create_timer(discovery_period, self.discover)
        self._flusher = node.create_timer(flush_period, self.writer.flush)

    @property
    def topics(self) -> list[str]:
        return sorted(self._subs)

    def counts(self) -> dict[str, int]:
        return {t: i.count for t, i in self.writer.topics.items()}

    def stamp_lists(self) -> dict[str, list[int]]:
        """Return a copy of `stamps`."""
        with self._lock:
            return {t: list(s) for t, s in self.stamps.items()}

    def drain(self, complete, quiet: float, limit: float, spin=None, stop=None) -> None:
        """Record until complete() or until no message came for `quiet` s.

        complete() is checked every 0.2 s; at most `limit` s, or until stop(). `spin` handles
        callbacks; None: another thread spins the node meanwhile.
        """
        t_end = time.monotonic() + limit
        seen, t_last, t_check = -1, time.monotonic(), 0.0
        while time.monotonic() < t_end and not (stop and stop()):
            if spin is None:
                time.sleep(0.05)
            else:
                spin()
            now = time.monotonic()
            total = sum(self.counts().values())
            if total != seen:
                seen, t_last = total, now
            elif now - t_last >= quiet:
                return
            if now - t_check >= 0.2:
                t_check = now
                if complete():
                    return

    def _last_stamps(self) -> list[tuple[str, int]]:
        """(topic, stamp of the last message written; -1: none) for every stamped topic."""
        with self._lock:
            return [(t, s[-1] if s else -1) for t, s in self.stamps.items()]

    def wants(self, topic: str) -> bool:
        """Tell whether this recorder records `topic` once a publisher of it appears."""
        from shepherd_sim.conversions import RECORDER_PROGRESS
        if topic == RECORDER_PROGRESS:
            return False
        if topic == self.path.name or any(fnmatch.fnmatchcase(topic, p) for p in self.exclude):
            return False
        if self.patterns is None:
            return not is_hidden(topic)
        return any(topic == p or fnmatch.fnmatchcase(topic, p) for p in self.patterns)

    def discover(self) -> None:
        """Subscribe to every wanted topic not yet recorded."""
        if self.done.is_set():
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or not types or not self.wants(topic):
                continue
            offered = self._offered(topic)
            if offered:  # seen through subscribers only: their QoS says nothing; wait
                self._subscribe(topic, types[0], offered)

    def _offered(self, topic: str) -> list:
        return offered_qos(self.node, topic)

    def _subscribe(self, topic: str, msgtype: str, offered: list) -> None:
        try:
            cls = message_class(msgtype)
            self.writer.add_topic(topic, msgtype, offered)
        except BagError as exc:
            self.node.get_logger().warning(f'not recording {topic}: {exc}')
            self._subs[topic] = None
            return
        qos = matching_qos(self.writer.topics[topic].qos, self.depth)
        self._offsets[topic] = stamp_offset(msgtype)
        if self._offsets[topic] is not None:
            with self._lock:
                self.stamps.setdefault(topic, [])
        stop = bool(self.stop_on) and topic.rstrip('/').endswith(self.stop_on)
        # (data, info): rclpy then passes the MessageInfo with the source timestamp.
        callback = functools.partial(self._on_message, topic, stop)
        self._subs[topic] = self.node.create_subscription(cls, topic, callback, qos, raw=True)
        self.node.get_logger().debug(f'recording {topic} [{msgtype}]')

    def _on_message(self, topic, stop, data, info):
        if self._closed:
            return
        now = time.time_ns()
        pub = (info.get('source_timestamp') if info else None) or now
        stale = pub < self.start_ns
        if stale and self.since_start:
            return
        self.writer.write(topic, data, now, pub)
        offset = self._offsets.get(topic)
        if offset is not None:
            stamp = read_stamp(data, offset)
            if stamp is not None:
                with self._lock:
                    seen = self.stamps[topic]
                    if seen and stamp < seen[-1]:
                        seen.clear()   # the stamps went back: a new trial
                    seen.append(stamp)
                if self._progress is not None:
                    self._progress.changed()
        if stop and not stale:
            if self.stop_message is None:
                self.stop_message = BagMessage(topic, self.writer.topics[topic].msgtype, now,
                                               pub, bytes(data))
            self.done.set()
            if self.on_stop is not None:
                self.on_stop()

    def close(self) -> None:
        """Stop subscribing, say so to the sims, and finish the file (idempotent)."""
        self.done.set()
        if not self._closed and self._progress is not None:
            self._progress.close()        # closing, acknowledged by the sims
        self._closed = True
        with self._lock:
            for t in (self._discovery, self._flusher):
                try:
                    self.node.destroy_timer(t)
                except Exception:  # already destroyed with the node
                    pass
            for sub in self._subs.values():
                if sub is not None:
                    try:
                        self.node.destroy_subscription(sub)
                    except Exception:  # already destroyed with the node
                        pass
            self._subs = {}
            self.writer.close()
        self._progress = None
