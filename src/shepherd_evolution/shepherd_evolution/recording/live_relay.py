"""The live view's front door: a WebSocket relay that keeps the trial for late subscribers.

foxglove-sdk's server (0.30.3) sends a client only what is logged after it subscribed, and
it stops by dropping what is still queued for a client, with a Close frame without a status
code. So the SDK server listens on a private loopback port for what it does well (the
handshake, `serverInfo`, the channel advertisements with their schemas, new connections), and
`Relay` serves HOST:PORT: each client gets its own connection to the SDK server, whose text
frames pass unchanged, while the relay itself answers `subscribe` and `unsubscribe` and sends
the message data.

Every message goes to the relay (`publish`, from any thread), which keeps each channel's
messages of the current trial (`History`: the newest `limit` bytes; a derived channel, like
the scene of a world state, keeps only a reference to its source and is built when it is
sent). A subscription first gets what its channels kept, merged in the order published,
then the live stream; everything a client gets goes through one queue, in order. `close()`
sends each client what is queued for it, then closes it with 1001 (going away) and a reason.

The handshake accepts the subprotocol `foxglove.sdk.v1` and its old name
`foxglove.websocket.v1` (Foxglove Studio 1.x, Lichtblick): the same protocol.
"""
from __future__ import annotations

import asyncio
import collections
import heapq
import json
import struct
import sys
import threading
import time

SUBPROTOCOL = 'foxglove.sdk.v1'
SUBPROTOCOLS = (SUBPROTOCOL, 'foxglove.websocket.v1')
MESSAGE_DATA = 0x01             # binary opcode: subscription id u32, log time u64, payload
HEADER = struct.Struct('<BIQ')
CLOSE_CODE = 1001               # going away: the server is shutting down
TOO_SLOW_CODE = 1008            # policy: the client does not take its messages
DELIVERY_TIMEOUT = 10.0         # s a client may take nothing at close before it is dropped
ENTRY_BYTES = 64                # bookkeeping of one kept message, counted in its bound
CLIENT_BACKLOG = 512 * 2 ** 20  # bytes of live messages queued for one client at most
YIELD_EVERY = 256               # frames of a history sent between yields to other clients
ERROR, WARNING = 2, 1           # status levels


class History:
    """One channel's kept messages, oldest first: the newest `limit` bytes of them."""

    def __init__(self, limit: int):
        self.limit = limit
        self.entries: collections.deque = collections.deque()  # (seq, log_time, data, make)
        self.bytes = 0
        self.dropped = 0

    @staticmethod
    def size(entry) -> int:
        return ENTRY_BYTES + (len(entry[2]) if entry[3] is None else 0)

    def add(self, entry) -> None:
        self.entries.append(entry)
        self.bytes += self.size(entry)
        while self.bytes > self.limit and len(self.entries) > 1:
            self.bytes -= self.size(self.entries.popleft())
            self.dropped += 1

    def clear(self) -> None:
        self.entries.clear()
        self.bytes = 0
        self.dropped = 0


def payload(entry) -> bytes:
    """Return the message of a kept entry (a derived one is built now)."""
    data, make = entry[2], entry[3]
    return data if make is None else make(data)


class _Link:
    """One client, its connection to the SDK server, and the queue of what it is sent."""

    def __init__(self, client):
        self.client, self.up = client, None
        self.subs: dict[int, int] = {}          # subscription id -> channel id
        self.queue: collections.deque = collections.deque()
        self.queued = 0                         # bytes of live messages in the queue
        self.wake = asyncio.Event()
        self.idle = asyncio.Event()             # the queue is empty and everything sent
        self.ended = asyncio.Event()            # one side closed: nothing more to deliver
        self.too_slow = False
        self.sent = 0                           # frames sent

    def push(self, item, size: int = 0) -> None:
        self.queue.append(item)
        self.queued += size
        self.idle.clear()
        self.wake.set()

    async def delivered(self, stall: float) -> bool:
        """Wait until everything queued was sent or the connection ended.

        False when the client took nothing for `stall` s first.
        """
        waits = [asyncio.create_task(e.wait()) for e in (self.idle, self.ended)]
        try:
            while True:
                sent = self.sent
                done, _ = await asyncio.wait(waits, timeout=stall,
                                             return_when=asyncio.FIRST_COMPLETED)
                if done:
                    return True
                if self.sent == sent:
                    return False
        finally:
            for task in waits:
                task.cancel()


class Relay:
    """Serve HOST:PORT; relay every client to the SDK server on 127.0.0.1:`upstream_port`."""

    def __init__(self, host: str, port: int, upstream_port: int):
        self.upstream = f'ws://127.0.0.1:{upstream_port}'
        self.links: set[_Link] = set()
        self.histories: dict[int, History] = {}
        self.limits: dict[int, int] = {}
        self.known: set[int] = set()             # channel ids advertised by the SDK
        self.subscribers: dict[int, dict[_Link, int]] = {}   # channel -> {link: sub id}
        self.seq = 0
        self.inbox: collections.deque = collections.deque()
        self.scheduled = False
        self.stats = threading.Lock()
        self.watching: dict[int, int] = {}       # channel -> subscriptions, for other threads
        self.changed = 0.0                       # time.monotonic() of the last (un)subscribe
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, name='live-view-relay',
                                       daemon=True)
        self.thread.start()
        try:
            self.server = self._call(self._serve(host, port))
        except BaseException:
            self._stop_loop()
            raise
        self.port = self.server.sockets[0].getsockname()[1]

    # --- from any thread ------------------------------------------------------------

    def configure(self, channel_id: int, limit: int) -> None:
        """Keep the newest `limit` bytes of the channel's current trial."""
        self._send(self._configure, channel_id, limit)

    def publish(self, channel_id: int, log_time: int, data: bytes, derived=(),
                new_trial: bool = False, keep: bool = True) -> None:
        """Send one message; `derived`: (channel id, make(data) -> bytes) built from it.

        `new_trial` first drops what the channel and its derived ones kept; `keep=False`
        sends the message to the subscribers without keeping it.
        """
        self._send(self._publish, channel_id, log_time, data, tuple(derived), new_trial, keep)

    def new_trial(self) -> None:
        """Forget what every channel kept (a new trial starts)."""
        self._send(self._new_trial)

    def watched(self, channel_id: int) -> bool:
        with self.stats:
            return self.watching.get(channel_id, 0) > 0

    def watched_any(self) -> bool:
        with self.stats:
            return any(self.watching.values())

    def clients(self) -> int:
        return len(self.links)

    def kept(self) -> dict[int, tuple[int, int, int]]:
        """Map channel id -> (messages kept, bytes, messages dropped by the bound)."""
        return self._call(self._kept())

    def close(self, reason: str, stall: float = DELIVERY_TIMEOUT) -> int:
        """Stop accepting, send each client what is queued, close it (CLOSE_CODE, `reason`).

        Returns how many clients were closed before they had everything: they took nothing
        for `stall` s.
        """
        return self._call(self._close(reason, stall))

    def shutdown(self) -> None:
        """After the SDK server stopped: wait for the connections to end, free the port."""
        if self.loop.is_closed():
            return
        try:
            self._call(self._shutdown(), 15.0)
        finally:
            self._stop_loop()

    def _send(self, op, *args) -> None:
        self.inbox.append((op, args))
        if not self.scheduled:
            self.scheduled = True
            self.loop.call_soon_threadsafe(self._take)

    def _call(self, coro, timeout: float | None = None):
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    # --- in the relay's loop ------------------------------------------------------------

    def _take(self) -> None:
        self.scheduled = False
        while self.inbox:
            op, args = self.inbox.popleft()
            op(*args)

    def _configure(self, channel_id, limit):
        self.limits[channel_id] = limit
        if channel_id in self.histories:
            self.histories[channel_id].limit = limit

    def _history(self, channel_id) -> History:
        h = self.histories.get(channel_id)
        if h is None:
            h = self.histories[channel_id] = History(self.limits.get(channel_id, 2 ** 62))
        return h

    def _publish(self, channel_id, log_time, data, derived, new_trial, keep):
        if new_trial:
            for cid in (channel_id, *(d for d, _ in derived)):
                self._history(cid).clear()
        self._add(channel_id, log_time, data, None, keep)
        for cid, make in derived:
            self._add(cid, log_time, data, make, keep)

    def _add(self, channel_id, log_time, data, make, keep):
        self.seq += 1
        entry = (self.seq, log_time, data, make)
        if keep:
            self._history(channel_id).add(entry)
        links = self.subscribers.get(channel_id)
        if links:
            message = payload(entry)
            for link, sub in list(links.items()):
                self._push_live(link, sub, channel_id, log_time, message)

    def _push_live(self, link, sub, channel_id, log_time, message):
        if link.too_slow:
            return
        if link.queued + len(message) > CLIENT_BACKLOG:
            link.too_slow = True
            print(f'live view: closing a client that did not take its messages '
                  f'({link.queued // 2 ** 20} MiB queued)', file=sys.stderr, flush=True)
            asyncio.ensure_future(link.client.close(
                TOO_SLOW_CODE, 'the client did not keep up with the live view'))
            return
        link.push(('live', sub, channel_id, log_time, message), len(message))

    def _new_trial(self):
        for h in self.histories.values():
            h.clear()

    async def _kept(self):
        self._take()
        return {cid: (len(h.entries), h.bytes, h.dropped) for cid, h in self.histories.items()}

    async def _serve(self, host, port):
        from websockets.asyncio.server import serve
        return await serve(self._handle, host, port, subprotocols=list(SUBPROTOCOLS),
                           max_size=None, compression=None)

    async def _handle(self, client):
        from websockets.asyncio.client import connect
        from websockets.exceptions import WebSocketException
        link = _Link(client)
        writer = None
        try:
            async with connect(self.upstream, subprotocols=[SUBPROTOCOL], max_size=None,
                               compression=None) as up:
                link.up = up
                self.links.add(link)
                writer = asyncio.create_task(self._writer(link))
                tasks = [asyncio.create_task(self._downstream(link)),
                         asyncio.create_task(self._upstream(link))]
                await asyncio.wait(tasks + [writer], return_when=asyncio.FIRST_COMPLETED)
                for task in tasks:
                    task.cancel()
                await asyncio.gather(*tasks, return_exceptions=True)
        except (OSError, WebSocketException):
            pass                 # the SDK server is gone: the view is closing
        finally:
            link.ended.set()
            if writer is not None:
                writer.cancel()
            self._unsubscribe(link, list(link.subs))
            self.links.discard(link)
            await client.close(CLOSE_CODE, 'the live view is closing')

    async def _writer(self, link):
        """Send the link's queue to its client, in order."""
        from websockets.exceptions import ConnectionClosed
        try:
            while True:
                if not link.queue:
                    link.idle.set()
                    link.wake.clear()
                    await link.wake.wait()
                    continue
                item = link.queue.popleft()
                if item[0] == 'frame':
                    await link.client.send(item[1])
                elif item[0] == 'live':
                    _, sub, cid, log_time, message = item
                    link.queued -= len(message)
                    if link.subs.get(sub) == cid:
                        await link.client.send(HEADER.pack(MESSAGE_DATA, sub, log_time)
                                               + message)
                        link.sent += 1
                else:
                    await self._send_history(link, item[1])
        except ConnectionClosed:
            link.ended.set()

    async def _send_history(self, link, items):
        for k, (entry, sub, cid) in enumerate(items):
            if link.subs.get(sub) == cid:
                await link.client.send(HEADER.pack(MESSAGE_DATA, sub, entry[1])
                                       + payload(entry))
                link.sent += 1
            if k % YIELD_EVERY == YIELD_EVERY - 1:
                await asyncio.sleep(0)

    async def _downstream(self, link):
        """SDK server -> client (through the queue); learn the advertised channels."""
        from websockets.exceptions import ConnectionClosed
        try:
            async for frame in link.up:
                if isinstance(frame, str):
                    self._learn(frame)
                link.push(('frame', frame))          # text, or a binary frame of the SDK's
        except ConnectionClosed:
            pass

    def _learn(self, frame: str) -> None:
        try:
            msg = json.loads(frame)
        except ValueError:
            return
        if msg.get('op') == 'advertise':
            self.known.update(int(c['id']) for c in msg.get('channels', ()))
        elif msg.get('op') == 'unadvertise':
            gone = set(msg.get('channelIds', ()))
            self.known -= gone
            for link in self.links:
                self._unsubscribe(link, [s for s, c in link.subs.items() if c in gone])

    async def _upstream(self, link):
        """Client -> SDK server; the relay answers subscribe and unsubscribe itself."""
        from websockets.exceptions import ConnectionClosed
        try:
            async for frame in link.client:
                msg = None
                if isinstance(frame, str):
                    try:
                        msg = json.loads(frame)
                    except ValueError:
                        msg = None
                op = msg.get('op') if isinstance(msg, dict) else None
                if op == 'subscribe':
                    self._subscribe(link, msg.get('subscriptions'))
                elif op == 'unsubscribe':
                    ids = msg.get('subscriptionIds')
                    self._unsubscribe(link, [i for i in ids if isinstance(i, int)]
                                      if isinstance(ids, list) else [])
                else:
                    await link.up.send(frame)
        except ConnectionClosed:
            pass

    def _status(self, link, level: int, message: str) -> None:
        link.push(('frame', json.dumps({'op': 'status', 'level': level, 'message': message})))

    def _subscribe(self, link, subscriptions) -> None:
        """Subscribe; queue what the new channels kept, merged by when it was published."""
        self._take()                       # what was published before this subscription
        if not isinstance(subscriptions, list):
            self._status(link, ERROR, f'subscribe: expected a list of subscriptions, got '
                                      f'{subscriptions!r:.80}')
            return
        new = []
        for s in subscriptions:
            try:
                sub, cid = int(s['id']), int(s['channelId'])
            except (TypeError, KeyError, ValueError):
                self._status(link, ERROR, f'subscribe: invalid subscription {s!r:.80} '
                                          '(expected {"id": int, "channelId": int})')
                continue
            if cid not in self.known:
                self._status(link, ERROR, f'Unknown channel ID: {cid}')
            elif sub in link.subs:
                self._status(link, ERROR, f'Client subscription id {sub} was already used; '
                                          'ignoring subscription')
            elif cid in link.subs.values():
                self._status(link, WARNING, f'Client is already subscribed to channel: {cid}; '
                                            'ignoring subscription')
            else:
                link.subs[sub] = cid
                self.subscribers.setdefault(cid, {})[link] = sub
                new.append((sub, cid))
        if not new:
            return
        kept = [[(entry, sub, cid) for entry in self._history(cid).entries] for sub, cid in new]
        items = list(heapq.merge(*kept, key=lambda item: item[0][0]))
        if items:
            link.push(('history', items))
        self._note([cid for _, cid in new], 1)

    def _unsubscribe(self, link, ids) -> None:
        gone = []
        for sub in ids:
            cid = link.subs.pop(sub, None)
            if cid is not None:
                self.subscribers.get(cid, {}).pop(link, None)
                gone.append(cid)
        self._note(gone, -1)

    def _note(self, channels, n) -> None:
        if not channels:
            return
        with self.stats:
            for cid in channels:
                self.watching[cid] = max(0, self.watching.get(cid, 0) + n)
            self.changed = time.monotonic()

    async def _close(self, reason, stall):
        self._take()
        self.server.close(close_connections=False)
        links = [link for link in self.links if not link.ended.is_set()]
        delivered = await asyncio.gather(*(link.delivered(stall) for link in links))
        late = sum(1 for link, ok in zip(links, delivered) if not ok and not link.ended.is_set())
        await asyncio.gather(*(link.client.close(CLOSE_CODE, reason) for link in self.links),
                             return_exceptions=True)
        return late

    async def _shutdown(self):
        self.server.close()
        await self.server.wait_closed()

    def _stop_loop(self) -> None:
        if self.loop.is_running():
            self.loop.call_soon_threadsafe(self.loop.stop)
            self.thread.join(5.0)
        if not self.thread.is_alive():
            self.loop.close()
