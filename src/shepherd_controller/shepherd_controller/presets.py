"""Named controllers shipped with the package, and controller files (YAML).

A controller file::

    name: table1
    sensor_states: 4
    wheels:                 # (v_l, v_r) per reading I, Eq. 2
      nothing: [0.9998, 0.8520]
      sheep: [0.0082, 0.9996]
      shepherd: [0.5471, 0.6098]
      goal: [0.9993, 0.9447]
    genome: [...]           # optional: the CMA-ES genome before sig (Eq. 5)
    source: free text

`values: [8 or 12 floats]` may stand in place of `wheels`.

A computing controller kind (shepherd_sim.kinds) names its kind and parameters instead::

    name: strombom
    kind: strombom          # or strombom_arc
    params: {r_a: 0.1}      # shepherd_sim.kinds.PARAMS; omitted ones take their defaults
"""
from __future__ import annotations

from pathlib import Path

from shepherd_sim import paper
from shepherd_sim.config import load_yaml, show
from shepherd_sim.errors import ConfigError

from .policy import ControllerParams

PRESET_DIR = Path(__file__).parent / 'presets'
BUILTIN = {'table1': ControllerParams(paper.TABLE1, name='table1')}   # Table 1 of the paper


def preset_names() -> list[str]:
    """Built-in presets plus the evolved controllers shipped as presets/<name>.yaml."""
    return sorted(set(BUILTIN) | {p.stem for p in PRESET_DIR.glob('*.yaml')})


def load_controller(spec: str):
    """Load a controller from a preset name (`table1`, ...) or a controller YAML file path.

    A table controller is a ControllerParams; a computing kind (`strombom`, ...) a
    shepherd_sim.kinds.KindController.
    """
    if spec in BUILTIN:
        return BUILTIN[spec]
    if '/' not in spec and not spec.endswith(('.yaml', '.yml')):
        path = PRESET_DIR / f'{spec}.yaml'
        try:
            found = path.is_file()
        except (OSError, ValueError):   # a name too long for a file, or with a NUL
            found = False
        if not found:
            raise ConfigError(f'controller {show(spec)} is neither a preset '
                              f'({", ".join(preset_names())}) nor a .yaml file')
        return read_controller(path)
    return read_controller(Path(spec))


def read_controller(path: Path):
    return controller_from_dict(load_yaml(path, 'controller file'), str(path))


def controller_from_dict(data, source: str = '<controller>'):
    if not isinstance(data, dict):
        raise ConfigError(f'{source}: expected a mapping with "wheels" or "values"')
    if 'kind' in data:
        return kind_from_dict(data, source)
    allowed = {'name', 'sensor_states', 'wheels', 'values', 'genome', 'source', 'fitness',
               'success', 'notes'}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f'{source}: unknown key {unknown[0]!r}; '
                          f'allowed: {", ".join(sorted(allowed))}')
    if ('wheels' in data) == ('values' in data):
        raise ConfigError(f'{source}: give exactly one of "wheels" or "values"')
    if 'values' in data:
        values = data['values']
        if not isinstance(values, list):
            raise ConfigError(f'{source}: values must be a list of 8 or 12 numbers')
    else:
        wheels = data['wheels']
        d = data.get('sensor_states', len(wheels) if isinstance(wheels, dict) else 0)
        if not isinstance(wheels, dict) or d not in paper.SENSOR_STATES:
            raise ConfigError(f'{source}: wheels must map the reading names of a 4- or 6-state '
                              f'sensor ({", ".join(paper.READING_NAMES)}) to [v_l, v_r]')
        names = paper.READING_NAMES[:d]
        if set(wheels) != set(names):
            raise ConfigError(f'{source}: wheels needs exactly the readings {", ".join(names)}')
        values = []
        for name in names:
            pair = wheels[name]
            if not isinstance(pair, list) or len(pair) != 2:
                raise ConfigError(f'{source}: wheels.{name}={pair!r} must be [v_l, v_r]')
            values += pair
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f'{source}: controller value {v!r} is not a number')
    params = ControllerParams(tuple(values), name=str(data.get('name', '')),
                              genome=data.get('genome'))
    if 'sensor_states' in data and data['sensor_states'] != params.sensor_states:
        raise ConfigError(f'{source}: sensor_states={data["sensor_states"]} but '
                          f'{len(values)} values were given')
    return params


def controller_to_dict(params: ControllerParams, **extra) -> dict:
    d = {'name': params.name, 'sensor_states': params.sensor_states,
         'wheels': {paper.READING_NAMES[i]: list(params.wheels(i))
                    for i in range(params.sensor_states)}}
    if params.genome is not None:
        d['genome'] = list(params.genome)
    d.update(extra)
    return d


def write_controller(params: ControllerParams, path, **extra) -> None:
    import yaml
    Path(path).write_text(yaml.safe_dump(controller_to_dict(params, **extra), sort_keys=False))


def kind_from_dict(data: dict, source: str = '<controller>'):
    """Build a computing controller kind from its mapping: kind, params, name (see the top)."""
    from shepherd_sim import kinds
    allowed = {'name', 'kind', 'params', 'source', 'notes', 'success'}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f'{source}: unknown key {unknown[0]!r} for a controller kind; '
                          f'allowed: {", ".join(sorted(allowed))}')
    kind = data['kind']
    if kind not in kinds.KINDS:
        raise ConfigError(f'{source}: kind={kind!r} is not allowed; choose one of: '
                          f'{", ".join(kinds.KINDS)} (or give wheels/values for a table)')
    given = data.get('params') or {}
    if not isinstance(given, dict):
        raise ConfigError(f'{source}: params must map parameter names to numbers')
    bad = sorted(set(given) - set(kinds.PARAM_NAMES))
    if bad:
        raise ConfigError(f'{source}: unknown parameter {bad[0]!r}; allowed: '
                          f'{", ".join(kinds.PARAM_NAMES)}')
    values = []
    for name, default in zip(kinds.PARAM_NAMES, kinds.DEFAULTS):
        v = given.get(name, default)
        if isinstance(v, str) and v.strip().lower() in ('.inf', 'inf'):
            v = float('inf')
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f'{source}: params.{name}={v!r} is not a number')
        values.append(float(v))
    try:
        return kinds.KindController(kind, tuple(values), name=str(data.get('name', kind)))
    except ConfigError as exc:
        raise ConfigError(f'{source}: {exc}') from None


def kind_to_dict(controller, **extra) -> dict:
    """Return the mapping of a computing kind (inverse of kind_from_dict)."""
    from shepherd_sim import kinds
    from shepherd_sim.config import plain
    d = {'name': controller.name, 'kind': controller.kind,
         'params': plain(dict(zip(kinds.PARAM_NAMES, controller.params)))}
    d.update(extra)
    return d
