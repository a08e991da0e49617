"""Command-line options shared by every command that builds a scenario."""
from __future__ import annotations

from dataclasses import dataclass, replace

from shepherd_sim.config import ScenarioConfig
from shepherd_sim.errors import ConfigError
from shepherd_sim.ros_params import WORLD_PREFIX     # world.<key>, as the sim node names them

NOISE_ON = ('all', 'sheep', 'shepherd', 'goal')


def add_scenario_arguments(parser, *, shepherds: int | None = None, sheep: int | None = None):
    d = ScenarioConfig()
    g = parser.add_argument_group('scenario')
    g.add_argument('--scenario', metavar='FILE.yaml',
                   help='scenario YAML (ScenarioConfig keys, world: WorldConfig keys)')
    g.add_argument('--shepherds', type=int, default=shepherds, help='m, number of shepherds '
                   f'(default: scenario, {d.n_shepherds})')
    g.add_argument('--sheep', type=int, default=sheep,
                   help=f'n, number of sheep (default: {d.n_sheep})')
    g.add_argument('--sensor', type=int, choices=(4, 6), default=None,
                   help='sensor states (default: from the controller)')
    g.add_argument('--noise', type=float, default=None, metavar='P',
                   help=f'false-negative sensor noise probability p (default: {d.sensor_noise:g})')
    g.add_argument('--noise-on', choices=NOISE_ON, default=None,
                   help=f'readings the noise applies to (default: {d.sensor_noise_on})')
    g.add_argument('--duration', type=float, default=None,
                   help=f'trial length in s (default: {d.duration:g})')
    g.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='override any scenario or world key, e.g. --set sheep_u=0 (repeatable)')


@dataclass(frozen=True)
class ScenarioOptions:
    """The scenario options of a command (add_scenario_arguments), parsed once."""

    FIELDS = ('scenario', 'shepherds', 'sheep', 'sensor', 'noise', 'noise_on', 'duration',
              'set')      # the Namespace's names; --set is `sets` here

    scenario: str | None = None
    shepherds: int | None = None
    sheep: int | None = None
    sensor: int | None = None
    noise: float | None = None
    noise_on: str | None = None
    duration: float | None = None
    sets: tuple[str, ...] = ()

    @classmethod
    def from_args(cls, args) -> 'ScenarioOptions':
        values = {k: getattr(args, k, None) for k in cls.FIELDS if k != 'set'}
        return cls(**values, sets=tuple(getattr(args, 'set', None) or ()))

    def replace(self, **changes) -> 'ScenarioOptions':
        return replace(self, **changes)


def scenario_from_args(args, sensor_states: int | None = None) -> ScenarioConfig:
    """Build the scenario of the options (a ScenarioOptions, or a Namespace with them)."""
    import yaml
    scn = ScenarioConfig.from_yaml(args.scenario) if args.scenario else ScenarioConfig()
    changes = {}
    for opt, key in (('shepherds', 'n_shepherds'), ('sheep', 'n_sheep'), ('noise', 'sensor_noise'),
                     ('noise_on', 'sensor_noise_on'), ('duration', 'duration')):
        if getattr(args, opt, None) is not None:
            changes[key] = getattr(args, opt)
    sensor = getattr(args, 'sensor', None)
    if sensor is not None and sensor_states is not None and sensor != sensor_states:
        raise ConfigError(f'--sensor={sensor} does not fit a {sensor_states}-state controller')
    if sensor is not None or sensor_states is not None:
        changes['sensor_states'] = sensor or sensor_states
    sets = getattr(args, 'sets', None)
    for item in getattr(args, 'set', []) if sets is None else sets:
        key, sep, value = item.partition('=')
        if not sep:
            raise ConfigError(f'--set {item!r} must be KEY=VALUE')
        try:
            changes[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f'--set {item!r}: value is not valid YAML') from None
    data = scn.to_dict()
    world = data.pop('world')
    for k, v in changes.items():
        if k.startswith(WORLD_PREFIX) and k[len(WORLD_PREFIX):] in world:
            world[k[len(WORLD_PREFIX):]] = v        # the sim node's name, world.<key>
        elif k in world:
            world[k] = v
        elif k in data:
            data[k] = v
        else:
            raise ConfigError(f'--set: unknown key {k!r}{_suggestion(k, data, world)}')
    data['world'] = world
    return ScenarioConfig.from_dict(data)


def _suggestion(key, scenario_keys, world_keys) -> str:
    import difflib
    names = list(scenario_keys) + list(world_keys) + [WORLD_PREFIX + k for k in world_keys]
    close = difflib.get_close_matches(key, names, n=1)
    return (f' (did you mean {close[0]!r}?' if close else ' (') + \
        ' scenario keys, world keys bare or as world.<key>: docs/MODEL.md)'
