"""`shepherd run`: one trial through the node graph from the command line; clean shutdown."""
import os
from pathlib import Path
import re
import signal
import subprocess
import time

import pytest

from shepherd_sim.config import ScenarioConfig


def _processes_with(marker):
    """List the live processes whose command line contains `marker` (pids)."""
    out = []
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / 'cmdline').read_bytes()
            except OSError:
                continue
            if marker.encode() in cmd and int(d.name) != os.getpid():
                out.append(int(d.name))
    return out


def png_size(path) -> tuple[int, int]:
    """Return (width, height) in pixels from a PNG's header."""
    data = Path(path).read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return int.from_bytes(data[16:20], 'big'), int.from_bytes(data[20:24], 'big')


def test_snapshot_keeps_its_frames_beside_an_animation():
    from shepherd_evolution.commands.run import snapshot_states
    from shepherd_evolution.recording.snapshot import frame_ticks
    states = {t: f'state {t}' for t in range(0, 601)}       # what --animate keeps
    chosen = snapshot_states(states, 600, 6)
    assert sorted(chosen) == frame_ticks(600, 6) and len(chosen) == 6
    assert snapshot_states({0: 'a', 600: 'b'}, 600, 3) == {0: 'a', 600: 'b'}


def test_run_prints_the_outcome_and_draws_snapshots(ros_env, ref, tmp_path):
    ns = f'run_{os.getpid()}'
    png = tmp_path / 'snap.png'
    done = subprocess.run(
        ['shepherd', 'run', '--shepherds', '3', '--sheep', '5', '--duration', '10',
         '--seed', '4', '--snapshot', str(png), '--frames', '3', '--namespace', ns,
         '--animate', str(tmp_path / 'trial.gif'), '--frame-step', '1'],
        env=ros_env.env, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    _, outcome, _ = ref.trial(ScenarioConfig(n_shepherds=3, n_sheep=5, duration=10.0), 4)
    assert f'fitness F = {outcome.fitness:.6g} ' in done.stdout
    assert f'success rate {100 * outcome.success:.1f} %' in done.stdout
    assert re.search(r'100 ticks in [\d.]+ s: [\d.]+ ticks/s', done.stdout)
    assert 'missed deadlines 0' in done.stdout
    from shepherd_evolution.recording import snapshot
    panel = snapshot.draw_snapshots.__defaults__      # (title, robot_radius, size, dpi)
    width, _ = png_size(png)
    assert width == round(3 * panel[2] * panel[3])    # 3 panels, not one per animated state
    assert 'animation: ' in done.stdout and (tmp_path / 'trial.gif').stat().st_size > 0
    assert not _processes_with(ns)


def test_run_user_errors_are_one_line(ros_env):
    for args, needle in ((['--controller', 'nope'], 'neither a preset'),
                         (['--sensor', '6'], 'does not fit a 4-state controller'),
                         (['--timeout', '0'], '--timeout 0.0 must be > 0'),
                         (['--lost-after', '-1'], '--lost-after -1.0 must be > 0')):
        done = subprocess.run(['shepherd', 'run', *args], env=ros_env.env,
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2
        assert done.stderr.startswith('shepherd run: ') and needle in done.stderr
        assert done.stderr.count('\n') == 1, done.stderr


@pytest.mark.parametrize('argv, needle', [
    (['run', '--foxglove-wait', '5'], 'run: --foxglove-wait 5 needs --foxglove'),
    (['run', '--frames', '3'], 'run: --frames 3 needs --snapshot'),
    (['run', '--fps', '10'], 'run: --fps 10 needs --animate'),
    (['run', '--trail', '0'], 'run: --trail 0 needs --animate'),
    (['run', '--verbose', '--log-dir', 'logs'], 'run: --log-dir logs does nothing with --verbose'),
    (['replay', 'none.mcap', '--foxglove-wait', '5'], 'replay: --foxglove-wait 5 needs --foxglove'),
    (['replay', 'none.mcap', '--foxglove', '--domain-id', '3'],
     'replay: --domain-id 3 does nothing with --foxglove'),
    (['replay', 'none.mcap', '--foxglove', '--foxglove-wait', '5', '--delay', '1'],
     'replay: --delay 1 and --foxglove-wait 5'),
])
def test_options_that_would_do_nothing_are_one_line_errors(argv, needle, capsys, tmp_path,
                                                            monkeypatch):
    from shepherd_evolution import cli
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f'shepherd {needle}') and err.count('\n') == 1, err
    assert not list(tmp_path.iterdir())            # nothing started, nothing written


def test_run_help_gives_the_sim_nodes_defaults(capsys):
    from shepherd_evolution import cli
    from shepherd_sim.ros_params import SimNodeConfig
    assert cli.main(['run', '--help']) == 0
    text = ' '.join(capsys.readouterr().out.split())
    defaults = SimNodeConfig()
    assert defaults.lost_after == 15.0
    assert "only then is a deadline missed (default: the sim node's, 15)" in text
    assert f"(default: the sim node's, {defaults.timeout:g})" in text


@pytest.mark.parametrize('sig, code', [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_stops_every_child(ros_env, sig, code):
    ns = f'intr_{os.getpid()}_{sig}'
    proc = subprocess.Popen(
        ['shepherd', 'run', '--shepherds', '2', '--sheep', '3', '--processes', 'separate',
         '--namespace', ns], env=ros_env.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        deadline = time.monotonic() + 90
        while len(_processes_with(ns)) < 3:  # the sim and two controllers
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        time.sleep(2.0)  # well into the trial (it takes minutes)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    if sig == signal.SIGINT:
        assert err.rstrip().endswith('shepherd run: interrupted')
    assert 'Traceback' not in err
    assert not _processes_with(ns)


def test_record_writes_a_bag_of_the_trial(ros_env, tmp_path):
    from shepherd_evolution.recording.reader import iter_messages
    path = tmp_path / 'trial.mcap'
    ns = f'rec_{os.getpid()}'
    done = subprocess.run(
        ['shepherd', 'run', '--shepherds', '2', '--sheep', '3', '--duration', '3',
         '--record', str(path), '--namespace', ns], env=ros_env.env, capture_output=True,
        text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    topics = {}
    for m in iter_messages(path):
        topics[m.topic] = topics.get(m.topic, 0) + 1
    assert topics.get(f'/{ns}/world_state', 0) >= 30
    assert topics.get(f'/{ns}/trial_result') == 1
    assert not _processes_with(ns)


def _recorded(path, topic):
    from shepherd_evolution.recording.bag_format import BagError
    from shepherd_evolution.recording.reader import bag_info
    try:
        return bag_info(path).topics[topic].count
    except (BagError, KeyError):
        return 0


@pytest.mark.parametrize('victim, program', [('sim_node', 'sim_node'),
                                             ('recorder', 'shepherd\0record')])
def test_a_killed_node_ends_the_run_and_leaves_a_readable_bag(ros_env, tmp_path, victim,
                                                              program):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    ns = f'crash_{os.getpid()}_{len(victim)}'
    path = tmp_path / 'crash.mcap'
    proc = subprocess.Popen(
        ['shepherd', 'run', '--shepherds', '2', '--sheep', '3', '--duration', '600',
         '--record', str(path), '--namespace', ns], env=ros_env.env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while _recorded(path, f'/{ns}/world_state') < 20:  # the trial is under way
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        pids = [p for p in _processes_with(ns if victim == 'sim_node' else str(path))
                if program.encode() in Path(f'/proc/{p}/cmdline').read_bytes()]
        assert len(pids) == 1, pids
        os.kill(pids[0], signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:  # let shepherd run stop its nodes, then make sure
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
    assert proc.returncode == 2, err
    lines = [ln for ln in err.replace('\r', '\n').splitlines() if ln.strip()]
    assert lines[-1].startswith(f'shepherd run: {victim} exited with code -9'), err
    assert 'Traceback' not in err
    assert not _processes_with(ns) and not _processes_with(str(path))
    with open(path, 'rb') as f:
        topics = [channel.topic for _, channel, _ in make_reader(f).iter_messages()]
    with AnyReader([path]) as reader:
        assert sum(1 for _ in reader.messages()) == len(topics)
    assert topics.count(f'/{ns}/world_state') > 10


def test_a_recorder_that_ends_by_itself_is_no_failure_but_a_crash_is(tmp_path):
    """`shepherd record --stop-on trial_result` may exit before the run has the trial's end
    (seen in CI: 'recorder exited with code 0' failed a complete recording)."""
    from shepherd_evolution import bringup
    from shepherd_sim.errors import ShepherdError
    with bringup.Bringup(log_dir=tmp_path) as graph:
        for name, code in (('done', 0), ('incomplete', 1), ('crashed', 2)):
            graph.start(name, ['sh', '-c', f'exit {code}'], ends=(0, 1)).popen.wait()
        with pytest.raises(ShepherdError, match='^crashed exited with code 2'):
            graph.check()
        graph.check(['done', 'incomplete'])
        graph.restart('done').popen.wait()
        graph.check(['done'])
