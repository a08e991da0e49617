"""The fidelity study's 'chosen' variant is the default model, and every variant builds."""
from shepherd_evolution.analysis.fidelity import VARIANTS, variant_scenario
from shepherd_sim.config import ScenarioConfig


def test_chosen_variant_is_the_default_model():
    assert variant_scenario('chosen') == ScenarioConfig()


def test_every_variant_is_a_valid_scenario():
    for name in VARIANTS:
        assert isinstance(variant_scenario(name), ScenarioConfig)


def test_printed_variant_is_the_literal_reading():
    w = variant_scenario('printed').world
    assert (w.sheep_turn_sign, w.sheep_sheep_range, w.sheep_shepherd_range) == (1.0, float('inf'),
                                                                              float('inf'))
    assert (w.sensor_half_angle, w.sensor_origin, w.sheep_fear_overrides) == (0.0, 'centre', False)
