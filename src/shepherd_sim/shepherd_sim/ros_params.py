"""ROS parameters of the sim node, declared by looping over the config dataclasses.

One parameter per field of `ScenarioConfig` (e.g. `n_sheep`), of its `WorldConfig`
(`world.dt`, ...), of `SimNodeConfig` below (the node's own settings) and of its
`CameraConfig` (`camera.width`, ...: the simulated cameras of `sensing: camera`). Units, help and
allowed values come from the field metadata, so `ros2 param describe` shows them. The
parameters are dynamically typed: `duration:=20` (an integer) is accepted for a float field,
and every value is checked by the config classes themselves (`shepherd_sim.config`); a bad
value is a `ConfigError` naming the parameter.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .camera import CameraConfig
from .config import (coerce_fields, fields_of, param, ScenarioConfig, show, validate_fields,
                     WorldConfig)
from .engines import ENGINES
from .errors import ConfigError

WORLD_PREFIX = 'world.'
CAMERA_PREFIX = 'camera.'
# realtime mode: the wall-clock time between steps, control_period / real_time_factor
WALL_PERIOD = (1e-4, 1e4)   # s, (shortest, longest)
# Shepherds of one sim node: each is a topic pair the node creates at reset (500 pairs took
# 1.2 s on a 2-core AMD EPYC, 2026-12-19) and a controller node on the graph.
MAX_SHEPHERDS = 256


@dataclass(frozen=True)
class SimNodeConfig:
    """Settings of the sim node itself (not of the simulated scenario)."""

    engine: str = param('fast', '', 'physics engine of the world (read at reset)',
                        choices=ENGINES)
    mode: str = param('lockstep', '', 'lockstep: tick k advances when all m commands for tick k '
                      'arrived (or the missing robots are lost); realtime: a wall timer steps '
                      'with the latest commands (read at reset)', choices=('lockstep', 'realtime'))
    seed: int = param(0, '', 'seed of the trial built at start-up (reset_world sets it)',
                      lo=0, hi=2 ** 63 - 1)
    timeout: float = param(0.5, 's', 'lockstep: after this wall-clock time without all commands '
                           'of a tick the sim warns and keeps waiting; a lost shepherd is waited '
                           'for this long only', lo=0, lo_open=True)
    lost_after: float = param(15.0, 's', 'lockstep: a shepherd without a command for this long is '
                              'declared lost; only then on_missing applies and a missed deadline '
                              'is counted', lo=0, lo_open=True)
    on_missing: str = param('hold', '', 'a lost shepherd: hold = reuse its last command, stop = '
                            'zero wheel speeds', choices=('hold', 'stop'))
    real_time_factor: float = param(1.0, '1', 'realtime: simulated seconds per wall-clock second',
                                    lo=0, lo_open=True)
    autostart: bool = param(False, '', 'run the trial to its end on start-up and after every '
                            'reset, once all controllers are discovered')
    discovery_timeout: float = param(10.0, 's', 'at the start of a trial, wait this long at most '
                                     'for every controller to be connected', lo=0)
    recorder_lead: int = param(10, 'ticks', 'lockstep: hold the next tick while a recorder '
                               '(shepherd record) is more than this many ticks behind on one of '
                               "the trial's per-tick topics; 0 = never wait (read at reset)",
                               lo=0, hi=500)
    publish_every: int = param(10, 'ticks', 'period of the heavy visualisation topics '
                               '(shepherds/poses, sheep/poses, markers)', lo=1)
    frame_id: str = param('world', '', 'frame of poses and markers')
    clock_topic: str = param('/clock', '', "topic of the simulated clock; '' = do not publish "
                             '(read at reset)')
    sensing: str = param('direct', '', "direct: publish each shepherd's line_of_sight reading; "
                         'camera: publish its camera/image_raw image instead (read at reset)',
                         choices=('direct', 'camera'))
    camera: CameraConfig = field(default_factory=CameraConfig)

    def __post_init__(self):
        validate_fields(self, '')
        if not isinstance(self.camera, CameraConfig):
            raise ConfigError(f'camera={self.camera!r} must be a CameraConfig')
        check_topic('clock_topic', self.clock_topic, empty_ok=True)
        check_frame('frame_id', self.frame_id)


def _first_line(exc) -> str:
    """Return the reason of an rclpy name exception on one line, without rcl's source file."""
    text = str(exc).splitlines()[0].removeprefix('Invalid topic name: ').rstrip(':')
    return text.split(', at /')[0]


def check_topic(name: str, topic: str, node: str = 'sim_node', namespace: str = '/',
                empty_ok: bool = False) -> None:
    """Refuse a topic name that rclpy would refuse for `node` in `namespace` (ConfigError)."""
    from rclpy.expand_topic_name import expand_topic_name
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from rclpy.validate_topic_name import validate_topic_name
    if empty_ok and topic == '':
        return
    try:
        validate_topic_name(topic)
        validate_full_topic_name(expand_topic_name(topic, node, namespace))
    except Exception as exc:   # rclpy's InvalidTopicNameException, or ValueError from rcl
        allowed = " ('' = none)" if empty_ok else ''
        raise ConfigError(f'{name}={show(topic)} is not a ROS topic name{allowed}: '
                          f'{_first_line(exc)}') from None


def check_frame(name: str, frame: str) -> None:
    """Refuse a frame id that is not a relative ROS name (tf2: no leading '/')."""
    from rclpy.validate_topic_name import validate_topic_name
    problem = ''
    if frame[:1] in ('/', '~') or '{' in frame or '}' in frame:
        problem = "must not start with '/' or '~' nor hold '{' or '}'"
    else:
        try:
            validate_topic_name(frame)
        except Exception as exc:
            problem = _first_line(exc).replace('topic name', 'frame id')
    if problem:
        raise ConfigError(f'{name}={show(frame)} is not a frame id: {problem}')


@dataclass(frozen=True)
class Spec:
    """One ROS parameter: its name, the dataclass field and the class that owns it."""

    name: str
    field: object
    owner: type


def specs() -> list[Spec]:
    """List every parameter of the sim node: node settings, scenario, world.* (in order)."""
    out = [Spec(f.name, f, SimNodeConfig) for f in fields_of(SimNodeConfig)]
    out += [Spec(f.name, f, ScenarioConfig) for f in fields_of(ScenarioConfig)]
    out += [Spec(WORLD_PREFIX + f.name, f, WorldConfig) for f in fields_of(WorldConfig)]
    out += [Spec(CAMERA_PREFIX + f.name, f, CameraConfig) for f in fields_of(CameraConfig)]
    return out


def names() -> list[str]:
    return [s.name for s in specs()]


def describe(spec: Spec, read_only: bool = False):
    """Build a ParameterDescriptor with the field's help, unit and allowed values."""
    from rcl_interfaces.msg import ParameterDescriptor
    md = spec.field.metadata
    unit = md.get('unit') or ''
    text = md.get('help', '') + (f' [{unit}]' if unit and unit != '1' else '')
    limits = []
    if md.get('choices') is not None:
        limits.append('one of: ' + ', '.join(str(c) for c in md['choices']))
    if md.get('lo') is not None:
        limits.append(('> ' if md['lo_open'] else '>= ') + str(md['lo']))
    if md.get('hi') is not None:
        limits.append(('< ' if md['hi_open'] else '<= ') + str(md['hi']))
    return ParameterDescriptor(name=spec.name, description=text,
                               additional_constraints='; '.join(limits), dynamic_typing=True,
                               read_only=read_only)


def values_of(scenario: ScenarioConfig | None = None,
              settings: SimNodeConfig | None = None) -> dict:
    """Map parameter name -> value for a scenario and node settings (defaults if None)."""
    scenario = scenario or ScenarioConfig()
    settings = settings or SimNodeConfig()
    objs = {SimNodeConfig: settings, ScenarioConfig: scenario, WorldConfig: scenario.world,
            CameraConfig: settings.camera}
    return {s.name: getattr(objs[s.owner], s.field.name) for s in specs()}


def declare(node, scenario: ScenarioConfig | None = None,
            settings: SimNodeConfig | None = None) -> None:
    """Declare every parameter on `node` with the given defaults."""
    for spec, (name, value) in zip(specs(), values_of(scenario, settings).items()):
        node.declare_parameter(name, value, describe(spec))


def build(values: dict) -> tuple[SimNodeConfig, ScenarioConfig]:
    """Build node settings and scenario from parameter values; ConfigError if bad."""
    unknown = sorted(set(values) - set(names()))
    if unknown:
        raise ConfigError(f'unknown parameter {unknown[0]}')
    groups = {SimNodeConfig: {}, ScenarioConfig: {}, WorldConfig: {}, CameraConfig: {}}
    for spec in specs():
        if spec.name in values:
            groups[spec.owner][spec.field.name] = values[spec.name]
    camera = CameraConfig(**coerce_fields(CameraConfig, groups[CameraConfig], CAMERA_PREFIX))
    settings = SimNodeConfig(camera=camera,
                             **coerce_fields(SimNodeConfig, groups[SimNodeConfig]))
    scenario = ScenarioConfig.from_dict(dict(groups[ScenarioConfig], world=groups[WorldConfig]))
    check_together(settings, scenario)
    return settings, scenario


def check_together(settings: SimNodeConfig, scenario: ScenarioConfig) -> None:
    """Check what depends on node settings and scenario at once; ConfigError if bad."""
    if scenario.n_shepherds > MAX_SHEPHERDS:
        raise ConfigError(f'n_shepherds={show(scenario.n_shepherds)}: a sim node runs at most '
                          f'{MAX_SHEPHERDS} shepherds (a topic pair and a controller each)')
    wall = scenario.world.control_period / settings.real_time_factor
    lo, hi = WALL_PERIOD
    if not lo <= wall <= hi:
        raise ConfigError(f'real_time_factor={settings.real_time_factor!r} steps every {wall:g} s '
                          f'of wall-clock time (world.control_period / real_time_factor); '
                          f'allowed: {lo:g} to {hi:g} s')
    if settings.sensing == 'camera':
        settings.camera.check_budget(scenario.n_shepherds)


def check_overrides(node, known=None) -> None:
    """Refuse a parameter that a params file or -p gave `node` but the node does not have.

    `known`: the names to suggest instead (default: the sim node's).
    """
    import difflib
    unknown = sorted(name for name in node._parameter_overrides
                     if not node.has_parameter(name) and not name.startswith('qos_overrides.'))
    if unknown:
        close = difflib.get_close_matches(unknown[0], names() if known is None else known, n=1)
        hint = f'; did you mean {close[0]}?' if close else '; see `ros2 param list`'
        raise ConfigError(f'unknown parameter {show(unknown[0])} (from --params-file or -p) for '
                          f'{node.get_fully_qualified_name()}{hint}')


def current(node) -> dict:
    """Map parameter name -> value as currently set on `node`."""
    return {p.name: p.value for p in node.get_parameters(names())}


def from_node(node, changes=()) -> tuple[SimNodeConfig, ScenarioConfig]:
    """Build settings and scenario from `node`'s parameters with rclpy Parameters `changes`."""
    values = current(node)
    for p in changes:
        if p.name in values:
            values[p.name] = p.value
    settings, scenario = build(values)
    check_topic('clock_topic', settings.clock_topic, node.get_name(), node.get_namespace(),
                empty_ok=True)
    return settings, scenario


def params_yaml(scenario: ScenarioConfig | None = None, settings: SimNodeConfig | None = None,
                node_key: str = 'sim_node', comments: bool = False) -> str:
    """Return a ROS 2 params file (`<node_key>: ros__parameters:`) of every sim parameter."""
    import yaml
    values = values_of(scenario, settings)
    nested = {}
    for prefix in (WORLD_PREFIX, CAMERA_PREFIX):
        nested[prefix[:-1]] = {k[len(prefix):]: v for k, v in values.items()
                               if k.startswith(prefix)}
    flat = {k: v for k, v in values.items() if '.' not in k}
    text = yaml.safe_dump({node_key: {'ros__parameters': dict(flat, **nested)}},
                          sort_keys=False, default_flow_style=False)
    if not comments:
        return text
    notes = {s.name.split('.')[-1] + ':': describe(s).description for s in specs()}
    lines = []
    for line in text.splitlines():
        key = line.strip().split(' ')[0]
        if key in notes and line.startswith('    '):
            lines.append(f'{line}  # {notes[key]}')
        else:
            lines.append(line)
    return '\n'.join(lines) + '\n'


def _key_matches(key: str, node: str) -> bool:
    """Tell whether a params-file key (`/**/sim_node`, `/**`, `sim_node`, `/ns/*`) matches.

    `node` is the fully qualified name; `*` stands for one name token, `**` for any number
    (as rcl matches them); a key without a leading '/' is taken from the root.
    """
    import re
    tokens = [t for t in key.strip('/').split('/') if t]
    pattern = ''
    for t in tokens:
        pattern += '(/[^/]+)*' if t == '**' else '/' + re.escape(t).replace(r'\*', '[^/]+')
    return re.fullmatch(pattern or '/', node) is not None


def params_file_values(path, node: str = '/sim_node') -> dict:
    """Return the parameter values a ROS params file gives node `node` (fully qualified).

    Every `<key>: ros__parameters:` entry whose key matches the node applies, in file order
    (a later one wins); nested mappings become dotted names (`world.dt`). A missing file,
    invalid YAML or a file of another shape is a one-line ConfigError.
    """
    from .config import flatten, load_yaml
    doc = load_yaml(path, 'params file')
    if doc is None:
        return {}
    if not isinstance(doc, dict) or not all(
            isinstance(v, dict) and isinstance(v.get('ros__parameters', {}), dict)
            for v in doc.values()):
        raise ConfigError(f'{path}: not a ROS 2 params file (expected <node name>: '
                          'ros__parameters: <name>: <value>)')
    out = {}
    for key, entry in doc.items():
        if _key_matches(str(key), node):
            out.update(flatten(entry.get('ros__parameters') or {}))
    return out


def from_params_file(path, node: str = '/sim_node', overrides: dict | None = None
                     ) -> tuple[SimNodeConfig, ScenarioConfig]:
    """Return settings and scenario of a sim node with params file `path`, then `overrides`."""
    values = params_file_values(path, node)
    values.update(overrides or {})
    return build(values)
