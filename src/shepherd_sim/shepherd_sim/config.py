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
from .spawn import max_robots, SPAWN_DENSITY


# Bounds that keep every trial finite and its work bounded: a configuration inside them
# never overflows a position, a force, the fitness or a message field (builtin_interfaces/Time
# has int32 seconds), and never asks for more memory or time than a trial can take.
MAX_LENGTH = 1e5        # m: the largest coordinate, radius, distance or range
MIN_LENGTH = 1e-6       # m: the smallest radius, axle, range or length unit
MAX_SPEED = 1e3         # m/s: the largest speed (wheels, sheep, goal)
MIN_PERIOD = 1e-6       # s: the shortest physics step and control period
MAX_PERIOD = 1e3        # s: the longest
MAX_DURATION = 1e8      # s: the longest trial (simulated time)
MAX_SUBSTEPS = 1000     # physics steps per control period
MAX_TICKS = 10 ** 9     # control ticks per trial
MAX_GAIN = 1e6          # |K1|, |K2| of Eq. 4, (cm/s)/force
MAX_REPULSION = 1e6     # c_k of Eq. 3, force*unit^2
MAX_AGENTS = 5000       # n_shepherds + n_sheep: the contact scratch holds N (N - 1) / 2 pairs


def param(default, unit: str, doc: str, *, lo=None, hi=None, lo_open=False, hi_open=False,
          choices=None, infinite=()):
    """Make a dataclass field with its unit, help text and allowed values.

    A float must be finite, except the values in `infinite` (e.g. -inf = no limit).
    """
    return field(default=default, metadata={
        'unit': unit, 'help': doc, 'lo': lo, 'hi': hi, 'lo_open': lo_open, 'hi_open': hi_open,
        'choices': choices, 'infinite': tuple(infinite)})


def length(default, doc: str, *, positive=True, signed=False, infinite=()):
    """Make a length field (m): in [MIN_LENGTH, MAX_LENGTH], [0, MAX_LENGTH] or +-MAX_LENGTH."""
    lo = -MAX_LENGTH if signed else (MIN_LENGTH if positive else 0)
    return param(default, 'm', doc, lo=lo, hi=MAX_LENGTH, infinite=infinite)


@dataclass(frozen=True)
class WorldConfig:
    """Physics, robots, line-of-sight sensor and sheep model."""

    dt: float = param(paper.DT_PHYSICS, 's', 'physics step', lo=MIN_PERIOD, hi=MAX_PERIOD)
    control_period: float = param(paper.DT_CONTROL, 's', 'control period (integer multiple of dt)',
                                  lo=MIN_PERIOD, hi=MAX_PERIOD)
    robot_radius: float = length(paper.r, 'radius r of every robot')
    axle: float = length(paper.AXLE, 'distance between the wheels')
    shepherd_max_speed: float = param(paper.V_MAX_SHEPHERD, 'm/s',
                                      'shepherd wheel speed at |v| = 1', lo=0, lo_open=True,
                                      hi=MAX_SPEED)
    sheep_max_speed: float = param(paper.V_MAX_SHEEP, 'm/s', 'sheep wheel speed limit', lo=0,
                                   lo_open=True, hi=MAX_SPEED)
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
    sheep_force_unit: float = length(paper.FORCE_LENGTH_UNIT, 'length unit of distances in Eq. 3')
    sheep_k1: float = param(paper.K1, '(cm/s)/force', 'linear gain K1 (Eq. 4)', lo=-MAX_GAIN,
                            hi=MAX_GAIN)
    sheep_k2: float = param(paper.K2, '(cm/s)/force', 'angular gain K2 (Eq. 4)', lo=-MAX_GAIN,
                            hi=MAX_GAIN)
    sheep_u: float = param(paper.U, 'm/s', 'constant forward speed u (Eq. 4)', lo=-MAX_SPEED,
                           hi=MAX_SPEED)
    c_shepherd: float = param(paper.C_SHEPHERD, 'force*unit^2',
                              'repulsion c_k of a shepherd (Eq. 3)', lo=0, hi=MAX_REPULSION)
    c_sheep: float = param(paper.C_SHEEP, 'force*unit^2', 'repulsion c_k of a sheep (Eq. 3)', lo=0,
                           hi=MAX_REPULSION)
    sheep_shepherd_range: float = length(0.5, 'sheep ignore shepherds beyond this range '
                                         '(.inf = none)', infinite=(math.inf,))
    sheep_sheep_range: float = length(0.1, 'sheep ignore other sheep beyond this range '
                                      '(.inf = none)', infinite=(math.inf,))
    sheep_fear_overrides: bool = param(True, '', 'a shepherd within sheep_shepherd_range makes a '
                                       'sheep ignore other sheep')
    sheep_occlusion: bool = param(False, '', 'sheep perceive only agents not hidden behind others')
    sheep_min_speed: float = param(-math.inf, 'm/s', 'lower clip of the sheep forward speed '
                                   '(0 = never reverse)', hi=MAX_SPEED, infinite=(-math.inf,))
    enki_sensing: str = param('camera', '', "engine enki: the reading from Enki's camera or from "
                              'our line-of-sight code on its poses',
                              choices=('camera', 'geometry'))
    enki_wheel_noise: str = param('enki', '', "engine enki: Enki's own wheel noise (every "
                                  'physics step) or ours (wheel_noise_model)',
                                  choices=('enki', 'model'))

    def __post_init__(self):
        validate_fields(self)
        ratio = self.control_period / self.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError(f'control_period={self.control_period} must be an integer multiple '
                              f'of dt={self.dt}')
        if round(ratio) > MAX_SUBSTEPS:
            raise ConfigError(f'control_period={self.control_period} is {round(ratio)} physics '
                              f'steps of dt={self.dt}; at most {MAX_SUBSTEPS}')

    @property
    def substeps(self) -> int:
        return int(round(self.control_period / self.dt))


@dataclass(frozen=True)
class ScenarioConfig:
    """The shepherding task of Fig. 1: who, where, how long, which noise."""

    n_shepherds: int = param(paper.M_SHEPHERDS, '', 'm, number of shepherds (m + n robots must '
                             'fit the start disc)', lo=1)
    n_sheep: int = param(paper.N_SHEEP, '', 'n, number of sheep', lo=1)
    sensor_states: int = param(4, '', 'sensor model: 4 (Eq. 1) or 6 with goal sensor (Eq. 8)',
                               choices=(4, 6))
    duration: float = param(paper.T_TRIAL, 's', 'trial length', lo=0, lo_open=True,
                            hi=MAX_DURATION)
    start_radius: float = length(paper.R_START, 'radius of the start disc')
    start_distance: float = length(paper.D_START, 'distance of the start disc centre from the '
                                   'goal', positive=False)
    start_bearing: float = param(0.0, 'rad',
                                 'direction of the start disc centre seen from the goal')
    goal_x: float = length(0.0, 'goal centre x at t = 0', signed=True)
    goal_y: float = length(0.0, 'goal centre y at t = 0', signed=True)
    goal_radius: float = length(paper.R_GOAL, 'radius of the goal object')
    goal_region_radius: float = length(paper.R_GOAL_REGION, 'success region radius')
    sensor_noise: float = param(0.0, '1', 'false-negative probability p (Noise Analysis)', lo=0,
                                hi=1)
    sensor_noise_on: str = param('all', '', 'which readings p applies to',
                                 choices=('all', 'sheep', 'shepherd', 'goal'))
    goal_motion: str = param('static', '',
                             'goal path (dynamic goal of the supplementary material)',
                             choices=('static', 'line', 'circle'))
    goal_speed: float = param(0.0, 'm/s', 'speed of the goal along its path', lo=0,
                              hi=MAX_SPEED)
    goal_heading: float = param(0.0, 'rad', 'direction of a line path')
    goal_path_radius: float = length(1.0, 'radius of a circle path (centre: goal at t = 0 '
                                     'minus this radius along x)')
    world: WorldConfig = field(default_factory=WorldConfig)

    def __post_init__(self):
        validate_fields(self)
        if not isinstance(self.world, WorldConfig):
            raise ConfigError(f'world={self.world!r} must be a WorldConfig')
        if self.ticks > MAX_TICKS:
            raise ConfigError(f'duration={self.duration} is {self.ticks} ticks of '
                              f'world.control_period={self.world.control_period}; at most '
                              f'{MAX_TICKS}')
        check_placeable(self)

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


def check_placeable(scn) -> None:
    """Refuse counts that cannot be placed in the start disc (before any sampling)."""
    n, r, R = scn.n_agents, scn.world.robot_radius, scn.start_radius
    fit = max_robots(R, r)
    if n > fit:
        hint = (f'; lower the counts or set start_radius >= '
                f'{r * math.sqrt(n / SPAWN_DENSITY) - r:.4g}' if n <= MAX_AGENTS else '')
        raise ConfigError(f'cannot place n_shepherds + n_sheep = {show(n)} robots of radius {r} '
                          f'm in the start disc of radius start_radius={R} m: at most '
                          f'{min(fit, MAX_AGENTS)} fit (spawn density {SPAWN_DENSITY}){hint}')
    if n > MAX_AGENTS:
        raise ConfigError(f'n_shepherds + n_sheep = {show(n)} robots; at most {MAX_AGENTS} (the '
                          'contact scratch of a world holds N (N - 1) / 2 pairs)')


def read_text(path: str | Path, what: str) -> str:
    """Text of a file; a missing or unreadable file is a one-line ConfigError naming `what`."""
    try:
        return Path(path).read_text()
    except (OSError, ValueError) as exc:   # ValueError: not UTF-8 text, or a NUL in the path
        reason = getattr(exc, 'strerror', None) or ' '.join(str(exc).split())
        raise ConfigError(f'cannot read {what} {show(str(path))}: {reason}') from None


def _params_loader():
    """Return a safe YAML loader that also reads `!!python/tuple` as a list.

    ROS 2 launch writes tuple-valued parameters with that tag into its params files.
    """
    import yaml

    class Loader(yaml.SafeLoader):
        pass
    Loader.add_constructor('tag:yaml.org,2002:python/tuple',
                           lambda loader, node: loader.construct_sequence(node))
    return Loader


def parse_yaml(text: str, source: str):
    """YAML document in `text`; invalid YAML is a one-line ConfigError naming source and line."""
    import yaml
    try:
        return yaml.load(text, Loader=_params_loader())  # noqa: S506 (a SafeLoader)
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


def show(value, limit: int = 60) -> str:
    """Spell a value for a one-line message: repr, long strings and huge integers shortened."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 15:
        return f'{float(value):.3g}'
    text = repr(value)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def _coerce(f: dataclasses.Field, value, prefix: str):
    name = prefix + f.name
    kind = type(f.default)
    if kind is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f'{name}={show(value)} must be true or false')
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                isinstance(value, float) and not value.is_integer()):
            raise ConfigError(f'{name}={show(value)} must be an integer')
        return int(value)
    if kind is float:
        if isinstance(value, str) and value.strip().lower() in ('.inf', 'inf', '-.inf', '-inf'):
            return -math.inf if value.strip().startswith('-') else math.inf
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{name}={show(value)} must be a number')
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f'{name}={show(value)} must be a string')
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
        infinite = md.get('infinite', ())
        if isinstance(v, float) and math.isinf(v) and v not in infinite:
            raise ConfigError(f'{name}={show(v)} must be finite')
        if md.get('choices') is not None and v not in md['choices']:
            allowed = ', '.join(str(c) for c in md['choices'])
            raise ConfigError(f'{name}={show(v)} is not allowed; choose one of: {allowed}')
        lo, hi = md.get('lo'), md.get('hi')
        if lo is not None and (v < lo or (md['lo_open'] and v == lo)) and v not in infinite:
            op = '>' if md['lo_open'] else '>='
            raise ConfigError(f'{name}={show(v)} must be {op} {lo}')
        if hi is not None and (v > hi or (md['hi_open'] and v == hi)) and v not in infinite:
            op = '<' if md['hi_open'] else '<='
            raise ConfigError(f'{name}={show(v)} must be {op} {hi}')
