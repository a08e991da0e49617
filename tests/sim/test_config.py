"""Scenario configuration: defaults from the paper, YAML, bad values."""
import math
import re

import pytest

from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig, WorldConfig
from shepherd_sim.errors import ConfigError


def test_defaults_are_the_papers():
    s = ScenarioConfig()
    assert (s.n_shepherds, s.n_sheep, s.sensor_states) == (10, 20, 4)
    assert s.ticks == 15000 and s.world.substeps == 10
    assert s.world.robot_radius == paper.r and s.goal_radius == paper.R_GOAL
    assert s.start_radius == 2.0 and s.start_distance == 4.0 and s.goal_region_radius == 1.0


def test_yaml_roundtrip(tmp_path):
    s = ScenarioConfig(n_sheep=50).replace(sheep_turn_sign=-1.0, sheep_sheep_range=0.1)
    p = tmp_path / 's.yaml'
    p.write_text(s.to_yaml())
    assert ScenarioConfig.from_yaml(p) == s


def test_yaml_infinities_roundtrip():
    s = ScenarioConfig()
    assert math.isinf(ScenarioConfig.from_yaml_text(s.to_yaml()).world.sheep_min_speed)


@pytest.mark.parametrize('text,message', [
    ('n_sheep: 0', 'n_sheep=0 must be >= 1'),
    ('sensor_states: 5', 'sensor_states=5 is not allowed; choose one of: 4, 6'),
    ('n_shepherds: 2.5', 'n_shepherds=2.5 must be an integer'),
    ('sensor_noise: 1.5', 'sensor_noise=1.5 must be <= 1'),
    ('sensor_noise_on: wolves', "sensor_noise_on='wolves' is not allowed"),
    ('colour: red', 'unknown key colour'),
    ('world: {dt: 0.03}', 'must be an integer multiple'),
    ('world: {sensor_origin: back}', "world.sensor_origin='back' is not allowed"),
    ('world: {dt: fast}', "world.dt='fast' must be a number"),
    ('world: {goal_solid: 3}', 'world.goal_solid=3 must be true or false'),
    ('[1, 2', 'invalid YAML'),
    ('- 1\n- 2', 'expected a mapping'),
])
def test_bad_values_name_the_value_and_what_is_allowed(text, message):
    with pytest.raises(ConfigError, match=message.replace('[', r'\[')):
        ScenarioConfig.from_yaml_text(text)


def test_missing_file():
    with pytest.raises(ConfigError, match='cannot read scenario file'):
        ScenarioConfig.from_yaml('/nonexistent/scenario.yaml')


def test_world_config_direct():
    with pytest.raises(ConfigError, match='world.wheel_noise=1.0 must be < 1'):
        WorldConfig(wheel_noise=1.0)


def test_start_disc_too_small_for_the_robots():
    from shepherd_sim.spawn import initial_state
    with pytest.raises(ConfigError, match='cannot place'):
        initial_state(ScenarioConfig(n_sheep=100, start_radius=0.1), 1)



@pytest.mark.parametrize('cls, data, needle', [
    (ScenarioConfig, {'goal_x': math.inf}, 'goal_x=inf must be finite'),
    (ScenarioConfig, {'goal_x': '.inf'}, 'goal_x=inf must be finite'),
    (ScenarioConfig, {'goal_x': 1e300}, 'goal_x=1e+300 must be <= 100000.0'),
    (ScenarioConfig, {'duration': 1e9}, 'duration=1000000000.0 must be <= 100000000.0'),
    (ScenarioConfig, {'n_sheep': math.inf}, 'n_sheep=inf must be an integer'),
    (ScenarioConfig, {'n_sheep': math.nan}, 'n_sheep=nan must be an integer'),
    (ScenarioConfig, {'n_sheep': 1e300}, 'cannot place n_shepherds + n_sheep = 1e+300 robots'),
    (ScenarioConfig, {'duration': 1e8, 'world': {'dt': 1e-6, 'control_period': 1e-6}},
     'ticks of world.control_period=1e-06; at most 1000000000'),
    (WorldConfig, {'sheep_u': math.inf}, 'world.sheep_u=inf must be finite'),
    (WorldConfig, {'sheep_min_speed': math.inf}, 'world.sheep_min_speed=inf must be finite'),
    (WorldConfig, {'c_shepherd': 1e300}, 'world.c_shepherd=1e+300 must be <= 1000000.0'),
    (WorldConfig, {'axle': 1e-300}, 'world.axle=1e-300 must be >= 1e-06'),
    (WorldConfig, {'dt': 1e300}, 'world.dt=1e+300 must be <= 1000.0'),
    (WorldConfig, {'dt': 0.2}, 'must be an integer multiple of dt=0.2'),
    (WorldConfig, {'dt': 1e-5}, 'is 10000 physics steps of dt=1e-05; at most 1000'),
])
def test_every_float_is_finite_and_bounded(cls, data, needle):
    with pytest.raises(ConfigError, match=re.escape(needle)):
        cls.from_dict(data) if cls is ScenarioConfig else cls(**data)


def test_infinity_where_it_means_none():
    world = WorldConfig(sheep_min_speed=-math.inf, sheep_shepherd_range=math.inf,
                        sheep_sheep_range=math.inf)
    assert world.sheep_shepherd_range == math.inf


def test_counts_that_cannot_be_placed_fail_before_any_sampling():
    from shepherd_sim.spawn import max_robots
    fit = max_robots(2.0, 0.037)
    assert fit == int(0.3 * (2.037 / 0.037) ** 2)
    from shepherd_sim.spawn import initial_state
    _, pos, _ = initial_state(ScenarioConfig(n_shepherds=10, n_sheep=fit - 10), 1)
    assert len(pos) == fit                                     # the most that fit: placed
    with pytest.raises(ConfigError, match=re.escape(f'at most {fit} fit')):
        ScenarioConfig(n_shepherds=10, n_sheep=fit - 9)
    with pytest.raises(ConfigError, match=re.escape('at most 5000')):
        ScenarioConfig(n_shepherds=10, n_sheep=100000, start_radius=1000.0)
