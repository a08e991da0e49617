"""The in-process camera-sensing trial: the direct trial with one pixel per sensor cone."""
from shepherd_evolution.analysis.camera_sensing import camera_trial, compare, sign_test
from shepherd_sim import paper
from shepherd_sim.camera import CameraConfig
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.seeding import trial_seeds
from shepherd_sim.world import World


def test_cone_pixel_camera_trial_is_the_direct_trial_bit_for_bit():
    scn = ScenarioConfig(duration=60.0, start_distance=1.5, start_radius=0.8)
    direct = World(scn, 4).run(as_table(paper.TABLE1, 4))
    outcome, agreement = camera_trial(scn, 4, paper.TABLE1, CameraConfig())
    assert outcome == direct and agreement == 1.0


def test_a_many_pixel_camera_is_compared_on_the_same_seeds():
    scn = ScenarioConfig(n_shepherds=4, n_sheep=6, duration=20.0, start_distance=1.0,
                         start_radius=0.5)
    result = compare('epuck64', 3, seed=2, scenario=scn)
    s = result['summary']
    assert [t['seed'] for t in result['trials']] == trial_seeds(2, 3).tolist()
    assert 0.0 < s['reading_agreement_mean'] < 1.0     # pixel votes differ from the sensor
    assert s['trials'] == 3 and 0.0 <= s['sign_test_p'] <= 1.0


def test_sign_test():
    assert sign_test(0, 0) == 1.0
    assert sign_test(5, 5) == 1.0
    assert abs(sign_test(10, 0) - 2 / 1024) < 1e-12


def test_cone_crop_keeps_the_columns_inside_the_cone():
    from shepherd_evolution.analysis.camera_sensing import cone_crop
    assert cone_crop(64, 0.656, 0.1) == {'width': 20, 'fov': 20 * 0.656 / 64}
    assert cone_crop(52, 0.84, 0.1)['width'] == 12
    assert cone_crop(15, 3.0, 0.1) == {'width': 1, 'fov': 0.2}
