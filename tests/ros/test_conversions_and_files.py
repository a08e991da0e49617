"""Conversions, parameter tables, config files, launch files and snapshots (no processes)."""
import math
from pathlib import Path
import re

import numpy as np
import pytest
from shepherd_controller import conversions as cconv
from shepherd_msgs.msg import LineOfSight
from shepherd_msgs.srv import ResetWorld
from shepherd_sim import conversions as conv
from shepherd_sim import paper, ros_params
from shepherd_sim.camera import CameraConfig
from shepherd_sim.config import fields_of, ScenarioConfig, WorldConfig
from shepherd_sim.errors import ConfigError
from shepherd_sim.world import World
import yaml

ROOT = Path(__file__).resolve().parents[2]


def test_check_command():
    assert conv.check_command(0.5, -1.0) == (0.5, -1.0, '')
    left, right, problem = conv.check_command(1.5, -3.0)
    assert (left, right) == (1.0, -1.0) and 'clipped' in problem
    for bad in (math.nan, math.inf, -math.inf):
        left, right, problem = conv.check_command(bad, 0.0)
        assert math.isnan(left) and 'dropped' in problem


def test_reset_changes_keep_values():
    assert ResetWorld.Request.INTERFACE_VERSION == 2
    assert conv.reset_changes(ResetWorld.Request(seed=3)) == {}   # every default keeps
    req = ResetWorld.Request(n_shepherds=4, n_sheep=7, sensor_states=6, set_noise=True,
                             noise_p=0.2, noise_on='goal', set_goal=True, goal_x=1.0, goal_y=-2.0)
    assert conv.reset_changes(req) == {
        'n_shepherds': 4, 'n_sheep': 7, 'sensor_states': 6, 'sensor_noise': 0.2,
        'sensor_noise_on': 'goal', 'goal_x': 1.0, 'goal_y': -2.0}
    assert conv.reset_changes(ResetWorld.Request(set_noise=True)) == {'sensor_noise': 0.0}
    for fields, needle in (({'noise_p': 0.3}, 'noise_p=0.3 needs set_noise: true'),
                           ({'noise_p': math.nan}, 'noise_p=nan needs set_noise: true'),
                           ({'goal_x': 2.0}, 'goal (2.0, 0.0) needs set_goal: true')):
        with pytest.raises(ConfigError, match=re.escape(needle)):
            conv.reset_changes(ResetWorld.Request(**fields))


def test_world_state_round_trip_is_exact():
    world = World(ScenarioConfig(n_shepherds=3, n_sheep=4, duration=1.0), 5)
    world.step(np.full((3, 2), 0.3))
    msg = conv.world_state_msg(world, world.readings(), conv.time_msg(100_000_000))
    pos, theta, goal = conv.world_state_arrays(msg)
    np.testing.assert_array_equal(pos, world.pos)
    np.testing.assert_array_equal(theta, world.theta)
    assert goal == tuple(world.goal) and list(msg.kind) == [0, 0, 0, 1, 1, 1, 1]
    assert (msg.tick, msg.stamp.sec, msg.stamp.nanosec) == (1, 0, 100_000_000)
    markers = conv.markers_msg(world, 'world', msg.stamp)
    assert {m.ns for m in markers.markers} == {'shepherds', 'sheep', 'headings', 'goal',
                                               'goal_region'}
    poses = conv.pose_array_msg(world.pos[:3], world.theta[:3], 'world', msg.stamp)
    q = poses.poses[0].orientation
    yaw = 2 * math.atan2(q.z, q.w)
    assert (math.cos(yaw), math.sin(yaw)) == pytest.approx(
        (math.cos(world.theta[0]), math.sin(world.theta[0])))


def test_tick_stamps_do_not_drift():
    assert conv.tick_ns(15000, 0.1) == 1500 * 10 ** 9


def test_sim_parameters_cover_every_config_field():
    names = ros_params.names()
    assert len(names) == len(set(names))
    for f in fields_of(ScenarioConfig):
        assert f.name in names
    for f in fields_of(WorldConfig):
        assert f'world.{f.name}' in names
    for f in fields_of(CameraConfig):
        assert f'camera.{f.name}' in names
    settings, scn = ros_params.build(ros_params.values_of())
    assert scn == ScenarioConfig() and settings == ros_params.SimNodeConfig()
    with pytest.raises(ConfigError, match='unknown parameter bogus'):
        ros_params.build({'bogus': 1})
    with pytest.raises(ConfigError, match='world.sheep_k1=.x. must be a number'):
        ros_params.build({'world.sheep_k1': 'x'})
    with pytest.raises(ConfigError, match="camera.encoding='mono8' is not allowed"):
        ros_params.build({'camera.encoding': 'mono8'})
    settings, _ = ros_params.build({'sensing': 'camera', 'camera.width': 31})
    assert (settings.sensing, settings.camera.width) == ('camera', 31)


@pytest.mark.parametrize('name', ['line_of_sight', 'epuck', 'webots_epuck'])
def test_line_of_sight_yaml_files_are_valid_classifiers(name):
    from shepherd_controller import line_of_sight_node as los
    from shepherd_controller.image_classifier import ClassifierConfig
    data = yaml.safe_load((ROOT / f'src/shepherd_controller/config/{name}.yaml').read_text())
    params = data['/**']['ros__parameters']
    assert sorted(params) == sorted(los.NAMES)
    for value in params.values():   # ROS arrays are typed: no ints among floats
        if isinstance(value, list):
            assert len({type(v) for v in value}) <= 1, value
    los._settings(params)           # a ConfigError would fail the test
    los.image_qos(params['image_reliability'])
    if name == 'line_of_sight':     # the node's defaults, written out
        assert params == dict(ClassifierConfig().to_dict(), control_period=0.1, watchdog=0.5,
                              image_reliability='reliable', cmd_vel_stamped=False)


def test_sim_yaml_holds_the_defaults():
    data = yaml.safe_load((ROOT / 'src/shepherd_sim/config/sim.yaml').read_text())
    params = data['/**/sim_node']['ros__parameters']
    world = params.pop('world')
    camera = params.pop('camera')
    flat = dict(params, **{f'world.{k}': v for k, v in world.items()},
                **{f'camera.{k}': v for k, v in camera.items()})
    assert ros_params.build(flat) == (ros_params.SimNodeConfig(), ScenarioConfig())
    assert sorted(flat) == sorted(ros_params.names())


def test_controller_yaml_and_parameters():
    data = yaml.safe_load((ROOT / 'src/shepherd_controller/config/controller.yaml').read_text())
    params = data['/**']['ros__parameters']
    assert cconv.controller_from_parameters(params['controller'], None).values == paper.TABLE1
    assert cconv.check_output(params['output']) == 'wheels'
    assert cconv.controller_from_parameters('x', [1, 0, 0, 0, 0, 0, 0, 1]).values[0] == 1.0
    with pytest.raises(ConfigError, match='must be numbers'):
        cconv.controller_from_parameters('table1', [True] * 8)


def test_twist_and_wheel_command():
    twist = cconv.twist_msg(1.0, 1.0)
    assert (twist.linear.x, twist.angular.z) == (paper.V_MAX_SHEPHERD, 0.0)
    twist = cconv.twist_msg(-1.0, 1.0)
    assert twist.linear.x == 0.0
    assert twist.angular.z == pytest.approx(2 * paper.V_MAX_SHEPHERD / paper.AXLE)
    reading = LineOfSight(tick=12, reading=2)
    reading.stamp.sec = 1
    cmd = cconv.wheel_command_msg(reading, 0.5, -0.5)
    assert (cmd.tick, cmd.stamp.sec, cmd.left, cmd.right) == (12, 1, 0.5, -0.5)


def test_ros_values_keep_their_types():
    from shepherd_evolution.bringup import ros_args, ros_value
    assert [ros_value(v) for v in (True, 3, 20.0, math.inf, 'a b', [0.5, 1.0])] == \
        ['true', '3', '20.0', '.inf', '"a b"', '[0.5, 1.0]']
    assert ros_args('ns', {'seed': 2}) == ['--ros-args', '-r', '__ns:=/ns', '-p', 'seed:=2']
    assert ros_args() == []


@pytest.mark.parametrize('path', sorted(ROOT.glob('src/*/launch/*.launch.py')),
                         ids=lambda p: p.name)
def test_launch_files_compile_and_guard_their_imports(path):
    import importlib.util
    compile(path.read_text(), str(path), 'exec')
    spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if module.LaunchDescription is None:  # launch_ros is not installed here
        with pytest.raises(RuntimeError, match='shepherd run|full ROS 2'):
            module.generate_launch_description()
    else:
        assert module.generate_launch_description() is not None


def test_snapshots_png(tmp_path):
    from shepherd_evolution.recording.snapshot import draw_snapshots, frame_ticks
    assert frame_ticks(15000, 6) == [0, 3000, 6000, 9000, 12000, 15000]
    assert frame_ticks(3, 6) == [0, 1, 2, 3]
    world = World(ScenarioConfig(n_shepherds=3, n_sheep=5, duration=1.0), 1)
    frames = [(0.0, world.pos.copy(), world.theta.copy(), world.goal)]
    world.step(np.full((3, 2), 1.0))
    frames.append((0.1, world.pos, world.theta, world.goal))
    out = draw_snapshots(frames, 3, paper.R_GOAL, paper.R_GOAL_REGION, tmp_path / 'a.png',
                         title='two frames')
    assert out.read_bytes()[:4] == b'\x89PNG'
    with pytest.raises(ValueError):
        draw_snapshots([], 3, paper.R_GOAL, paper.R_GOAL_REGION, tmp_path / 'b.png')


def test_params_file_values_match_node_names_as_rcl_does(tmp_path):
    from shepherd_sim import ros_params
    from shepherd_sim.errors import ConfigError
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    seed: 1\n    n_sheep: 7\n'
                    '/**/sim_node:\n  ros__parameters:\n    seed: 2\n    camera:\n      width: 9\n'
                    '/other/sim_node:\n  ros__parameters:\n    seed: 3\n'
                    '/a/*:\n  ros__parameters:\n    n_shepherds: 4\n')
    assert ros_params.params_file_values(path, '/sim_node') == {
        'seed': 2, 'n_sheep': 7, 'camera.width': 9}
    assert ros_params.params_file_values(path, '/other/sim_node')['seed'] == 3
    assert ros_params.params_file_values(path, '/a/sim_node')['n_shepherds'] == 4
    assert 'n_shepherds' not in ros_params.params_file_values(path, '/a/b/sim_node')
    settings, scenario = ros_params.from_params_file(path, '/x/sim_node', {'sensing': 'camera'})
    assert (settings.seed, settings.camera.width, settings.sensing, scenario.n_sheep) == \
        (2, 9, 'camera', 7)
    for text, message in (('[1, 2]', 'not a ROS 2 params file'), ('a: [', 'invalid YAML')):
        path.write_text(text)
        with pytest.raises(ConfigError, match=message):
            ros_params.params_file_values(path)
    with pytest.raises(ConfigError, match='cannot read params file'):
        ros_params.params_file_values(tmp_path / 'missing.yaml')
