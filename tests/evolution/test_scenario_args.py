"""`--set KEY=VALUE`: scenario keys, world keys bare and as the sim node names them."""
import argparse

import pytest

from shepherd_evolution.scenario_args import add_scenario_arguments, scenario_from_args
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.errors import ConfigError
from shepherd_sim.ros_params import build


def _scenario(*sets):
    parser = argparse.ArgumentParser()
    add_scenario_arguments(parser)
    return scenario_from_args(parser.parse_args([a for s in sets for a in ('--set', s)]))


def test_world_keys_bare_and_prefixed_are_the_same():
    assert _scenario('dt=0.02').world.dt == 0.02
    assert _scenario('world.dt=0.02') == _scenario('dt=0.02')
    assert _scenario('world.sheep_fear_overrides=false').world.sheep_fear_overrides is False
    assert _scenario('duration=30', 'world.control_period=0.2').duration == 30.0


def test_the_prefixed_names_are_the_sim_node_parameter_names():
    _, node = build({'world.dt': 0.02, 'n_sheep': 7})
    assert _scenario('world.dt=0.02', 'n_sheep=7') == node != ScenarioConfig()


@pytest.mark.parametrize('item, needle', [
    ('world.wings=2', "unknown key 'world.wings'"),
    ('world.n_sheep=3', "unknown key 'world.n_sheep'"),      # a scenario key, not a world key
    ('world.dtt=0.1', "did you mean 'world.dt'?"),
])
def test_unknown_keys_are_named(item, needle):
    with pytest.raises(ConfigError, match=needle.replace('?', r'\?').replace('.', r'\.')):
        _scenario(item)
