"""Simulated cameras: one pixel as wide as the sensor cone is the direct reading."""
import math

import numpy as np
import pytest

from shepherd_sim import paper
from shepherd_sim.camera import (BACKGROUND, Camera, CameraConfig, GOAL, parse_color, SHEEP,
                                 SHEPHERD)
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.errors import ConfigError
from shepherd_sim.world import World

# scene pixel kind -> reading of the 4-state sensor
KIND_READING = {BACKGROUND: paper.NOTHING, SHEEP: paper.SHEEP, SHEPHERD: paper.SHEPHERD,
                GOAL: paper.GOAL}


def _eq8(kinds):
    """The 6-state reading from the goal detector row and the centre scene pixel."""
    goal, scene = kinds
    agent = KIND_READING[scene] if scene in (SHEEP, SHEPHERD) else paper.NOTHING
    if goal == GOAL:
        return paper.GOAL if agent == paper.NOTHING else agent + 3
    return agent


@pytest.mark.parametrize('states, world', [
    (4, {}), (6, {}),
    (4, {'sensor_depth': 'surface', 'sensor_origin': 'centre'}),
    (4, {'sensor_half_angle': 0.0}),
])
def test_centre_pixel_is_the_direct_reading_tick_for_tick(states, world):
    """Over a whole trial (m = 10, n = 20; caging, contacts, the goal) every reading agrees."""
    table = (paper.TABLE1 if states == 4 else
             [0.9998, 0.852, 0.0082, 0.9996, 0.5471, 0.6098, 0.9993, 0.9447, 0.3, 1.0, 1.0, 0.2])
    scn = ScenarioConfig(sensor_states=states, duration=150.0, start_distance=1.5,
                         start_radius=0.8).replace(**world)
    w = World(scn, seed=5)
    cam = Camera(scn, CameraConfig(width=15))
    centre = 7
    assert cam.angles[centre] == 0.0
    t = as_table(table, states)
    seen = set()
    while not w.done:
        kinds = cam.kinds(w.pos, w.heading_vectors(), w.goal)[:, :, centre]
        direct = w.readings()
        got = [(_eq8(k) if states == 6 else KIND_READING[k[1]]) for k in kinds.tolist()]
        assert got == direct.tolist(), f'tick {w.tick}'
        seen.update(got)
        w.step(t[direct])
    assert len(seen) >= 4   # the comparison covered most readings, not only NOTHING


def test_pixels_see_their_own_directions():
    """A sheep on the left, a shepherd ahead, the goal on the right (columns 0 = left)."""
    scn = ScenarioConfig(n_shepherds=2, n_sheep=1).replace(sensor_origin='centre')
    cam = Camera(scn, CameraConfig(width=3, fov=1.5))       # columns at +0.5, 0, -0.5 rad
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [math.cos(0.5), math.sin(0.5)]])
    cs = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    goal = (2 * math.cos(-0.5), 2 * math.sin(-0.5))
    kinds = cam.kinds(pos, cs, goal)[0]
    assert kinds[1].tolist() == [SHEEP, SHEPHERD, GOAL]
    assert kinds[0].tolist() == [BACKGROUND, BACKGROUND, GOAL]     # goal detector row


def test_goal_detector_sees_the_goal_through_robots():
    scn = ScenarioConfig(n_shepherds=1, n_sheep=1).replace(sensor_origin='centre')
    cam = Camera(scn, CameraConfig(width=1))
    pos = np.array([[0.0, 0.0], [0.5, 0.0]])
    cs = np.array([[1.0, 0.0], [1.0, 0.0]])
    kinds = cam.kinds(pos, cs, (2.0, 0.0))[0, :, 0]
    assert kinds.tolist() == [GOAL, SHEEP]


@pytest.mark.parametrize('encoding, pixel', [
    ('rgb8', [1, 2, 3]), ('bgr8', [3, 2, 1]), ('rgba8', [1, 2, 3, 255]),
    ('bgra8', [3, 2, 1, 255])])
def test_images_have_the_configured_colours_layout_and_encoding(encoding, pixel):
    scn = ScenarioConfig(n_shepherds=2, n_sheep=1)
    cfg = CameraConfig(width=5, rows=3, goal_rows=2, encoding=encoding, background_color='#010203')
    img = Camera(scn, cfg).render(np.array([[0, 0], [50, 50], [60, 60.0]]),
                                  np.array([[1, 0], [1, 0], [1, 0.0]]), (-40.0, 0.0))
    assert img.shape == (2, 5, 5, len(pixel)) and img.dtype == np.uint8
    assert (img == np.array(pixel, np.uint8)).all()     # nothing in sight: all background


def test_default_fov_puts_one_sensor_cone_in_each_pixel():
    scn = ScenarioConfig().replace(sensor_half_angle=0.15)
    cam = Camera(scn, CameraConfig(width=9))
    assert cam.fov == pytest.approx(9 * 0.3)
    np.testing.assert_allclose(np.diff(cam.angles), -0.3)


@pytest.mark.parametrize('kw, text', [
    ({'width': 0}, 'camera.width=0 must be >= 1'),
    ({'encoding': 'mono8'}, "camera.encoding='mono8' is not allowed"),
    ({'sheep_color': 'red'}, "camera.sheep_color='red' must be a colour #rrggbb"),
    ({'goal_color': '#12345g'}, 'camera.goal_color'),
    ({'fov': -1.0}, 'camera.fov=-1.0 must be >= 0'),
])
def test_bad_camera_settings_are_one_line_errors(kw, text):
    with pytest.raises(ConfigError, match=text.replace('(', r'\(')):
        CameraConfig(**kw)


def test_parse_color():
    assert parse_color('#ff8000') == (255, 128, 0)
