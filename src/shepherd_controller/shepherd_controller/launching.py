"""Building blocks of the launch files (launch and launch_ros: full ROS 2 installs only).

The launch files in `launch/` declare their arguments and call these: `graph_nodes` starts
what `shepherd run` starts (a sim node, and the controller processes of
shepherd_controller.graph with the same parameters), `robot_nodes` the two nodes of one real
or Webots e-puck. Errors a user can cause (a bad argument, a missing params file, a driver
that is not installed) are raised as LaunchError, which `ros2 launch` prints as one line.
"""
from __future__ import annotations

from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from . import graph

PACKAGE = 'shepherd_controller'


class LaunchError(RuntimeError):
    """A launch that cannot go on; `ros2 launch` prints the message on one line."""


def declare(arguments, placeholders: dict | None = None) -> list:
    """Return DeclareLaunchArgument actions of (name, default, description) triples.

    A default found in `placeholders` is replaced by its value there (installed paths).
    """
    placeholders = placeholders or {}
    return [DeclareLaunchArgument(name, default_value=placeholders.get(default, default),
                                  description=text)
            for name, default, text in arguments]


def config_defaults() -> dict:
    """Placeholders SIM_YAML and CONTROLLER_YAML: the installed default params files."""
    return {'SIM_YAML': share('shepherd_sim', 'config', 'sim.yaml'),
            'CONTROLLER_YAML': share(PACKAGE, 'config', 'controller.yaml')}


def values(context, names) -> dict:
    """Return the launch arguments `names` as strings, resolved in `context`."""
    return {name: LaunchConfiguration(name).perform(context) for name in names}


def share(package: str, *parts: str, argument: str | None = None) -> str:
    """Return a path in an installed package's share directory; else LaunchError naming it."""
    import os

    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    try:
        return os.path.join(get_package_share_directory(package), *parts)
    except PackageNotFoundError:
        needed = f'{argument} needs' if argument else 'needs'
        raise LaunchError(f'{needed} the ROS 2 package {package}, which is not installed '
                          'here (install it and source its workspace)') from None


def boolean(name: str, text: str) -> bool:
    if text.lower() in ('true', '1', 'yes'):
        return True
    if text.lower() in ('false', '0', 'no'):
        return False
    raise LaunchError(f'{name}:={text!r} is not allowed; choose true or false')


def integer(name: str, text: str, lo: int) -> int:
    try:
        value = int(text)
    except ValueError:
        value = lo - 1
    if value < lo:
        raise LaunchError(f'{name}:={text!r} must be an integer >= {lo}')
    return value


def choice(name: str, text: str, allowed) -> str:
    if text not in allowed:
        raise LaunchError(f'{name}:={text!r} is not allowed; choose one of: {", ".join(allowed)}')
    return text


def sim_overrides(args: dict) -> dict:
    """Return the sim_node parameters set by launch arguments ('': the params file's)."""
    from shepherd_sim.ros_params import SimNodeConfig
    out = {}
    if args.get('shepherds'):
        out['n_shepherds'] = integer('shepherds', args['shepherds'], 1)
    if args.get('sheep'):
        out['n_sheep'] = integer('sheep', args['sheep'], 0)
    if args.get('seed'):
        out['seed'] = integer('seed', args['seed'], 0)
    if args.get('autostart'):
        out['autostart'] = boolean('autostart', args['autostart'])
    choices = {f: SimNodeConfig.__dataclass_fields__[f].metadata['choices']
               for f in ('mode', 'sensing', 'engine')}
    for name, allowed in choices.items():
        if args.get(name):
            out[name] = choice(name, args[name], allowed)
    return out


def sim_config(params_file: str, namespace: str, overrides: dict):
    """Return the (settings, scenario) the sim node will run: params file, then `overrides`."""
    from shepherd_sim.errors import ShepherdError
    from shepherd_sim.ros_params import from_params_file
    try:
        return from_params_file(params_file, f'{graph.absolute(namespace)}/sim_node', overrides)
    except ShepherdError as exc:
        raise LaunchError(f'params_file: {exc}') from None


def sensing_parameters(settings, scenario) -> dict:
    """Return line_of_sight_node parameters fitted to the sim's cameras, as `shepherd run` does.

    Ranges as lists: launch writes them to a params file, which must be plain YAML.
    """
    from shepherd_controller.line_of_sight_node import sim_params
    return {k: list(v) if isinstance(v, tuple) else v
            for k, v in sim_params(settings.camera, scenario).items()}


def controller_nodes(processes: str, shepherds: int, namespace: str, controller_params: dict,
                     sensing_params: dict | None, files: dict, output: str = 'log') -> list:
    """Return Node actions of the controller processes (shepherd_controller.graph).

    `files` maps a node kind (graph.CONTROLLER, graph.SENSOR) to params files (paths, '' =
    none) that every process hosting that kind loads before its own parameters.
    """
    from shepherd_sim.errors import ShepherdError
    try:
        processes_ = graph.controller_processes(processes, shepherds, namespace,
                                                controller_params, sensing_params)
    except ShepherdError as exc:
        raise LaunchError(str(exc)) from None
    nodes = []
    for p in processes_:
        loaded = [f for kind in p.hosts for f in files.get(kind, ()) if f]
        # No `name` for the container: launch_ros would remap it onto every node it holds.
        nodes.append(Node(package=PACKAGE, executable=p.executable,
                          namespace=p.namespace or None, arguments=list(p.arguments),
                          remappings=list(p.remappings),
                          parameters=loaded + [_ros_parameters(p.parameters)], output=output))
    return nodes


def _ros_parameters(params: dict) -> dict:
    """Return parameter values as launch_ros takes them (lists, not tuples)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in params.items()}


def graph_nodes(args: dict, sensing_files=('',), controller_files=('',)) -> list:
    """Return the sim node and its controllers, as `shepherd run` starts them.

    `args`: params_file, namespace, processes, controller ('' = the params files'), the
    sim overrides of `sim_overrides`; sensing comes from the sim's parameters.
    """
    overrides = sim_overrides(args)
    settings, scenario = sim_config(args['params_file'], args['namespace'], overrides)
    ns = graph.absolute(args['namespace'])
    sim = Node(package='shepherd_sim', executable='sim_node', name='sim_node',
               namespace=ns or None, parameters=[args['params_file'], overrides],
               output='screen')
    camera = settings.sensing == 'camera'
    if camera and scenario.sensor_noise > 0:   # as `shepherd run` refuses it
        raise LaunchError(f'sensor_noise {scenario.sensor_noise:g}: camera images are '
                          'noise-free; sensor noise needs sensing direct')
    # The trial's seed: a computing kind's tracking noise draws from its noise key.
    controllers = dict(controller_parameters(args), seed=settings.seed)
    return [sim] + controller_nodes(
        args['processes'], scenario.n_shepherds, ns, controllers,
        sensing_parameters(settings, scenario) if camera else None,
        {graph.CONTROLLER: list(controller_files), graph.SENSOR: list(sensing_files)})


def controller_parameters(args: dict) -> dict:
    """Return the controller_node parameters set by launch arguments (controller, output)."""
    out = {}
    if args.get('controller'):
        out['controller'] = args['controller']
    if args.get('output'):
        out['output'] = choice('output', args['output'], ('wheels', 'twist', 'both'))
    return out


def robot_nodes(args: dict) -> list:
    """Return line_of_sight_node and controller_node (output twist) of one robot, on its topics.

    `args`: namespace, controller, image_topic, cmd_vel_topic, cmd_vel_stamped, params_file
    (the line_of_sight_node parameters).
    """
    ns = graph.absolute(args['namespace']) or None
    cmd_vel = ('cmd_vel', args['cmd_vel_topic'])
    stamped = {'cmd_vel_stamped': boolean('cmd_vel_stamped', args['cmd_vel_stamped'])}
    return [
        Node(package=PACKAGE, executable=graph.SENSOR, namespace=ns,
             parameters=[args['params_file'], stamped],
             remappings=[('camera/image_raw', args['image_topic']), cmd_vel],
             output='screen'),
        Node(package=PACKAGE, executable=graph.CONTROLLER, namespace=ns,
             parameters=[dict(stamped, controller=args['controller'], output='twist')],
             remappings=[cmd_vel], output='screen'),
    ]
