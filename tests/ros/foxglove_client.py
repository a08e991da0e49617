"""A minimal Foxglove WebSocket protocol client for the live-view tests.

The Foxglove SDK names the protocol `foxglove.sdk.v1` in the WebSocket handshake; Foxglove
Studio 1.x and Lichtblick offer its old name, `foxglove.websocket.v1` (`subprotocol=`).

It connects with the `websockets` package, collects the channel advertisements, subscribes
to the topics asked for once all of them are advertised (in the order given; again when the
server answers that it does not know a channel yet), and keeps every message data frame
until the server closes the connection, and the close code and reason. `eager=True`
subscribes to each topic as soon as it is advertised instead, as the Foxglove app does.
`Capture.order` is the topic of every message in the order received.
"""
from __future__ import annotations

import asyncio
import base64
from dataclasses import dataclass, field
import json
import re
import struct
import time

SUBPROTOCOL = 'foxglove.sdk.v1'
LEGACY_SUBPROTOCOL = 'foxglove.websocket.v1'
MESSAGE_DATA = 0x01        # binary opcode: subscription id u32, log time u64, payload


@dataclass
class Capture:
    server_info: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)            # topic -> advertised channel
    messages: dict = field(default_factory=dict)            # topic -> [(log_time, payload)]
    order: list = field(default_factory=list)               # topic of each message received
    subscribed_at: int | None = None                        # time.time_ns() of subscribing
    other: list = field(default_factory=list)               # status, unadvertise, ...
    close_code: int | None = None
    close_reason: str = ''


async def _watch(url: str, topics: list[str], timeout: float, eager: bool,
                 subprotocol: str) -> Capture:
    import websockets
    cap = Capture()
    subs: dict[int, str] = {}
    by_channel: dict[int, int] = {}                          # channel id -> subscription id
    async with websockets.connect(url, subprotocols=[subprotocol], max_size=None,
                                  open_timeout=timeout) as ws:
        assert ws.subprotocol == subprotocol
        try:
            async with asyncio.timeout(timeout):
                async for frame in ws:
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        if msg['op'] == 'serverInfo':
                            cap.server_info = msg
                        elif msg['op'] != 'advertise':
                            cap.other.append(msg)
                            unknown = re.match(r'Unknown channel ID: (\d+)', msg.get('message', ''))
                            if unknown and int(unknown.group(1)) in by_channel:
                                # The server advertised a new channel before it accepts
                                # subscriptions to it: ask again.
                                await asyncio.sleep(0.05)
                                await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                                    {'id': by_channel[int(unknown.group(1))],
                                     'channelId': int(unknown.group(1))}]}))
                        if msg['op'] == 'advertise':
                            for ch in msg['channels']:
                                cap.channels[ch['topic']] = ch
                            if eager:
                                new = {topics.index(t) + 1: t for t in topics
                                       if t in cap.channels and t not in subs.values()}
                            elif not subs and all(t in cap.channels for t in topics):
                                new = {k + 1: t for k, t in enumerate(topics)}
                            else:
                                new = {}
                            if new:
                                if cap.subscribed_at is None:
                                    cap.subscribed_at = time.time_ns()
                                subs.update(new)
                                by_channel.update({cap.channels[t]['id']: k
                                                   for k, t in new.items()})
                                await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                                    {'id': k, 'channelId': cap.channels[t]['id']}
                                    for k, t in new.items()]}))
                    elif frame[0] == MESSAGE_DATA:
                        sub, log_time = struct.unpack_from('<IQ', frame, 1)
                        cap.messages.setdefault(subs[sub], []).append((log_time, frame[13:]))
                        cap.order.append(subs[sub])
        except websockets.ConnectionClosed:
            pass
    cap.close_code, cap.close_reason = ws.close_code, ws.close_reason or ''
    return cap


def watch(url: str, topics: list[str], timeout: float = 120.0, eager: bool = False,
          subprotocol: str = SUBPROTOCOL) -> Capture:
    """Subscribe to `topics` and collect their messages until the server goes away."""
    return asyncio.run(_watch(url, topics, timeout, eager, subprotocol))


def protobuf_class(channel: dict):
    """The protobuf message class of an advertised protobuf channel (from its schema)."""
    assert channel['encoding'] == 'protobuf'
    return message_class(base64.b64decode(channel['schema']), channel['schemaName'])


def message_class(descriptor_set: bytes, name: str):
    """The protobuf message class `name` of a serialized FileDescriptorSet."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    files = descriptor_pb2.FileDescriptorSet.FromString(descriptor_set)
    pool = descriptor_pool.DescriptorPool()
    pending, added = list(files.file), set()
    while pending:                       # dependencies first
        ready = [f for f in pending if all(d in added for d in f.dependency)]
        assert ready, 'the schema has unresolvable imports'
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            pending.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
