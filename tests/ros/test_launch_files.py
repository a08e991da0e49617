"""The launch files under the real launch system: `ros2 launch` end to end.

`ros2` is a full ROS 2 install's (on PATH) or the ros2cli-kit's (tests/ros/ros2cli.py); the
tests skip with the reason when there is neither. Trials run from shepherding.launch.py with
autostart and must latch the in-process outcome on trial_result, bit for bit; `ros2 topic
list -t` and `ros2 param get` look at the running graph; every launch stops cleanly on
Ctrl-C (exit status 0, no process of the group left).
"""
from pathlib import Path
import re
import time

import pytest

from shepherd_sim.config import ScenarioConfig
from tests.ros import ros2cli
from tests.ros.conftest import unique_namespace

ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILES = sorted(ROOT.glob('src/*/launch/*.launch.py'))


@pytest.fixture
def ros2_env(ros2, ros_env, tmp_path):
    """ros2 with this test's ROS isolation, and launch logs under tmp_path."""
    env = dict(ros_env.env, PYTHONPATH=ros2.env.get('PYTHONPATH', ''), PATH=ros2.env['PATH'],
               ROS_LOG_DIR=str(tmp_path / 'ros_log'))
    return ros2cli.Ros2(ros2.exe, env, ros2.origin)


def _show_args(text):
    """{name: (description, default)} from the output of `ros2 launch ... --show-args`."""
    blocks = re.findall(r"^    '([^']+)':\n        (.*?)\n        \(default: '(.*)'\)$", text,
                        re.M)
    return {name: (description, default) for name, description, default in blocks}


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_show_args_describes_every_argument(ros2_env, path):
    package = path.parts[-3]
    out = ros2_env.run('launch', package, path.name, '--show-args')
    assert out.returncode == 0, out.stderr
    declared = re.findall(r"^\s*\('(\w+)', ", path.read_text(), re.M)   # the ARGUMENTS table
    declared += re.findall(r"DeclareLaunchArgument\('(\w+)'", path.read_text())
    shown = _show_args(out.stdout)
    assert shown and sorted(shown) == sorted(declared), out.stdout
    for name, (description, _) in shown.items():
        assert description and description != 'no description given', name


def _params_file(tmp_path, **values):
    lines = ['/**/sim_node:', '  ros__parameters:']
    lines += [f'    {k}: {v}' for k, v in values.items()]
    path = tmp_path / 'sim.yaml'
    path.write_text('\n'.join(lines) + '\n')
    return path


def _trial_result(launch, namespace, timeout=180.0):
    """Wait for the latched TrialResult on <namespace>/trial_result (None if none came)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from shepherd_msgs.msg import TrialResult
    from shepherd_sim import conversions as conv
    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    try:
        node = rclpy.create_node('launch_test', namespace=namespace, context=context)
        got = []
        node.create_subscription(TrialResult, 'trial_result', got.append, conv.LATCHED_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while not got and time.monotonic() < deadline and launch.popen.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        return got[0] if got else None
    finally:
        rclpy.try_shutdown(context=context)


def _run_trial(ros2_env, tmp_path, ref, args, shepherds, sheep, seed, duration=10.0):
    """Launch shepherding.launch.py; check its trial against in-process; return the Launch."""
    ns = unique_namespace('launch')
    params = _params_file(tmp_path, duration=duration, discovery_timeout=300.0)
    launch = ros2cli.Launch(ros2_env, 'shepherd_controller', 'shepherding.launch.py',
                            [f'params_file:={params}', f'namespace:={ns}',
                             f'shepherds:={shepherds}', f'sheep:={sheep}', f'seed:={seed}',
                             *args], log=tmp_path / 'launch.log')
    try:
        result = _trial_result(launch, ns)
        assert result is not None, launch.output()[-2000:]
        scenario = ScenarioConfig(n_shepherds=shepherds, n_sheep=sheep, duration=duration)
        _, outcome, _ = ref.trial(scenario, seed)
        assert (result.n_shepherds, result.n_sheep, result.ticks) == (shepherds, sheep,
                                                                    scenario.ticks)
        assert result.fitness == outcome.fitness          # bit for bit
        assert result.sheep_in_goal == outcome.in_goal
        assert (result.missed_deadlines, list(result.missing_robots)) == (0, [])
    except BaseException:
        launch.stop()
        raise
    return launch, ns


def _topics(ros2_env, wanted, timeout=60.0):
    """`ros2 topic list -t` lines, rerun until they hold every line of `wanted` (discovery)."""
    deadline = time.monotonic() + timeout
    while True:
        lines = ros2_env.run('topic', 'list', '-t', '--no-daemon', '--spin-time', '1').stdout
        if set(wanted) <= set(lines.splitlines()) or time.monotonic() > deadline:
            return lines.splitlines()


def _param(ros2_env, node, name, tries=3):
    """`ros2 param get`'s answer; asked again when a busy machine gave none (once in CI)."""
    for _ in range(tries):
        got = ros2_env.run('param', 'get', '--no-daemon', '--timeout', '60', node, name)
        text = got.stdout.strip() or got.stderr.strip()
        if text:
            return text
    return text


def _stop_cleanly(launch):
    code = launch.stop()
    out = launch.output()
    assert code == 0, out[-2000:]
    assert not launch.group_alive()
    assert 'Traceback' not in out and 'process has died' not in out, out[-2000:]


def test_lockstep_trial_equals_in_process_and_the_graph_answers_ros2(ros2_env, tmp_path, ref):
    launch, ns = _run_trial(ros2_env, tmp_path, ref, ['processes:=separate'], shepherds=2,
                            sheep=5, seed=5)
    try:
        wanted = [f'{ns}/shepherd_1/line_of_sight [shepherd_msgs/msg/LineOfSight]',
                  f'{ns}/shepherd_1/wheel_cmd [shepherd_msgs/msg/WheelCommand]',
                  f'{ns}/trial_result [shepherd_msgs/msg/TrialResult]',
                  f'{ns}/world_state [shepherd_msgs/msg/WorldState]']
        topics = _topics(ros2_env, wanted)
        assert set(wanted) <= set(topics), topics
        assert not [t for t in topics if t.startswith(f'{ns}/shepherd_0/camera/')]
        assert _param(ros2_env, f'{ns}/sim_node', 'n_shepherds') == 'Integer value is: 2'
        assert _param(ros2_env, f'{ns}/shepherd_1/controller_node', 'controller') == \
            'String value is: table1'
    finally:
        _stop_cleanly(launch)


def test_camera_trial_equals_in_process_with_the_fitted_classifier(ros2_env, tmp_path, ref):
    from shepherd_controller.image_classifier import sim_sensing_parameters
    from shepherd_sim.camera import CameraConfig
    launch, ns = _run_trial(ros2_env, tmp_path, ref, ['sensing:=camera'], shepherds=2, sheep=4,
                            seed=9)   # processes:=container, the default
    try:
        wanted = [f'{ns}/shepherd_1/camera/image_raw [sensor_msgs/msg/Image]']
        assert set(wanted) <= set(_topics(ros2_env, wanted))
        fitted = sim_sensing_parameters(CameraConfig(), ScenarioConfig(n_shepherds=2))
        got = _param(ros2_env, f'{ns}/shepherd_1/line_of_sight_node', 'sheep_hsv')
        values = [float(v) for v in re.findall(r'-?\d+\.\d*(?:e-?\d+)?', got)]
        assert values == pytest.approx(fitted['sheep_hsv']), got
    finally:
        _stop_cleanly(launch)


@pytest.mark.parametrize('file, package', [('epuck.launch.py', 'epuck_ros2_driver'),
                                           ('webots_epuck.launch.py', 'webots_ros2_epuck')])
def test_a_missing_robot_driver_is_one_line_naming_the_package(ros2_env, file, package):
    if ros2_env.run('pkg', 'prefix', package).returncode == 0:
        pytest.skip(f'{package} is installed here')
    out = ros2_env.run('launch', 'shepherd_controller', file, 'start_robot:=true')
    assert out.returncode != 0
    text = out.stdout + out.stderr
    errors = [ln for ln in text.splitlines() if 'ERROR' in ln]
    assert len(errors) == 1 and package in errors[0] and 'start_robot' in errors[0], text
    assert 'Traceback' not in text and 'process started' not in text


@pytest.mark.parametrize('args, needle', [
    (['sensing:=sonar'], "sensing:='sonar' is not allowed; choose one of: direct, camera"),
    (['params_file:=/no/such/sim.yaml'], "cannot read params file '/no/such/sim.yaml'"),
    (['sensing:=camera', 'NOISY'], 'camera images are noise-free'),
    (['processes:=threads'], "processes='threads' is not allowed")])
def test_bad_launch_arguments_are_one_line(ros2_env, tmp_path, args, needle):
    noisy = _params_file(tmp_path, sensor_noise=0.2)
    args = [f'params_file:={noisy}' if a == 'NOISY' else a for a in args]
    out = ros2_env.run('launch', 'shepherd_controller', 'shepherding.launch.py', *args)
    text = out.stdout + out.stderr
    errors = [ln for ln in text.splitlines() if 'ERROR' in ln]
    assert out.returncode != 0 and len(errors) == 1 and needle in errors[0], text
    assert 'Traceback' not in text and 'process started' not in text
