"""rosbag2-compatible MCAP files, written and read with the `mcap` library.

What makes a file a rosbag2 MCAP (as rosbag2_storage_mcap writes it, so `ros2 bag play`,
`ros2 bag info`, rosbags and Foxglove all read it):

* header profile ``ros2``;
* one schema per message type, named ``pkg/msg/Type``, encoding ``ros2msg``, whose data is
  the type's ``.msg`` text followed by every dependency, each introduced by a line of 80
  ``=`` and ``MSG: pkg/Type`` (the text is read from ``share/<pkg>/msg/*.msg`` through the
  ament index, as rosbag2 does);
* one channel per topic, message encoding ``cdr``, metadata ``offered_qos_profiles`` (the
  rosbag2 v9 YAML list) and ``topic_type_hash`` (RIHS01, from ``share/<pkg>/msg/*.json``);
* log and publish times in ns; zstd-compressed chunks with message indexes and a summary;
* a ``rosbag2`` metadata record holding ``serialized_metadata`` (bag info, version 9).

The writer finishes a chunk at least every `flush_period` seconds, so a process killed
outright loses only the last chunk: `iter_messages` recovers every completed chunk of a file
that has no summary. The core of this module needs no ROS; `Recorder` and
`deserialize` import rclpy when used.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import fnmatch
import functools
import importlib
import json
import os
from pathlib import Path
import re
import threading
import time
from typing import Iterable, Iterator

from shepherd_sim.errors import ShepherdError

PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
SEPARATOR = '=' * 80 + '\n'
LIBRARY = 'shepherd_evolution.recording.bag'
BAG_VERSION = 9
MCAP_MAGIC = b'\x89MCAP0\r\n'

PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
              'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_TYPE_NAME = re.compile(r'^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg|srv|action)/)?([a-zA-Z][a-zA-Z0-9_]*)$')

# rmw's "infinite" duration as rosbag2 stores it.
INFINITE = {'sec': 9223372036, 'nsec': 854775807}
DEFAULT_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile', 'deadline': dict(INFINITE),
               'lifespan': dict(INFINITE), 'liveliness': 'automatic',
               'liveliness_lease_duration': dict(INFINITE),
               'avoid_ros_namespace_conventions': False}


class BagError(ShepherdError):
    """A bag that cannot be read or written, reported as one line."""


# --- message definitions ---------------------------------------------------------------

def normalize_type(name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    m = _TYPE_NAME.match(name)
    if not m:
        raise BagError(f'message type {name!r} is not of the form pkg/msg/Type')
    return f'{m.group(1)}/{m.group(2) or "msg"}/{m.group(3)}'


def _share_dirs(package: str) -> list[Path]:
    try:
        from ament_index_python.packages import get_package_share_directory
        return [Path(get_package_share_directory(package))]
    except Exception:  # no ament index or package unknown: search the prefix path
        prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
        return [Path(p) / 'share' / package for p in prefixes if p]


def _interface_file(type_name: str, suffix: str) -> Path | None:
    pkg, sub, name = normalize_type(type_name).split('/')
    for share in _share_dirs(pkg):
        p = share / sub / f'{name}{suffix}'
        if p.is_file():
            return p
    return None


_DEFINITIONS: dict[str, str] = {}


def _msg_text(type_name: str) -> str:
    path = _interface_file(type_name, '.msg')
    if path is None:
        raise BagError(f'no .msg definition of {type_name} on AMENT_PREFIX_PATH '
                       '(source scripts/env.sh)')
    return path.read_text()


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVES:
            continue
        deps.add(t if '/' in t else f'{package}/{t}')
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """Return the ``ros2msg`` text of a type with its dependencies, as rosbag2 builds it."""
    root = normalize_type(type_name)
    if root in _DEFINITIONS:
        return _DEFINITIONS[root]
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f'definition of {root} nests too deeply')
        text = _msg_text(name)
        out = text
        for dep in _dependencies(text, name.split('/')[0]):
            if dep not in seen:
                seen.add(dep)
                out += '\n' + SEPARATOR + f'MSG: {dep}\n' + append(dep, depth - 1)
        return out

    _DEFINITIONS[root] = append(root, 50)
    return _DEFINITIONS[root]


def type_hash(type_name: str) -> str:
    """Return the RIHS01 hash of a type from its type description JSON ('' if unknown)."""
    root = normalize_type(type_name)
    path = _interface_file(root, '.json')
    if path is None:
        return ''
    try:
        for h in json.loads(path.read_text()).get('type_hashes', []):
            if h.get('type_name') == root:
                return str(h.get('hash_string', ''))
    except (OSError, ValueError):
        return ''
    return ''


def message_class(type_name: str):
    """Return the Python class of a ROS message type ('pkg/msg/Type')."""
    pkg, sub, name = normalize_type(type_name).split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.{sub}'), name)
    except (ImportError, AttributeError):
        raise BagError(f'message type {type_name} is not installed (source scripts/env.sh)') \
            from None


# --- QoS ---------------------------------------------------------------------------------

def _duration(ns: int) -> dict:
    if ns <= 0 or ns >= 2 ** 63 - 1:
        return dict(INFINITE)
    return {'sec': ns // 10 ** 9, 'nsec': ns % 10 ** 9}


def qos_dict(profile) -> dict:
    """Return the rosbag2 (v9) dictionary of an rclpy QoSProfile."""
    def enum(v):
        return v.name.lower()
    return {'history': enum(profile.history), 'depth': int(profile.depth),
            'reliability': enum(profile.reliability), 'durability': enum(profile.durability),
            'deadline': _duration(profile.deadline.nanoseconds),
            'lifespan': _duration(profile.lifespan.nanoseconds),
            'liveliness': enum(profile.liveliness),
            'liveliness_lease_duration': _duration(
                profile.liveliness_lease_duration.nanoseconds),
            'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions)}


def qos_yaml(profiles: list[dict]) -> str:
    """Return the ``offered_qos_profiles`` channel metadata string (a YAML list)."""
    import yaml
    return yaml.safe_dump(list(profiles), sort_keys=False, default_flow_style=False).strip() \
        if profiles else ''


def qos_profile(d: dict | None):
    """Return an rclpy QoSProfile for a rosbag2 QoS dictionary (for replay)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    d = dict(DEFAULT_QOS, **(d or {}))

    def pick(enum, value, default):
        if isinstance(value, int):
            try:
                return enum(value)
            except ValueError:
                return default
        return getattr(enum, str(value).upper(), default)

    history = pick(HistoryPolicy, d['history'], HistoryPolicy.KEEP_LAST)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    reliability = pick(ReliabilityPolicy, d['reliability'], ReliabilityPolicy.RELIABLE)
    if reliability not in (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT):
        reliability = ReliabilityPolicy.RELIABLE
    durability = pick(DurabilityPolicy, d['durability'], DurabilityPolicy.VOLATILE)
    if durability not in (DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL):
        durability = DurabilityPolicy.VOLATILE
    return QoSProfile(history=history, depth=max(int(d.get('depth') or 10), 1),
                      reliability=reliability, durability=durability)


def offered_qos(node, topic: str) -> list[dict]:
    """Return the QoS dicts the publishers of `topic` offer ([] if the graph query fails)."""
    try:
        infos = node.get_publishers_info_by_topic(topic)
    except Exception:  # graph queries can race with shutdown
        return []
    return [qos_dict(i.qos_profile) for i in infos]


def matching_qos(offered: list[dict], depth: int):
    """Return a subscriber QoS that receives from every offered profile.

    Reliable and transient local only when all publishers are: latched messages still
    arrive, and no best-effort or volatile publisher is left out.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    reliable = bool(offered) and all(q['reliability'] == 'reliable' for q in offered)
    latched = bool(offered) and all(q['durability'] == 'transient_local' for q in offered)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


# --- writing -----------------------------------------------------------------------------

@dataclass
class TopicInfo:
    name: str
    msgtype: str
    count: int = 0
    qos: list = field(default_factory=list)
    type_hash: str = ''


class BagWriter:
    """Write one rosbag2-compatible MCAP file. Thread-safe; a context manager.

    `add_topic` once per topic, then `write(topic, cdr_bytes, log_time_ns)`. `close()`
    writes the summary; until then a chunk is finished at least every `flush_period` s.
    """

    def __init__(self, path, *, compression: str = 'zstd', chunk_size: int = 1 << 20,
                 flush_period: float = 1.0):
        from mcap.writer import CompressionType, Writer
        self.path = Path(path)
        comp = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}.get(compression)
        if comp is None:
            raise BagError(f'compression={compression!r}; choose one of: zstd, lz4, none')
        self.compression = compression
        try:
            if self.path.parent != Path(''):
                self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, 'wb')
        except OSError as exc:
            raise BagError(f'cannot write {str(self.path)!r}: {exc.strerror}') from None
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=comp)
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._lock = threading.Lock()
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.topics: dict[str, TopicInfo] = {}
        self.flush_period = flush_period
        self._last_flush = time.monotonic()
        self._dirty = False
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.message_count = 0
        self.closed = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def add_topic(self, topic: str, msgtype: str, qos: list[dict] | None = None, *,
                  definition: bytes | None = None, hash_string: str | None = None) -> None:
        """Register a topic of a type; `qos` is the publishers' offered profiles (dicts).

        `definition` (ros2msg text) and `hash_string` (RIHS01) default to the installed type's.
        """
        msgtype = normalize_type(msgtype)
        with self._lock:
            if topic in self._channels:
                return
            if msgtype not in self._schemas:
                data = message_definition(msgtype).encode() if definition is None \
                    else bytes(definition)
                self._schemas[msgtype] = self._writer.register_schema(
                    name=msgtype, encoding=SCHEMA_ENCODING, data=data)
            profiles = list(qos) if qos else [dict(DEFAULT_QOS)]
            info = TopicInfo(topic, msgtype, 0, profiles,
                             type_hash(msgtype) if hash_string is None else hash_string)
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding=MESSAGE_ENCODING,
                schema_id=self._schemas[msgtype],
                metadata={'offered_qos_profiles': qos_yaml(profiles),
                          'topic_type_hash': info.type_hash})
            self.topics[topic] = info

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None,
              sequence: int = 0) -> None:
        """Append one CDR-serialized message; times in ns."""
        with self._lock:
            if self.closed:
                return
            cid = self._channels.get(topic)
            if cid is None:
                raise BagError(f'topic {topic} was not added to {self.path}')
            log_time = int(log_time)
            self._writer.add_message(cid, log_time=log_time, data=bytes(data),
                                     publish_time=int(log_time if publish_time is None
                                                      else publish_time),
                                     sequence=int(sequence) & 0xFFFFFFFF)
            self.topics[topic].count += 1
            self.message_count += 1
            self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
            self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)
            self._dirty = True
            if time.monotonic() - self._last_flush >= self.flush_period:
                self._flush_locked()

    def write_message(self, topic: str, msg, log_time: int, publish_time: int | None = None):
        """Serialize a ROS message (rclpy) and append it."""
        from rclpy.serialization import serialize_message
        self.write(topic, serialize_message(msg), log_time, publish_time)

    def _flush_locked(self):
        if self._dirty:
            self._writer.flush()
            self._dirty = False
        self._last_flush = time.monotonic()

    def flush(self) -> None:
        """Finish the current chunk and hand it to the OS (it survives a kill -9)."""
        with self._lock:
            if not self.closed:
                self._flush_locked()

    def bag_metadata(self) -> dict:
        """Return the rosbag2 bag information (version 9) for ``serialized_metadata``."""
        start = self.start_ns or 0
        duration = (self.end_ns - start) if self.end_ns is not None else 0
        name = self.path.name
        return {
            'version': BAG_VERSION, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.message_count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': t.name, 'type': t.msgtype,
                                    'serialization_format': MESSAGE_ENCODING,
                                    'offered_qos_profiles': t.qos,
                                    'type_description_hash': t.type_hash},
                 'message_count': t.count} for t in self.topics.values()],
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [name],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': self.message_count}],
            'custom_data': {}, 'ros_distro': os.environ.get('ROS_DISTRO', 'kilted'),
        }

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and the footer."""
        import yaml
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._writer.add_metadata('rosbag2', {
                'serialized_metadata': yaml.safe_dump(self.bag_metadata(), sort_keys=False)})
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()


# --- reading -----------------------------------------------------------------------------

@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time: int          # ns
    publish_time: int      # ns
    data: bytes            # CDR


@dataclass
class BagInfo:
    path: Path
    topics: dict           # name -> TopicInfo
    message_count: int
    start_ns: int
    end_ns: int
    size: int
    complete: bool         # False: no summary (writer killed); read by recovery
    profile: str = PROFILE
    metadata: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Seconds between the first and the last message."""
        return max(self.end_ns - self.start_ns, 0) / 1e9


def _open(path) -> Path:
    p = Path(path)
    if not p.exists():
        raise BagError(f'no such bag: {str(p)!r}')
    if not p.is_file():
        raise BagError(f'{str(p)!r} is not an MCAP file')
    with open(p, 'rb') as f:
        head = f.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        raise BagError(f'{str(p)!r} is not an MCAP file (bad magic)')
    return p


def _is_complete(p: Path) -> bool:
    size = p.stat().st_size
    if size < 2 * len(MCAP_MAGIC) + 30:
        return False
    with open(p, 'rb') as f:
        f.seek(-len(MCAP_MAGIC), os.SEEK_END)
        return f.read() == MCAP_MAGIC


def _qos_from_metadata(meta: dict) -> list:
    import yaml
    text = meta.get('offered_qos_profiles', '')
    try:
        q = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return q if isinstance(q, list) else []


def _records(p: Path) -> Iterator:
    """Yield every record up to the first damaged one (a file without summary)."""
    from mcap.stream_reader import StreamReader
    with open(p, 'rb') as f:
        reader = StreamReader(f, validate_crcs=True)
        try:
            yield from reader.records
        except Exception:  # a torn record or chunk at the end: stop there
            return


def bag_info(path) -> BagInfo:
    """Return the topics, counts, time range and size of a bag (complete or recovered)."""
    import yaml
    from mcap.records import Channel, Header, Message, Metadata, Schema
    p = _open(path)
    complete = _is_complete(p)
    topics: dict[str, TopicInfo] = {}
    metadata: dict = {}
    if complete:
        from mcap.reader import make_reader
        try:
            with open(p, 'rb') as f:
                reader = make_reader(f)
                header = reader.get_header()
                summary = reader.get_summary()
                for m in reader.iter_metadata():
                    metadata[m.name] = dict(m.metadata)
        except Exception as exc:
            raise BagError(f'{str(p)!r} is not a readable MCAP file ({_one_line(exc)})') \
                from None
        if header.profile != PROFILE:
            raise BagError(f'{str(p)!r} has MCAP profile {header.profile!r}, not ros2')
        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            for cid, ch in summary.channels.items():
                schema = summary.schemas.get(ch.schema_id)
                topics[ch.topic] = TopicInfo(
                    ch.topic, schema.name if schema else '',
                    int(stats.channel_message_counts.get(cid, 0)),
                    _qos_from_metadata(ch.metadata), ch.metadata.get('topic_type_hash', ''))
            start, end = stats.message_start_time, stats.message_end_time
            return BagInfo(p, topics, stats.message_count, start, end, p.stat().st_size, True,
                           header.profile, _parse_serialized(metadata, yaml))
        complete = False
    schemas, channels = {}, {}
    count, start, end, profile = 0, None, None, ''
    for rec in _records(p):
        if isinstance(rec, Header):
            profile = rec.profile
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
            s = schemas.get(rec.schema_id)
            topics.setdefault(rec.topic, TopicInfo(
                rec.topic, s.name if s else '', 0, _qos_from_metadata(rec.metadata),
                rec.metadata.get('topic_type_hash', '')))
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None:
                continue
            topics[ch.topic].count += 1
            count += 1
            start = rec.log_time if start is None else min(start, rec.log_time)
            end = rec.log_time if end is None else max(end, rec.log_time)
        elif isinstance(rec, Metadata):
            metadata[rec.name] = dict(rec.metadata)
    if profile != PROFILE:
        raise BagError(f'{str(p)!r} is not a ros2 MCAP file (profile {profile!r})')
    return BagInfo(p, topics, count, start or 0, end or 0, p.stat().st_size, complete,
                   profile, _parse_serialized(metadata, yaml))


def recover(path) -> int:
    """Rewrite a bag without summary (its writer was killed) as a complete file.

    Keeps every message of the finished chunks, with its topic, type, definition and QoS, so
    that every MCAP and rosbag2 reader opens it. Returns the number of messages kept; a
    complete bag is left alone (returns -1).
    """
    from mcap.records import Channel, Message, Schema
    p = _open(path)
    if _is_complete(p):
        return -1
    tmp = p.with_name(p.name + '.recovering')
    schemas, channels, kept = {}, {}, 0
    with BagWriter(tmp) as out:
        for rec in _records(p):
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                s = schemas.get(rec.schema_id)
                if s is None:
                    continue
                channels[rec.id] = rec.topic
                out.add_topic(rec.topic, s.name, _qos_from_metadata(rec.metadata),
                              definition=s.data,
                              hash_string=rec.metadata.get('topic_type_hash', ''))
            elif isinstance(rec, Message) and rec.channel_id in channels:
                out.write(channels[rec.channel_id], rec.data, rec.log_time, rec.publish_time,
                          rec.sequence)
                kept += 1
    os.replace(tmp, p)
    return kept


def _parse_serialized(metadata: dict, yaml) -> dict:
    text = metadata.get('rosbag2', {}).get('serialized_metadata')
    if not text:
        return {}
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError:
        return {}
    return d if isinstance(d, dict) else {}


def _one_line(exc) -> str:
    return ' '.join(str(exc).split()) or type(exc).__name__


def iter_messages(path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yield the messages of a bag in log-time order (a damaged file: chunk by chunk)."""
    from mcap.records import Channel, Message, Schema
    p = _open(path)
    wanted = _topic_filter(topics)
    if _is_complete(p):
        from mcap.reader import make_reader
        try:
            with open(p, 'rb') as f:
                reader = make_reader(f)
                if reader.get_header().profile != PROFILE:
                    raise BagError(f'{str(p)!r} is not a ros2 MCAP file')
                if reader.get_summary() is not None:
                    for schema, channel, msg in reader.iter_messages(log_time_order=True):
                        if wanted(channel.topic):
                            yield BagMessage(channel.topic, schema.name if schema else '',
                                             msg.log_time, msg.publish_time, msg.data)
                    return
        except BagError:
            raise
        except Exception as exc:
            raise BagError(f'{str(p)!r} is not a readable MCAP file ({_one_line(exc)})') \
                from None
    schemas, channels, out = {}, {}, []
    for rec in _records(p):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is not None and wanted(ch.topic):
                s = schemas.get(ch.schema_id)
                out.append(BagMessage(ch.topic, s.name if s else '', rec.log_time,
                                      rec.publish_time, rec.data))
    out.sort(key=lambda m: m.log_time)
    yield from out


def _topic_filter(topics):
    if not topics:
        return lambda t: True
    pats = list(topics)
    return lambda t: any(t == q or fnmatch.fnmatchcase(t, q) for q in pats)


def deserialize(msg: BagMessage):
    """Return the rclpy message object of a BagMessage."""
    from rclpy.serialization import deserialize_message
    return deserialize_message(msg.data, message_class(msg.msgtype))


def read_messages(path, topics: Iterable[str] | None = None) -> Iterator[tuple]:
    """Yield (topic, rclpy message, log_time ns) of every message, in log-time order."""
    for m in iter_messages(path, topics):
        yield m.topic, deserialize(m), m.log_time


# --- recording a live graph --------------------------------------------------------------

def is_hidden(topic: str) -> bool:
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
    ns. Call `close()` to finish the file.
    """

    def __init__(self, node, path, topics: Iterable[str] | None = None, *,
                 exclude: Iterable[str] = (), stop_on: str | None = None,
                 discovery_period: float = 0.25, flush_period: float = 1.0,
                 depth: int = 5000, compression: str = 'zstd', on_stop=None,
                 since_start: bool = False):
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
        self._lock = threading.Lock()
        self.discover()
        self._discovery = node.create_timer(discovery_period, self.discover)
        self._flusher = node.create_timer(flush_period, self.writer.flush)

    @property
    def topics(self) -> list[str]:
        return sorted(self._subs)

    def counts(self) -> dict[str, int]:
        return {t: i.count for t, i in self.writer.topics.items()}

    def wait_quiet(self, quiet: float, limit: float) -> None:
        """Block until no message has arrived for `quiet` s, at most `limit` s.

        Another thread spins the node meanwhile, so queued messages of earlier ticks get written.
        """
        t_end = time.monotonic() + limit
        seen, t_last = -1, time.monotonic()
        while time.monotonic() < t_end:
            total = sum(self.counts().values())
            if total != seen:
                seen, t_last = total, time.monotonic()
            elif time.monotonic() - t_last >= quiet:
                return
            time.sleep(0.05)

    def _wanted(self, topic: str) -> bool:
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
            if topic in self._subs or not types or not self._wanted(topic):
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
        if stop and not stale:
            if self.stop_message is None:
                self.stop_message = BagMessage(topic, self.writer.topics[topic].msgtype, now,
                                               pub, bytes(data))
            self.done.set()
            if self.on_stop is not None:
                self.on_stop()

    def close(self) -> None:
        """Stop subscribing and finish the file (idempotent)."""
        self.done.set()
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
