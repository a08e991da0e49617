"""Scenario and world configuration: frozen dataclasses, validated, loadable from YAML.

`WorldConfig` owns physics, robots, sensor and sheep model (the modelling choices of
docs/MODEL.md); `ScenarioConfig` owns the task: counts, arena, duration, noise, goal path.
Every field carries its unit and its allowed values; the ROS nodes declare one parameter
per field by looping over `fields_of`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Mapping

from . import paper
from .errors import ConfigError


def param(default, unit: str, doc: str, *, lo=None, hi=None, lo_open=False, hi_open=False,
          choices=None):
    """Make a dataclass field with its unit, help text and allowed values."""
    return field(default=default, metadata={
        'unit': unit, 'help': doc, 'lo': lo, 'hi': hi, 'lo_open': lo_open, 'hi_open': hi_open,
        'choices': choices})


@dataclass(frozen=True)
class WorldConfig:
    """Physics, robots, line-of-sight sensor and sheep model."""

    dt: float = param(paper.DT_PHYSICS, 's', 'physics step', lo=0, lo_open=True)
    control_period: float = param(paper.DT_CONTROL, 's', 'control period (integer multiple of dt)',
                                  lo=0, lo_open=True)
    robot_radius: float = param(paper.r, 'm', 'radius r of every robot', lo=0, lo_open=True)
    axle: float = param(paper.AXLE, 'm', 'distance between the wheels', lo=0, lo_open=True)
    shepherd_max_speed: float = param(paper.V_MAX_SHEPHERD, 'm/s',
                                      'shepherd wheel speed at |v| = 1', lo=0, lo_open=True)
    sheep_max_speed: float = param(paper.V_MAX_SHEEP, 'm/s', 'sheep wheel speed limit', lo=0,
                                   lo_open=True)
    wheel_noise: float = param(paper.WHEEL_NOISE, '1', 'uniform wheel noise: v * (1 + U(-a, a))',
                               lo=0, hi=1, hi_open=True)
    wheel_noise_model: str = param('per_control', '', 'when wheel noise is drawn: once per '
                                   'control period (Enki World::step with physics oversampling) '
                                   'or every physics step', choices=('per_control', 'per_step'))
    integrator: str = param('midpoint', '', 'heading used to move over a step: mid-step (Enki) or '
                            'start of step (Euler)', choices=('midpoint', 'euler'))
    collisions: str = param('enki', '', 'robot-robot contacts: Enki position projection or none',
                            choices=('enki', 'none'))
    collision_iterations: int = param(1, '', 'projection passes per physics step', lo=1, hi=50)
    goal_solid: bool = param(False, '', 'robots collide with the goal object')
    sensor_half_angle: float = param(0.1, 'rad', 'half-width of the line-of-sight cone; 0 = a ray',
                                     lo=0, hi=math.pi / 2, hi_open=True)
    sensor_origin: str = param('front', '', 'where the line of sight starts on the robot',
                               choices=('centre', 'front'))
    sensor_depth: str = param('centre', '',
                              'which hit is "first": nearest centre (Enki) or surface',
                              choices=('centre', 'surface'))
    sheep_turn_sign: float = param(-1.0, '', "-1: sheep turn towards the force, as in Ferrante's "
                                   'MDMC (Eq. 4 with fy to the right); '
                                   '+1: Eq. 4 with fy to the left',
                                   choices=(1.0, -1.0))
    sheep_force_unit: float = param(paper.FORCE_LENGTH_UNIT, 'm',
                                    'length unit of distances in Eq. 3', lo=0, lo_open=True)
    sheep_k1: float = param(paper.K1, '(cm/s)/force', 'linear gain K1 (Eq. 4)')
    sheep_k2: float = param(paper.K2, '(cm/s)/force', 'angular gain K2 (Eq. 4)')
    sheep_u: float = param(paper.U, 'm/s', 'constant forward speed u (Eq. 4)')
    c_shepherd: float = param(paper.C_SHEPHERD, 'force*unit^2',
                              'repulsion c_k of a shepherd (Eq. 3)', lo=0)
    c_sheep: float = param(paper.C_SHEEP, 'force*unit^2', 'repulsion c_k of a sheep (Eq. 3)', lo=0)
    sheep_shepherd_range: float = param(0.5, 'm', 'sheep ignore shepherds beyond this range',
                                        lo=0, lo_open=True)
    sheep_sheep_range: float = param(0.1, 'm', 'sheep ignore other sheep beyond this range',
                                     lo=0, lo_open=True)
    sheep_fear_overrides: bool = param(True, '', 'a shepherd within sheep_shepherd_range makes a '
                                       'sheep ignore other sheep')
    sheep_occlusion: bool = param(False, '', 'sheep perceive only agents not hidden behind others')
    sheep_min_speed: float = param(-math.inf, 'm/s', 'lower clip of the sheep forward speed '
                                   '(0 = never reverse)')
    enki_sensing: str = param('camera', '', "engine enki: the reading from Enki's camera or from "
                              'our line-of-sight code on its poses',
                              choices=('camera', 'geometry'))
    enki_wheel_noise: str = param('enki', '', "engine enki: Enki's own wheel noise (every "
                                  'physics step) or ours (wheel_noise_model)',
                                  choices=('enki', 'model'))

    def __post_init__(self):
        validate_fields(self)
        ratio = self.control_period / self.dt
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f'control_period={self.control_period} must be an integer multiple '
                              f'of dt={self.dt}')

    @property
    def substeps(self) -> int:
        return int(round(self.control_period / self.dt))


@dataclass(frozen=True)
class ScenarioConfig:
    """The shepherding task of Fig. 1: who, where, how long, which noise."""

    n_shepherds: int = param(paper.M_SHEPHERDS, '', 'm, number of shepherds', lo=1, hi=100000)
    n_sheep: int = param(paper.N_SHEEP, '', 'n, number of sheep', lo=1, hi=100000)
    sensor_states: int = param(4, '', 'sensor model: 4 (Eq. 1) or 6 with goal sensor (Eq. 8)',
                               choices=(4, 6))
    duration: float = param(paper.T_TRIAL, 's', 'trial length', lo=0, lo_open=True)
    start_radius: float = param(paper.R_START, 'm', 'radius of the start disc', lo=0, lo_open=True)
    start_distance: float = param(paper.D_START, 'm',
                                  'distance of the start disc centre from the goal', lo=0)
    start_bearing: float = param(0.0, 'rad',
                                 'direction of the start disc centre seen from the goal')
    goal_x: float = param(0.0, 'm', 'goal centre x at t = 0')
    goal_y: float = param(0.0, 'm', 'goal centre y at t = 0')
    goal_radius: float = param(paper.R_GOAL, 'm', 'radius of the goal object', lo=0, lo_open=True)
    goal_region_radius: float = param(paper.R_GOAL_REGION, 'm', 'success region radius', lo=0,
                                      lo_open=True)
    sensor_noise: float = param(0.0, '1', 'false-negative probability p (Noise Analysis)', lo=0,
                                hi=1)
    sensor_noise_on: str = param('all', '', 'which readings p applies to',
                                 choices=('all', 'sheep', 'shepherd', 'goal'))
    goal_motion: str = param('static', '',
                             'goal path (dynamic goal of the supplementary material)',
                             choices=('static', 'line', 'circle'))
    goal_speed: float = param(0.0, 'm/s', 'speed of the goal along its path', lo=0)
    goal_heading: float = param(0.0, 'rad', 'direction of a line path')
    goal_path_radius: float = param(1.0, 'm', 'radius of a circle path (centre: goal at t = 0 '
                                    'minus this radius along x)', lo=0, lo_open=True)
    world: WorldConfig = field(default_factory=WorldConfig)

    def __post_init__(self):
        validate_fields(self)
        if not isinstance(self.world, WorldConfig):
            raise ConfigError(f'world={self.world!r} must be a WorldConfig')

    @property
    def n_agents(self) -> int:
        return self.n_shepherds + self.n_sheep

    @property
    def ticks(self) -> int:
        """Control steps in one trial: T of Eq. 6."""
        return int(round(self.duration / self.world.control_period))

    def replace(self, **changes) -> 'ScenarioConfig':
        """Copy with changes; keys of WorldConfig are routed to `world`."""
        world_keys = {f.name for f in dataclasses.fields(WorldConfig)}
        world_changes = {k: changes.pop(k) for k in list(changes) if k in world_keys}
        world = dataclasses.replace(self.world, **world_changes) if world_changes else self.world
        try:
            return dataclasses.replace(self, world=world, **changes)
        except TypeError as exc:
            raise ConfigError(str(exc)) from None

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != 'world'}
        d['world'] = {f.name: getattr(self.world, f.name) for f in dataclasses.fields(WorldConfig)}
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> 'ScenarioConfig':
        data = dict(data or {})
        world = data.pop('world', None) or {}
        if not isinstance(world, Mapping):
            raise ConfigError(f'world: expected a mapping of WorldConfig keys, got {world!r}')
        return cls(world=_build(WorldConfig, world, 'world.'), **coerce_fields(cls, data, ''))

    def to_yaml(self) -> str:
        import yaml
        return yaml.safe_dump(plain(self.to_dict()), sort_keys=False)

    @classmethod
    def from_yaml_text(cls, text: str, source: str = '<yaml>') -> 'ScenarioConfig':
        data = parse_yaml(text, source)
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ConfigError(f'{source}: expected a mapping of scenario keys, '
                              f'got {type(data).__name__}')
        if 'scenario' in data and isinstance(data['scenario'], Mapping):
            data = data['scenario']
        return cls.from_dict(data)

    @classmethod
    def from_yaml(cls, path: str | Path) -> 'ScenarioConfig':
        return cls.from_yaml_text(read_text(path, 'scenario file'), str(path))


def read_text(path: str | Path, what: str) -> str:
    """Text of a file; a missing or unreadable file is a one-line ConfigError naming `what`."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f'cannot read {what} {str(path)!r}: {exc.strerror}') from None


def parse_yaml(text: str, source: str):
    """YAML document in `text`; invalid YAML is a one-line ConfigError naming source and line."""
    import yaml
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark else ''
        raise ConfigError(f'{source}:{where} invalid YAML ({getattr(exc, "problem", exc)})') \
            from None


def load_yaml(path: str | Path, what: str):
    """Read and parse a YAML file, with the one-line errors of read_text and parse_yaml."""
    return parse_yaml(read_text(path, what), str(path))


NESTED = ('world', 'scenario', 'camera')


def fields_of(cls) -> list[dataclasses.Field]:
    """Scalar fields of a config class (the nested `world` or `scenario` excluded)."""
    return [f for f in dataclasses.fields(cls) if f.name not in NESTED]


def flatten(d: Mapping, prefix: str = '') -> dict:
    """{'scenario': {'n_sheep': 20}} -> {'scenario.n_sheep': 20}."""
    out = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(flatten(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def plain(v):
    """YAML-safe copy: infinities as .inf strings."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, float) and math.isinf(v):
        return '.inf' if v > 0 else '-.inf'
    return v


def _coerce(f: dataclasses.Field, value, prefix: str):
    name = prefix + f.name
    kind = type(f.default)
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f'{name}={value!r} must be true or false')
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
            raise ConfigError(f'{name}={value!r} must be an integer')
        return int(value)
    if kind is float:
        if isinstance(value, str) and value.strip().lower() in ('.inf', 'inf', '-.inf', '-inf'):
            return -math.inf if value.strip().startswith('-') else math.inf
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{name}={value!r} must be a number')
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f'{name}={value!r} must be a string')
        return value
    return value


def coerce_fields(cls, data: Mapping, prefix: str = '') -> dict:
    """Type-check a mapping of field values for config class cls; unknown keys are errors."""
    known = {f.name: f for f in fields_of(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f'unknown key {prefix}{unknown[0]!s}; '
                          f'allowed: {", ".join(sorted(known))}')
    return {k: _coerce(known[k], v, prefix) for k, v in data.items()}


def _build(cls, data: Mapping, prefix: str):
    return cls(**coerce_fields(cls, data, prefix))


def validate_fields(obj, prefix: str | None = None) -> None:
    """Check every field of a config object against its metadata; raise ConfigError."""
    if prefix is None:
        prefix = 'world.' if isinstance(obj, WorldConfig) else ''
    for f in fields_of(type(obj)):
        v = getattr(obj, f.name)
        _coerce(f, v, prefix)
        md = f.metadata
        name = prefix + f.name
        if isinstance(v, float) and math.isnan(v):
            raise ConfigError(f'{name}=nan is not a number')
        if md.get('choices') is not None and v not in md['choices']:
            allowed = ', '.join(str(c) for c in md['choices'])
            raise ConfigError(f'{name}={v!r} is not allowed; choose one of: {allowed}')
        lo, hi = md.get('lo'), md.get('hi')
        if lo is not None and (v < lo or (md['lo_open'] and v == lo)):
            op = '>' if md['lo_open'] else '>='
            raise ConfigError(f'{name}={v!r} must be {op} {lo}')
        if hi is not None and (v > hi or (md['hi_open'] and v == hi)):
            op = '<' if md['hi_open'] else '<='
            raise ConfigError(f'{name}={v!r} must be {op} {hi}')
