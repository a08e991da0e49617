"""Cost of the live view per world state: scene, counts and CDR forwarding, watched or not.

    source scripts/env.sh && python benchmarks/bench_live_view.py [--states 1500] [--rounds 3]

Serializes --states WorldState messages of one in-process trial (paper defaults: m = 10,
n = 20) and pushes them through `LiveView.publish`, as `shepherd run --foxglove` does for
every tick: once with a WebSocket client subscribed to /scene, /reading_counts and
/world_state (the client runs in a thread and drains its socket), once with nobody
connected (the view keeps the states for a later subscriber). CPU time of the process (all
threads, the server's and the relay's included) is measured, so the numbers hold on a busy
machine. The two are interleaved for --rounds rounds; the medians and their ratio are
printed, with the share of a core this takes at the lockstep rate given by --ticks-per-s.
The client runs in this process too: its CPU time is counted as well. Then a late
subscriber: the states published with nobody connected, a client subscribing to the three
channels afterwards, and the wall-clock and CPU time until it has all of them (the scenes
built from the kept states then).
"""
from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import threading
import time

SUBPROTOCOL = 'foxglove.sdk.v1'


def states(n: int, seed: int = 1) -> list[bytes]:
    from rclpy.serialization import serialize_message
    from shepherd_controller.presets import load_controller
    from shepherd_sim import conversions
    from shepherd_sim.config import ScenarioConfig
    from shepherd_sim.controller_table import as_table
    from shepherd_sim.world import World
    scn = ScenarioConfig()
    world = World(scn, seed)
    table = as_table(load_controller('table1').values, scn.sensor_states)
    out = []
    while len(out) < n and not world.done:
        readings = world.readings()
        world.step(table[readings])
        stamp = conversions.time_msg(conversions.tick_ns(world.tick, scn.world.control_period))
        out.append(serialize_message(conversions.world_state_msg(world, readings, stamp)))
    return out


def client(url: str, topics: list[str], ready: threading.Event, stop: threading.Event,
           want: int = 0, got: threading.Event | None = None, settle: float = 0.5):
    """Subscribe to `topics`; set `got` once `want` messages came (0: never); until `stop`."""
    import websockets

    async def run():
        async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
            channels, received = {}, 0
            while not stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.1)
                except asyncio.TimeoutError:
                    continue
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg['op'] == 'advertise':
                        channels.update({c['topic']: c['id'] for c in msg['channels']})
                        if all(t in channels for t in topics) and not ready.is_set():
                            await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                                {'id': k, 'channelId': channels[t]} for k, t in
                                enumerate(topics)]}))
                            await asyncio.sleep(settle)
                            ready.set()
                else:
                    received += 1
                    if received == want and got is not None:
                        got.set()
    asyncio.run(run())


def timed(view, data: list[bytes], done) -> float:
    """CPU seconds of this process (every thread, the server's too) per world state.

    `done()` returns once the view (and the client, if any) handled everything.
    """
    t0 = time.process_time()
    for raw in data:
        view.publish('/world_state', 'shepherd_msgs/msg/WorldState', raw)
    done()
    return (time.process_time() - t0) / len(data)


def main(argv=None) -> int:
    from shepherd_evolution.recording.live_view import COUNTS_TOPIC, LiveView, SCENE_TOPIC
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--states', type=int, default=1500)
    p.add_argument('--rounds', type=int, default=3)
    p.add_argument('--ticks-per-s', type=float, default=500.0,
                   help='lockstep rate to compare with (README: about 550 with the container)')
    args = p.parse_args(argv)
    data = states(args.states)
    watched, alone = [], []
    for _ in range(args.rounds):
        with LiveView('127.0.0.1:0') as view:
            view.channel('/world_state', 'shepherd_msgs/msg/WorldState')
            ready, stop, got = threading.Event(), threading.Event(), threading.Event()
            t = threading.Thread(target=client, args=(
                view.url, [SCENE_TOPIC, COUNTS_TOPIC, '/world_state'], ready, stop,
                3 * len(data), got))
            t.start()
            ready.wait(30)
            watched.append(timed(view, data, lambda: got.wait(300)))
            stop.set()
            t.join()
        with LiveView('127.0.0.1:0') as view:
            alone.append(timed(view, data, view.relay.kept))
    w, a = statistics.median(watched), statistics.median(alone)
    print(f'watched: {1e6 * w:8.1f} us CPU per world state ({1 / w:7.0f} states/s)')
    print(f'  alone: {1e6 * a:8.1f} us CPU per world state ({1 / a:7.0f} states/s)')
    print(f'watched / alone = {w / a:.1f}; watched at {args.ticks_per_s:g} ticks/s: '
          f'{100 * w * args.ticks_per_s:.0f} % of one core')
    walls, cpus = [], []
    for _ in range(args.rounds):
        wall, cpu = late(data)
        walls.append(wall)
        cpus.append(cpu)
    print(f'   late: {len(data)} states kept, then a subscriber to the 3 channels: all '
          f'{3 * len(data)} messages in {statistics.median(walls):.2f} s '
          f'({statistics.median(cpus):.2f} s CPU)')
    return 0


def late(data: list[bytes]) -> tuple[float, float]:
    """(wall s, CPU s) from subscribing to having what the view kept of `data`."""
    from shepherd_evolution.recording.live_view import COUNTS_TOPIC, LiveView, SCENE_TOPIC
    with LiveView('127.0.0.1:0') as view:
        for raw in data:
            view.publish('/world_state', 'shepherd_msgs/msg/WorldState', raw)
        view.relay.kept()                            # the relay has taken them all
        ready, stop, got = threading.Event(), threading.Event(), threading.Event()
        t = threading.Thread(target=client, args=(
            view.url, [SCENE_TOPIC, COUNTS_TOPIC, '/world_state'], ready, stop, 3 * len(data),
            got, 0.0))
        t0, c0 = time.monotonic(), time.process_time()
        t.start()
        if not got.wait(300):
            raise SystemExit('the late subscriber did not get everything within 300 s')
        wall, cpu = time.monotonic() - t0, time.process_time() - c0
        stop.set()
        t.join()
    return wall, cpu


if __name__ == '__main__':
    raise SystemExit(main())
