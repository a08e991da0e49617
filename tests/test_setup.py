"""The workspace that scripts/setup builds: interfaces, executables, CLI, ROS round trips."""

import ast
import importlib.util
import os
from pathlib import Path
import shutil
import subprocess
import sys
import textwrap
import time

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYTHON_PACKAGES = ('shepherd_sim', 'shepherd_controller', 'shepherd_evolution')
ALL_PACKAGES = ('shepherd_msgs',) + PYTHON_PACKAGES
# The workspace checks hold for scripts/setup's workspace (scripts/env.sh sets SHEPHERD_ROOT),
# not for this repository built inside another colcon workspace (`colcon test` there).
setup_workspace = pytest.mark.skipif(
    os.environ.get('SHEPHERD_ROOT') != str(ROOT),
    reason="not scripts/setup's workspace (source scripts/env.sh)")


# --- interfaces ---------------------------------------------------------------

def _fields(cls):
    return cls.get_fields_and_field_types()


def test_line_of_sight_constants_and_fields():
    from shepherd_msgs.msg import LineOfSight
    assert (LineOfSight.NOTHING, LineOfSight.SHEEP, LineOfSight.SHEPHERD, LineOfSight.GOAL,
            LineOfSight.SHEEP_AND_GOAL, LineOfSight.SHEPHERD_AND_GOAL) == (0, 1, 2, 3, 4, 5)
    assert _fields(LineOfSight) == {
        'stamp': 'builtin_interfaces/Time', 'tick': 'uint64', 'reading': 'uint8'}


def test_message_fields():
    from shepherd_msgs.msg import EvolutionProgress, TrialResult, WheelCommand, WorldState
    assert _fields(WheelCommand) == {
        'stamp': 'builtin_interfaces/Time', 'tick': 'uint64', 'left': 'double',
        'right': 'double'}
    assert (WorldState.KIND_SHEPHERD, WorldState.KIND_SHEEP) == (0, 1)
    assert _fields(WorldState) == {
        'stamp': 'builtin_interfaces/Time', 'tick': 'uint64', 'sim_time': 'double',
        'x': 'sequence<double>', 'y': 'sequence<double>', 'theta': 'sequence<double>',
        'kind': 'sequence<uint8>', 'reading': 'sequence<uint8>', 'goal_x': 'double',
        'goal_y': 'double', 'goal_radius': 'double', 'goal_region_radius': 'double'}
    assert _fields(TrialResult) == {
        'stamp': 'builtin_interfaces/Time', 'seed': 'uint64', 'n_shepherds': 'uint32',
        'n_sheep': 'uint32', 'ticks': 'uint64', 'sim_time': 'double', 'fitness': 'double',
        'success_rate': 'double', 'sheep_in_goal': 'uint32', 'missed_deadlines': 'uint64',
        'missing_robots': 'sequence<string>'}
    assert _fields(EvolutionProgress) == {
        'stamp': 'builtin_interfaces/Time', 'run': 'uint32', 'generation': 'uint32',
        'generations': 'uint32', 'best_fitness': 'double', 'mean_fitness': 'double',
        'min_fitness': 'double', 'max_fitness': 'double', 'sigma': 'double',
        'best_genome': 'sequence<double>', 'best_controller': 'sequence<double>',
        'best_success': 'double'}


def test_service_and_action_fields():
    from shepherd_msgs.action import EvaluateTrials, SimulateSteps
    from shepherd_msgs.srv import ResetWorld, StepWorld
    assert _fields(ResetWorld.Request) == {
        'seed': 'uint64', 'n_shepherds': 'uint32', 'n_sheep': 'uint32',
        'sensor_states': 'uint8', 'set_noise': 'boolean', 'noise_p': 'double',
        'noise_on': 'string',
        'set_goal': 'boolean', 'goal_x': 'double', 'goal_y': 'double'}
    reply = {'success': 'boolean', 'message': 'string', 'tick': 'uint64'}
    assert _fields(ResetWorld.Response) == reply
    assert _fields(StepWorld.Request) == {'steps': 'uint64'}
    assert _fields(StepWorld.Response) == reply
    assert _fields(SimulateSteps.Goal) == {'steps': 'uint64'}
    assert _fields(SimulateSteps.Result) == dict(reply, trial='shepherd_msgs/TrialResult')
    assert _fields(SimulateSteps.Feedback) == {
        'tick': 'uint64', 'ticks_total': 'uint64', 'missed_deadlines': 'uint64'}
    assert _fields(EvaluateTrials.Goal) == {
        'scenario_yaml': 'string', 'controller': 'sequence<double>',
        'seeds': 'sequence<uint64>'}
    assert _fields(EvaluateTrials.Result) == {
        'fitness': 'sequence<double>', 'success_rate': 'sequence<double>',
        'message': 'string', 'success': 'boolean'}
    assert _fields(EvaluateTrials.Feedback) == {'done': 'uint32', 'total': 'uint32'}


# --- the built workspace --------------------------------------------------------

@setup_workspace
def test_colcon_installed_all_packages():
    from ament_index_python.packages import get_packages_with_prefixes
    prefixes = get_packages_with_prefixes()
    for package in ALL_PACKAGES:
        assert Path(prefixes[package]) == ROOT / 'install' / package


@setup_workspace
def test_environment():
    assert os.environ['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert os.environ['MPLBACKEND'] == 'Agg'
    assert Path(os.environ['NUMBA_CACHE_DIR']) == ROOT / '.cache' / 'numba'
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


@setup_workspace
def test_pyenki_comes_alone_from_the_systems_dist_packages():
    """scripts/setup makes pyenki importable without putting dist-packages on the path."""
    import sys
    import sysconfig
    if not Path('/usr/include/enki/PhysicalEngine.h').exists() and not os.environ.get('CI'):
        pytest.skip('Enki is not installed (apt-get install python3-enki2 libenki-dev)')
    pth = Path(sysconfig.get_paths()['purelib']) / 'shepherd-enki.pth'
    folder = Path(pth.read_text().strip())
    assert [p.name.split('.')[0] for p in folder.iterdir()] == ['pyenki']
    assert not [p for p in sys.path if 'dist-packages' in p]
    import pyenki
    assert Path(pyenki.__file__).parent == folder
    assert len(pyenki.EPuck().cameraImage) == 60


def _console_scripts(package):
    """(name, module) for each console script declared in the package's setup.py."""
    tree = ast.parse((ROOT / 'src' / package / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    for spec in ast.literal_eval(value):
                        name, target = (s.strip() for s in spec.split('='))
                        yield name, target.split(':')[0]


@setup_workspace
@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_console_scripts_on_path(package):
    scripts = list(_console_scripts(package))
    assert scripts, f'{package}/setup.py declares no console_scripts'
    for name, module in scripts:
        if importlib.util.find_spec(module) is None:
            continue  # declared ahead of its module
        found = shutil.which(name)
        assert found, f'{name} ({package}) is not on PATH'
        assert Path(found).parent == ROOT / 'install' / package / 'lib' / package


# --- shepherd CLI ---------------------------------------------------------------

def _shepherd(*args):
    return subprocess.run(['shepherd', *args], capture_output=True, text=True, timeout=60)


def test_cli_help():
    done = _shepherd('--help')
    assert done.returncode == 0, done.stderr
    assert 'usage: shepherd' in done.stdout


def test_cli_unknown_option_is_one_line_exit_2():
    done = _shepherd('--bogus')
    assert done.returncode == 2
    assert done.stderr.count('\n') == 1
    assert done.stderr.startswith('shepherd: error: ')


def test_cli_each_available_command_has_help():
    from shepherd_evolution import cli
    for name in cli.available_commands():
        done = _shepherd(name, '--help')
        assert done.returncode == 0, f'shepherd {name} --help: {done.stderr}'
        assert f'usage: shepherd {name}' in done.stdout


@pytest.fixture
def fake_commands(tmp_path, monkeypatch):
    """Point the CLI at a throwaway commands package with known behaviour."""
    package = tmp_path / 'fake_shepherd_commands'
    package.mkdir()
    (package / '__init__.py').write_text('')
    (package / 'evaluate.py').write_text(textwrap.dedent("""
        from shepherd_sim.errors import ConfigError


        def add_arguments(parser):
            parser.add_argument('--trials', type=int, default=1)
            parser.add_argument('--fail', choices=['config', 'interrupt'])


        def run(args):
            if args.fail == 'config':
                raise ConfigError('trials must be positive,\\n got -1')
            if args.fail == 'interrupt':
                raise KeyboardInterrupt
            print('trials', args.trials)
            return 0
    """))
    (package / 'report.py').write_text('import no_such_module_anywhere\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    from shepherd_evolution import cli
    monkeypatch.setattr(cli, 'COMMANDS_PACKAGE', 'fake_shepherd_commands')
    return cli


def test_cli_lists_only_present_commands(fake_commands):
    assert fake_commands.available_commands() == ['evaluate', 'report']


def test_cli_command_help(fake_commands, capsys):
    assert fake_commands.main(['evaluate', '--help']) == 0
    assert '--trials' in capsys.readouterr().out


def test_cli_no_command(fake_commands, capsys):
    assert fake_commands.main([]) == 2
    assert capsys.readouterr().err == 'shepherd: error: choose a command: evaluate, report\n'


def test_cli_runs_command(fake_commands, capsys):
    assert fake_commands.main(['evaluate', '--trials', '3']) == 0
    assert capsys.readouterr().out == 'trials 3\n'


def test_cli_bad_command_argument(fake_commands, capsys):
    assert fake_commands.main(['evaluate', '--trials', 'many']) == 2
    err = capsys.readouterr().err
    assert err.startswith('shepherd evaluate: error: ') and err.count('\n') == 1


def test_cli_unknown_command(fake_commands, capsys):
    assert fake_commands.main(['evolve']) == 2
    err = capsys.readouterr().err
    assert err.startswith('shepherd: error: ') and err.count('\n') == 1


def test_cli_shepherd_error_is_one_line(fake_commands, capsys):
    assert fake_commands.main(['evaluate', '--fail', 'config']) == 2
    assert capsys.readouterr().err == 'shepherd evaluate: trials must be positive, got -1\n'


def test_cli_interrupt(fake_commands, capsys):
    assert fake_commands.main(['evaluate', '--fail', 'interrupt']) == 130
    assert capsys.readouterr().err == 'shepherd evaluate: interrupted\n'


def test_cli_broken_command_does_not_break_others(fake_commands, capsys):
    assert fake_commands.main(['report']) == 2
    err = capsys.readouterr().err
    assert err.startswith('shepherd report: cannot load this command: ')
    assert err.count('\n') == 1
    assert fake_commands.main(['evaluate']) == 0


# --- ROS 2 round trips through the generated interfaces --------------------------

@pytest.fixture
def ros_context(ros_env):
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def _spin_until(executor, condition, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def test_publish_subscribe_world_state(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from shepherd_msgs.msg import WorldState

    node = Node('test_world_state_pubsub', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received = []
    node.create_subscription(WorldState, 'world_state', received.append, 10)
    publisher = node.create_publisher(WorldState, 'world_state', 10)
    sent = WorldState(tick=7, sim_time=0.7, x=[0.1, -0.2], y=[0.3, 0.4], theta=[0.0, 3.1],
                      kind=[WorldState.KIND_SHEPHERD, WorldState.KIND_SHEEP], reading=[3],
                      goal_x=1.0, goal_y=2.0, goal_radius=0.05, goal_region_radius=0.5)

    def got():
        if not received:
            publisher.publish(sent)
        return bool(received)

    try:
        assert _spin_until(executor, got)
        assert received[0] == sent
    finally:
        executor.shutdown()
        node.destroy_node()


def test_action_round_trip(ros_context):
    from rclpy.action import ActionClient, ActionServer
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from shepherd_msgs.action import SimulateSteps

    def execute(goal_handle):
        for tick in range(1, goal_handle.request.steps + 1):
            goal_handle.publish_feedback(SimulateSteps.Feedback(
                tick=tick, ticks_total=goal_handle.request.steps))
        goal_handle.succeed()
        result = SimulateSteps.Result(success=True, message='ok',
                                      tick=goal_handle.request.steps)
        result.trial.ticks = goal_handle.request.steps
        return result

    server_node = Node('test_simulate_steps_server', context=ros_context)
    client_node = Node('test_simulate_steps_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(server_node)
    executor.add_node(client_node)
    server = ActionServer(server_node, SimulateSteps, 'simulate_steps', execute)
    client = ActionClient(client_node, SimulateSteps, 'simulate_steps')
    feedback = []
    try:
        assert _spin_until(executor, client.server_is_ready)
        sent = client.send_goal_async(SimulateSteps.Goal(steps=3),
                                      feedback_callback=lambda m: feedback.append(m))
        assert _spin_until(executor, sent.done)
        goal_handle = sent.result()
        assert goal_handle.accepted
        result = goal_handle.get_result_async()
        assert _spin_until(executor, result.done)
        answer = result.result().result
        assert (answer.success, answer.tick, answer.trial.ticks) == (True, 3, 3)
        _spin_until(executor, lambda: len(feedback) >= 3, timeout=5.0)
        assert [m.feedback.tick for m in feedback] == [1, 2, 3]
    finally:
        client.destroy()
        server.destroy()
        executor.shutdown()
        client_node.destroy_node()
        server_node.destroy_node()


# --- scripts/setup guards ---------------------------------------------------------

def test_setup_refuses_other_python(tmp_path):
    fake = tmp_path / 'python3.12'
    fake.write_text(f'#!/bin/sh\necho 3.12 CPython {fake}\n')
    fake.chmod(0o755)
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DISTRO'}
    env['SHEPHERD_PYTHON'] = str(fake)
    done = subprocess.run([str(ROOT / 'scripts' / 'setup')], env=env, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 1
    assert done.stderr == ('shepherd: needs CPython 3.11 for the ROS 2 Kilted wheels (found '
                           '3.12); install python3.11 or source a system ROS 2\n')


@setup_workspace
def test_python_is_the_venv():
    assert Path(sys.prefix) == ROOT / '.venv'


@pytest.mark.parametrize('value', ['x', '0', '-2'])
def test_a_bad_number_of_test_workers_is_one_line(value):
    done = subprocess.run([str(ROOT / 'scripts' / 'test'), 'tests/test_setup.py'],
                          env=dict(os.environ, SHEPHERD_TEST_WORKERS=value), cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == (f'shepherd test: SHEPHERD_TEST_WORKERS={value} must be a whole '
                           'number >= 1\n')
