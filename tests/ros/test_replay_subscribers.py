"""`shepherd replay --wait-for-subscribers` to the real `ros2 topic echo`, default QoS.

The bag is a real `shepherd run --record` of a 300-tick trial: 302 world states (the sim's
start-up state, then ticks 0..300), recorded as they arrived. `ros2 topic echo` is started
once the replay's publisher is there and `ros2 topic info` shows it, with its default QoS:
`sensor_data`, depth 5, made reliable and transient local as it sees the publisher (best
effort if discovery had not shown it yet: a lost sample is then never resent). It loses what comes in a burst of more than 5 while it prints, and whatever
the replay has not delivered when it exits.
It must print all 302. (Before the replay kept the recorded gaps after falling behind, it
sent the messages that were late from reading the next chunk of the bag in one burst: 135 to
295 of 302 arrived.) The replay runs at a quarter of the recorded speed (`--rate 0.25`): the
lockstep trial was recorded about 10 ms a tick, and an echo that a busy machine (a parallel
test) stops for 50 ms then misses a message however well the replay paces; at 40 ms a tick a
stop of 200 ms is needed (at full speed tick 112 of 302 was lost once beside test_run_cli).
"""
import re
import signal
import subprocess
import threading
import time

import pytest

from tests.ros import ros2cli

TICKS = 300


def _collect(stream, lines: list) -> threading.Thread:
    """Append every line of `stream` to `lines`, in a thread."""
    thread = threading.Thread(target=lambda: lines.extend(stream), daemon=True)
    thread.start()
    return thread


def _settled(lines: list, want: int, quiet: float = 5.0) -> None:
    """Wait until `lines` holds `want` ticks, or `quiet` s passed without a new line."""
    seen, since = -1, time.monotonic()
    while len(_echo_ticks(lines)) < want:
        if len(lines) != seen:
            seen, since = len(lines), time.monotonic()
        elif time.monotonic() - since >= quiet:
            return
        time.sleep(0.1)


def _echo_ticks(lines) -> list[int]:
    return [int(line) for line in lines if re.fullmatch(r'\d+', line.strip())]


def test_a_default_qos_echo_gets_every_message(ros2, ros_env, tmp_path):
    bag = tmp_path / 'trial.mcap'
    done = subprocess.run(['shepherd', 'run', '--shepherds', '3', '--sheep', '5', '--duration',
                           str(TICKS / 10), '--record', str(bag)], env=ros_env.env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    from shepherd_evolution.recording.reader import bag_info
    count = bag_info(bag).topics['/world_state'].count
    assert count == TICKS + 2

    env = dict(ros_env.env, PYTHONPATH=ros2.env.get('PYTHONPATH', ''), PATH=ros2.env['PATH'],
               PYTHONUNBUFFERED='1')
    replay = subprocess.Popen(['shepherd', 'replay', str(bag), '--topics', '/world_state',
                               '--wait-for-subscribers', '--rate', '0.25'], env=ros_env.env,
                              stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    echo, lines = None, []
    try:
        first = replay.stderr.readline()          # printed once the publisher exists
        assert first.startswith(f'shepherd replay: {count} messages on 1 topics'), first
        # as a user who sees the topic first: the daemon knows the publisher, so the echo's
        # default QoS follows it (reliable); before discovery it would be best effort
        cli = ros2cli.Ros2(ros2.exe, env, ros2.origin)
        deadline = time.monotonic() + 60
        while 'RELIABLE' not in cli.run('topic', 'info', '-v', '/world_state').stdout:
            assert time.monotonic() < deadline, 'the daemon never showed the publisher'
            time.sleep(0.5)
        echo = subprocess.Popen([ros2.exe, 'topic', 'echo', '/world_state',
                                 'shepherd_msgs/msg/WorldState', '--field', 'tick'],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, stdin=subprocess.DEVNULL)
        reader = _collect(echo.stdout, lines)
        err = replay.communicate(timeout=120)[1]
        assert replay.returncode == 0, err
        assert f'published {count} messages' in err and 'acknowledged' not in err, err
        _settled(lines, count)              # the replay is gone: what it delivered, prints
        echo.send_signal(signal.SIGINT)
        echo_err = echo.communicate(timeout=30)[1]
        reader.join(10)
    finally:
        for proc in (replay, echo):
            if proc is not None and proc.poll() is None:
                proc.kill()
        ros2cli.Ros2(ros2.exe, env, ros2.origin).run('daemon', 'stop')   # echo started it
    ticks = _echo_ticks(lines)
    assert len(ticks) == count, (len(ticks), sorted(set(range(TICKS + 1)) - set(ticks)),
                                 echo_err[-500:])
    assert ticks[0] == 0 and ticks[1:] == list(range(TICKS + 1))
