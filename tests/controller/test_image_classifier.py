"""Image classification: camera pixels in the line-of-sight cone -> reading I."""
import numpy as np
import pytest
from shepherd_controller.image_classifier import (Classifier, ClassifierConfig, decode,
                                                  ImageError, matching_sim, tick_from_stamp)
from shepherd_sim import paper
from shepherd_sim.camera import Camera, CameraConfig
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.errors import ConfigError
from shepherd_sim.world import World

GREY, RED, GREEN, BLUE = (128, 128, 128), (214, 40, 40), (44, 160, 44), (31, 79, 224)


def image(columns, height=2, goal_row=None):
    """An RGB image: one colour per column in the scene rows, goal detector row on top."""
    img = np.array([[c for c in columns]] * height, np.uint8)
    img[0] = GREY if goal_row is None else goal_row
    return img


def test_the_majority_in_the_cone_wins_and_pixels_outside_it_do_not_count():
    # 9 columns over 0.9 rad: 0.1 rad each; the cone +-0.1 rad holds the middle 3
    c = Classifier(ClassifierConfig(fov=0.9))
    assert c.reading(image([GREY] * 9)) == paper.NOTHING
    assert c.reading(image([GREEN] * 3 + [GREY, RED, GREY] + [GREEN] * 3)) == paper.SHEEP
    assert c.reading(image([GREY] * 3 + [RED, GREEN, GREEN] + [GREY] * 3)) == paper.SHEPHERD
    assert c.reading(image([GREY] * 3 + [BLUE, BLUE, RED] + [GREY] * 3)) == paper.GOAL


def test_min_pixels_and_ties():
    c = Classifier(ClassifierConfig(fov=0.9, min_pixels=2))
    assert c.reading(image([GREY] * 3 + [RED, GREY, GREY] + [GREY] * 3)) == paper.NOTHING
    c = Classifier(ClassifierConfig(fov=0.5, cone_half_angle=0.2))    # 4 of 5 columns
    assert c.reading(image([GREY, RED, RED, GREEN, GREEN])) == paper.SHEPHERD  # tie order


def test_cone_centre_moves_the_cone():
    c = Classifier(ClassifierConfig(fov=0.9, cone_half_angle=0.05, cone_centre=0.4))
    assert c.reading(image([RED] + [GREEN] * 8)) == paper.SHEEP      # column 0: +0.4 rad


def test_six_states_use_the_goal_detector():
    c = Classifier(ClassifierConfig(fov=0.3, sensor_states=6))
    assert c.reading(image([GREY] * 3)) == paper.NOTHING
    assert c.reading(image([GREY] * 3, goal_row=BLUE)) == paper.GOAL
    assert c.reading(image([RED] * 3, goal_row=BLUE)) == paper.SHEEP_AND_GOAL
    assert c.reading(image([GREEN] * 3, goal_row=BLUE)) == paper.SHEPHERD_AND_GOAL
    assert c.reading(image([BLUE] * 3, goal_row=BLUE)) == paper.GOAL   # goal hides agents
    assert c.reading(image([GREEN] * 3)) == paper.SHEPHERD
    with pytest.raises(ConfigError, match='needs a goal detector'):
        ClassifierConfig(sensor_states=6, goal_rows=())


def test_hue_ranges_wrap_through_zero():
    magenta_red = (230, 20, 60)   # hue about 349 deg
    c = Classifier(ClassifierConfig(fov=0.3))
    assert c.reading(image([magenta_red] * 3)) == paper.SHEEP
    c = Classifier(ClassifierConfig(fov=0.3, sheep_hsv=(0, 20, 0.5, 1, 0.25, 1)))
    assert c.reading(image([magenta_red] * 3)) == paper.NOTHING


@pytest.mark.parametrize('encoding, pixel', [
    ('rgb8', RED), ('bgr8', RED[::-1]), ('rgba8', RED + (255,)), ('bgra8', RED[::-1] + (0,))])
def test_decode_every_encoding_with_padded_rows(encoding, pixel):
    width, height, step = 3, 2, 16                  # rows padded to 16 bytes
    data = bytearray(step * height)
    for row in range(height):
        for col in range(width):
            k = row * step + col * len(pixel)
            data[k:k + len(pixel)] = bytes(pixel)
    rgb = decode(encoding, width, height, step, bytes(data))
    assert rgb.shape == (2, 3, 3) and (rgb == np.array(RED, np.uint8)).all()


@pytest.mark.parametrize('args, text', [
    (('mono8', 2, 2, 2, bytes(4)), "encoding 'mono8' is not supported"),
    (('rgb8', 0, 2, 0, b''), r'empty image \(0 x 2 pixels\)'),
    (('rgb8', 2, 2, 5, bytes(10)), 'step 5 is smaller than width 2 x 3 bytes'),
    (('rgb8', 2, 2, 6, bytes(11)), '11 bytes of data do not match step 6 x height 2'),
])
def test_bad_images_are_errors_naming_the_problem(args, text):
    with pytest.raises(ImageError, match=text):
        decode(*args)


def test_tick_from_stamp():
    assert [tick_from_stamp(k * 100_000_000, 0.1) for k in (0, 1, 15000)] == [0, 1, 15000]
    assert tick_from_stamp(149_999_999, 0.1) == 1 and tick_from_stamp(150_000_000, 0.1) == 2


@pytest.mark.parametrize('kw, text', [
    ({'fov': 0.0}, 'fov=0.0 must be in'), ({'min_pixels': 0}, 'min_pixels=0'),
    ({'scene_rows': (0.6, 0.2)}, 'scene_rows'), ({'sheep_hsv': (1, 2, 3)}, 'sheep_hsv'),
    ({'goal_hsv': (0, 400, 0, 1, 0, 1)}, 'hue bounds'), ({'sensor_states': 5}, 'sensor_states'),
])
def test_bad_classifier_parameters(kw, text):
    with pytest.raises(ConfigError, match=text):
        ClassifierConfig(**kw)
    with pytest.raises(ConfigError, match='unknown classifier parameter bogus'):
        ClassifierConfig.from_dict({'bogus': 1})


@pytest.mark.parametrize('states', [4, 6])
def test_classifying_sim_images_gives_the_direct_readings(states):
    """Rendered images (rgb8 .. bgra8) classified by the matching classifier: direct readings."""
    scn = ScenarioConfig(sensor_states=states, duration=30.0, start_distance=1.0,
                         start_radius=0.6)
    rng = np.random.default_rng(3)
    for encoding in ('rgb8', 'bgra8'):
        cam_cfg = CameraConfig(width=15, rows=2, goal_rows=1, encoding=encoding)
        cam = Camera(scn, cam_cfg)
        classifier = Classifier(matching_sim(cam_cfg, scn))
        w = World(scn, seed=2)
        while not w.done:
            images = cam.render_world(w)
            channels = images.shape[-1]
            got = [classifier.reading(decode(encoding, 15, 3, 15 * channels, img.tobytes()))
                   for img in images]
            assert got == w.readings().tolist(), f'tick {w.tick}'
            w.step(rng.uniform(-1, 1, (scn.n_shepherds, 2)))
