"""Engine enki: Enki's camera and bodies, determinism, one-line refusals, agreement with fast."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from shepherd_sim import kernels, paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.engines import engine_version, make_engine
from shepherd_sim.engines.enki_library import find_enki
from shepherd_sim.errors import ConfigError
from shepherd_sim.seeding import trial_seeds
from shepherd_sim.world import World

try:
    find_enki()
    HAVE_ENKI = True
except ConfigError:
    HAVE_ENKI = False
# CI installs Enki (scripts/setup); elsewhere these tests need python3-enki2 and libenki-dev.
pytestmark = pytest.mark.skipif(not HAVE_ENKI and not os.environ.get('CI'),
                                reason='Enki is not installed (apt-get install python3-enki2 '
                                       'libenki-dev)')

R = paper.r
# Shepherd 0 at the origin facing +x; the others far away, facing away from it.
FAR = [(0.0, -1.5, 0.0), (0.0, -2.5, 0.0), (-2.0, 1.0, math.pi)]


def scene(sensing, ahead=None, goal=(0.0, 3.0), states=4, solid=True):
    """EnkiPhysics with shepherds 0, 1 and sheep 2; `ahead`: (index, distance) put ahead of 0."""
    from shepherd_sim.engines.enki_engine import EnkiPhysics
    scn = ScenarioConfig(n_shepherds=2, n_sheep=1, duration=1.0, sensor_states=states,
                         goal_x=goal[0], goal_y=goal[1]).replace(enki_sensing=sensing,
                                                                 goal_solid=solid)
    pose = np.array([(0.0, 0.0, 0.0), FAR[0], FAR[2]])
    if ahead is not None:
        k, d = ahead
        pose[k] = (d, 0.0, math.pi / 2)
    pos, theta = pose[:, :2].copy(), pose[:, 2].copy()
    P = kernels.kernel_params(scn)
    return EnkiPhysics(scn, P, pos, theta, 7), pos, theta, P


def reading(sensing, **kw):
    physics, pos, theta, P = scene(sensing, **kw)
    cs = np.column_stack([np.cos(theta), np.sin(theta)])
    out = np.zeros(P.m, np.int64)
    physics.sense(pos, cs, 0, 7, out)
    return int(out[0])


@pytest.mark.parametrize('sensing', ['camera', 'geometry'])
def test_a_hand_placed_scene_gives_every_reading(sensing):
    assert reading(sensing) == paper.NOTHING
    assert reading(sensing, ahead=(2, 0.3)) == paper.SHEEP
    assert reading(sensing, ahead=(1, 0.3)) == paper.SHEPHERD
    assert reading(sensing, goal=(0.6, 0.0)) == paper.GOAL
    # a sheep in front of the goal hides it; the goal in front of a sheep hides the sheep
    assert reading(sensing, ahead=(2, 0.3), goal=(0.9, 0.0)) == paper.SHEEP
    assert reading(sensing, ahead=(2, 0.9), goal=(0.5, 0.0)) == paper.GOAL


@pytest.mark.parametrize('sensing', ['camera', 'geometry'])
def test_the_six_state_sensor_sees_the_goal_behind_a_robot(sensing):
    assert reading(sensing, states=6) == paper.NOTHING
    assert reading(sensing, states=6, goal=(0.6, 0.0)) == paper.GOAL
    assert reading(sensing, states=6, ahead=(2, 0.3), goal=(0.9, 0.0)) == paper.SHEEP_AND_GOAL
    assert reading(sensing, states=6, ahead=(1, 0.3), goal=(0.9, 0.0)) == \
        paper.SHEPHERD_AND_GOAL
    assert reading(sensing, states=6, ahead=(2, 0.9), goal=(0.5, 0.0)) == paper.GOAL


def test_the_camera_agrees_with_pyenki_on_the_same_scene():
    """Enki's own bindings (pyenki, an e-puck's 60-pixel camera) see what our binding sees."""
    pyenki = pytest.importorskip('pyenki', reason='pyenki is not importable (scripts/setup)')
    for kind, colour in ((paper.SHEEP, (1, 0, 0)), (paper.SHEPHERD, (0, 0.7, 0))):
        world = pyenki.World()
        me = pyenki.EPuck()
        me.pos, me.angle = (0.0, 0.0), 0.0
        other = pyenki.EPuck()
        other.pos, other.angle = (30.0, 0.0), math.pi / 2
        other.color = pyenki.Color(*colour)
        world.addObject(me)
        world.addObject(other)
        world.step(0.01)
        centre = me.cameraImage[29]
        got = tuple(round(c, 3) for c in (centre.r, centre.g, centre.b))
        assert got == tuple(float(c) for c in colour)
        assert reading('camera', ahead=(2 if kind == paper.SHEEP else 1, 0.3)) == kind


def test_a_robot_driven_at_the_solid_goal_stops_at_its_surface():
    scn = ScenarioConfig(n_shepherds=1, n_sheep=1, duration=30.0, goal_x=0.0, goal_y=0.0,
                         start_distance=0.9, start_radius=0.2).replace(goal_solid=True)
    for seed in trial_seeds(4, 3):
        world = World(scn, int(seed), 'enki')
        gx, gy = world.goal
        while not world.done:
            x, y = world.pos[0]
            turn = math.remainder(math.atan2(gy - y, gx - x) - world.theta[0], 2 * math.pi)
            world.step(np.array([[1.0 - max(0.0, turn), 1.0 + min(0.0, turn)]]))
        d = math.hypot(*(world.pos[0] - np.array([gx, gy])))
        surface = scn.goal_radius + R
        assert surface - 0.005 < d < surface + 0.02, (d, surface)


def test_the_open_goal_is_no_body():
    scn = ScenarioConfig(n_shepherds=1, n_sheep=1, duration=20.0, goal_x=0.0, goal_y=0.0,
                         start_distance=0.9, start_radius=0.2).replace(goal_solid=False)
    world = World(scn, 3, 'enki')
    gx, gy = world.goal
    nearest = math.inf
    while not world.done:
        x, y = world.pos[0]
        turn = math.remainder(math.atan2(gy - y, gx - x) - world.theta[0], 2 * math.pi)
        world.step(np.array([[1.0 - max(0.0, turn), 1.0 + min(0.0, turn)]]))
        nearest = min(nearest, math.hypot(x - gx, y - gy))
    assert nearest < scn.goal_radius      # drove into it


SHORT = ScenarioConfig(n_shepherds=4, n_sheep=6, duration=60.0).replace(goal_solid=True)


def test_a_short_table1_trial_is_deterministic_across_runs_processes_and_jobs():
    seeds = trial_seeds(9, 4)
    table = as_table(paper.TABLE1, 4)
    inproc = [World(SHORT, int(s), 'enki').run(table).fitness for s in seeds]
    again = [World(SHORT, int(s), 'enki').run(table).fitness for s in seeds]
    assert inproc == again
    one = make_engine('enki', jobs=1).run(SHORT, paper.TABLE1, seeds)
    two = make_engine('enki', jobs=2).run(SHORT, paper.TABLE1, seeds[::-1])
    assert one.fitness.tolist() == inproc
    assert two.fitness[::-1].tolist() == inproc
    assert len(set(inproc)) == len(inproc)            # different seeds, different trials


def test_two_worlds_stepped_in_turn_keep_their_own_noise():
    table = as_table(paper.TABLE1, 4)
    s1, s2 = (int(s) for s in trial_seeds(9, 2))
    ref1 = World(SHORT, s1, 'enki').run(table).fitness
    a, b = World(SHORT, s1, 'enki'), World(SHORT, s2, 'enki')
    while not a.done:
        b.step(table[b.readings()])
        a.step(table[a.readings()])
    assert a.outcome().fitness == ref1


def test_enkis_wheel_noise_is_on_and_ours_is_the_alternative():
    table = as_table(paper.TABLE1, 4)
    seed = int(trial_seeds(2, 1)[0])

    def fitness(**world):
        return World(SHORT.replace(duration=20.0, **world), seed, 'enki').run(table).fitness
    enki, quiet = fitness(), fitness(wheel_noise=0.0)
    ours = fitness(enki_wheel_noise='model')
    ours_step = fitness(enki_wheel_noise='model', wheel_noise_model='per_step')
    assert len({enki, quiet, ours, ours_step}) == 4
    assert fitness(enki_wheel_noise='model', wheel_noise=0.0) == quiet


@pytest.mark.parametrize('world, match', [
    ({'collisions': 'none'}, 'collisions'),
    ({'collision_iterations': 3}, 'collision_iterations'),
    ({'integrator': 'euler'}, 'integrator'),
    ({'wheel_noise_model': 'per_step'}, 'enki_wheel_noise'),
    ({'sensor_depth': 'surface'}, 'sensor_depth'),
    ({'sensor_half_angle': 0.0}, 'sensor_half_angle'),
])
def test_model_keys_enki_cannot_honour_are_one_line_errors(world, match):
    with pytest.raises(ConfigError, match=match) as err:
        make_engine('enki', jobs=1).run(SHORT.replace(**world), paper.TABLE1, [1])
    assert '\n' not in str(err.value)


def test_geometry_sensing_takes_a_ray():
    scn = SHORT.replace(duration=5.0, enki_sensing='geometry', sensor_half_angle=0.0)
    assert make_engine('enki', jobs=1).run(scn, paper.TABLE1, [1]).fitness[0] > 0


def test_enkis_version_is_in_the_fingerprint():
    v = engine_version('enki')
    assert v.startswith('enki-') and v != engine_version('fast')
    assert len(v.split('-')) >= 4


def test_without_enki_the_engine_is_one_line(tmp_path):
    env = dict(os.environ, SHEPHERD_ENKI_PREFIX=str(tmp_path / 'no-enki'),
               SHEPHERD_ENKI_CACHE=str(tmp_path / 'cache'))
    out = subprocess.run([sys.executable, '-m', 'shepherd_evolution.cli', 'evaluate',
                          '--engine', 'enki', '--trials', '1', '--duration', '1'],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert 'apt-get install python3-enki2 libenki-dev' in lines[0]
    assert 'Traceback' not in out.stderr


def test_enki_agrees_with_fast_at_the_papers_conditions():
    """Table 1 at m = 10, n = 20 brings the flock home in both engines.

    Tolerance: 20 trials per engine; the study (results/figures/engines) finds success 1.00
    in both engines at 100 trials, so the means must differ by less than 3 standard errors
    of the difference plus 0.05 (one sheep in a trial of 20 sheep is 0.05).
    """
    scn = ScenarioConfig()
    seeds = trial_seeds(31, 20)
    a = make_engine('fast').run(scn, paper.TABLE1, seeds)
    b = make_engine('enki').run(scn.replace(goal_solid=True), paper.TABLE1, seeds)
    diff = a.success.mean() - b.success.mean()
    se = math.sqrt((a.success.var() + b.success.var()) / len(seeds))
    assert abs(diff) <= 3 * se + 0.05, (a.success.mean(), b.success.mean(), se)
    assert b.success.mean() > 0.5          # Enki herds at all
