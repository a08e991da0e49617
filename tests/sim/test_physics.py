"""Kinematics, wheel noise, contacts, metrics."""
import math

import numpy as np
import pytest

from shepherd_sim import kernels, paper
from shepherd_sim.config import ScenarioConfig

from .helpers import scene


def test_wheel_noise_bounds_and_spread():
    scn, P = scene(5, 5, wheel_noise=0.05)
    nominal = np.full((10, 2), 0.1)
    out = np.zeros((10, 2))
    samples = []
    for c in range(2000):
        kernels.noisy_wheels(nominal, np.uint64(7), c, P, out)
        samples.append(out.copy())
    s = np.array(samples) / 0.1
    assert s.min() >= 0.95 and s.max() <= 1.05
    assert s.min() < 0.951 and s.max() > 1.049                       # the whole range is used
    assert abs(s.mean() - 1.0) < 1e-3 and abs(s.std() - 0.1 / math.sqrt(12)) < 1e-3


def test_noise_is_a_function_of_key_and_counter_only():
    scn, P = scene(2, 2, wheel_noise=0.05)
    nominal = np.full((4, 2), 0.1)
    a, b, c = np.zeros((4, 2)), np.zeros((4, 2)), np.zeros((4, 2))
    kernels.noisy_wheels(nominal, np.uint64(3), 11, P, a)
    kernels.noisy_wheels(nominal, np.uint64(3), 12, P, c)
    kernels.noisy_wheels(nominal, np.uint64(3), 11, P, b)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_straight_and_turning_motion():
    scn, P = scene(1, 1, collisions='none')
    S = kernels.make_scratch(2)
    pos = np.array([(0.0, 0.0), (10.0, 10.0)])
    theta = np.zeros(2)
    kernels.headings(theta, P, S.cs)
    wheels = np.array([(0.1, 0.1), (0.0, 0.0)])
    for _ in range(100):
        kernels.prepare_motion(wheels, S.cs, P, S.motion)
        kernels.integrate(pos, theta, S.cs, S.motion, P)
    assert pos[0] == pytest.approx((0.1, 0.0), abs=1e-12)
    # spinning in place: vl = -vr turns at 2 v / axle without moving
    pos = np.array([(0.0, 0.0), (10.0, 10.0)])
    theta = np.zeros(2)
    kernels.headings(theta, P, S.cs)
    wheels = np.array([(-0.05, 0.05), (0.0, 0.0)])
    for _ in range(100):
        kernels.prepare_motion(wheels, S.cs, P, S.motion)
        kernels.integrate(pos, theta, S.cs, S.motion, P)
    assert pos[0] == pytest.approx((0.0, 0.0), abs=1e-12)
    assert theta[0] == pytest.approx(2 * 0.05 / paper.AXLE * 1.0)
    assert S.cs[0] == pytest.approx((math.cos(theta[0]), math.sin(theta[0])), abs=1e-12)


def test_arc_radius_matches_differential_drive():
    scn, P = scene(1, 1, collisions='none')
    S = kernels.make_scratch(2)
    vl, vr = 0.10, 0.12
    R = paper.AXLE / 2 * (vr + vl) / (vr - vl)
    pos = np.array([(0.0, 0.0), (10.0, 10.0)])
    theta = np.zeros(2)
    kernels.headings(theta, P, S.cs)
    wheels = np.array([(vl, vr), (0.0, 0.0)])
    for _ in range(500):
        kernels.prepare_motion(wheels, S.cs, P, S.motion)
        kernels.integrate(pos, theta, S.cs, S.motion, P)
    # centre of the circle is at (0, R)
    assert math.hypot(pos[0, 0], pos[0, 1] - R) == pytest.approx(R, rel=1e-6)


def test_contacts_remove_overlap_equally():
    scn, P = scene(1, 1)
    pos = np.array([(0.0, 0.0), (0.05, 0.0)])
    S = kernels.make_scratch(2)
    n = kernels.contact_candidates(pos, P, S.pairs, S.contact)
    kernels.collide(pos, 100.0, 100.0, P, S.pairs, n, S.contact)
    assert pos[1, 0] - pos[0, 0] == pytest.approx(2 * P.r)
    assert pos[0, 0] == pytest.approx(-(2 * P.r - 0.05) / 2)


def test_solid_goal_pushes_robots_out():
    scn, P = scene(1, 1, goal_solid=True)
    pos = np.array([(0.1, 0.0), (5.0, 5.0)])
    S = kernels.make_scratch(2)
    kernels.collide(pos, 0.0, 0.0, P, S.pairs, 0, S.contact)
    assert pos[0] == pytest.approx((P.r + P.goal_radius, 0.0))
    scn, P = scene(1, 1, goal_solid=False)
    pos = np.array([(0.1, 0.0), (5.0, 5.0)])
    kernels.collide(pos, 0.0, 0.0, P, S.pairs, 0, S.contact)
    assert pos[0] == pytest.approx((0.1, 0.0))


def test_candidate_pairs_miss_no_contact_over_a_dense_trial():
    """After every physics step, no pair left out of the tick's contact candidates overlaps."""
    scn = ScenarioConfig(n_shepherds=6, n_sheep=30, start_radius=0.5, duration=20.0)
    P = kernels.kernel_params(scn)
    from shepherd_sim.spawn import initial_state
    key, pos, th = initial_state(scn, 4)
    S = kernels.make_scratch(scn.n_agents)
    kernels.headings(th, P, S.cs)
    cmd = np.tile([[1.0, 0.7]], (scn.n_shepherds, 1))
    iu = np.triu_indices(scn.n_agents, 1)
    resolved = 0
    for k in range(P.ticks):
        n = kernels.contact_candidates(pos, P, S.pairs, S.contact)
        cand = np.zeros((scn.n_agents, scn.n_agents), bool)
        cand[S.pairs[:n, 0], S.pairs[:n, 1]] = True
        for sub in range(1, P.substeps + 1):       # the state after `sub` physics steps
            p, t, T = pos.copy(), th.copy(), kernels.make_scratch(scn.n_agents)
            T.cs[:] = S.cs
            kernels.advance_tick(p, t, cmd, np.uint64(key), k, P._replace(substeps=sub), T)
            d = np.linalg.norm(p[:, None] - p[None], axis=2)[iu]
            assert not (d < 2 * P.r - 1e-9)[~cand[iu]].any()
            resolved += int((d < 2 * P.r + 1e-9)[cand[iu]].sum())
        kernels.advance_tick(pos, th, cmd, np.uint64(key), k, P, S)
    assert resolved > 1000                           # the scene is dense enough to test


def test_sweep_and_prune_finds_the_all_pairs_candidates_in_order():
    scn = ScenarioConfig(n_shepherds=40, n_sheep=100)
    P = kernels.kernel_params(scn)
    assert P.m + P.n > kernels.SWEEP_MIN_AGENTS
    rng = np.random.default_rng(5)
    S = kernels.make_scratch(scn.n_agents)
    lim = 2 * P.r + P.contact_margin
    for spread in (0.3, 0.6, 1.2):
        pos = rng.uniform(0, spread, (scn.n_agents, 2))
        pos[:10] = pos[:1]                            # ties in x and coincident robots
        d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
        brute = [(i, j) for i in range(scn.n_agents) for j in range(i + 1, scn.n_agents)
                 if abs(pos[j, 0] - pos[i, 0]) < lim and d[i, j] < lim]
        n = kernels._sweep_candidates(pos, scn.n_agents, lim, lim * lim, S.contact)
        assert [tuple(p) for p in S.contact.cand[:n]] == brute
        assert len(brute) > 50


def test_fitness_of_a_hand_computed_state():
    # sheep at (1, 0) and (3, 0) in m; centroid (2, 0); goal at the origin
    scn, P = scene(1, 2)
    pos = np.array([(9.0, 9.0), (1.0, 0.0), (3.0, 0.0)])
    f = kernels.flock_cost(pos, 0.0, 0.0, P)
    r_cm = 3.7
    expected = (100.0 ** 2 + 100.0 ** 2) * 200.0 ** 2 / (4 * 2 * r_cm ** 2)   # Eq. 7 in cm
    assert f == pytest.approx(expected, rel=1e-12)


def test_fitness_accumulates_t_weighted_sum():
    """F(T) = sum_t t f(t) (Eq. 6) for a trajectory of stationary sheep."""
    from shepherd_sim.world import World
    scn = ScenarioConfig(n_shepherds=1, n_sheep=2, duration=1.0).replace(
        wheel_noise=0.0, sheep_u=0.0, c_sheep=0.0, c_shepherd=0.0, collisions='none')
    w = World(scn, 3)
    w.pos[0] = (50.0, 50.0)
    w.pos[1:] = [(1.0, 0.0), (3.0, 0.0)]
    for _ in range(w.ticks):
        w.step(np.zeros((1, 2)))
    f = kernels.flock_cost(w.pos, 0.0, 0.0, w.P)
    assert w.fitness == pytest.approx(f * sum(range(1, w.ticks + 1)), rel=1e-12)


def test_success_counts_sheep_within_region():
    scn, P = scene(1, 3)
    pos = np.array([(0.0, 0.0), (0.5, 0.0), (0.99, 0.0), (1.01, 0.0)])
    assert kernels.sheep_in_goal(pos, 0.0, 0.0, P) == 2


def test_moving_goal_paths():
    scn, P = scene(1, 1, goal_motion='line', goal_speed=0.01, goal_heading=math.pi / 2)
    assert kernels.goal_at(100.0, P) == pytest.approx((0.0, 1.0))
    scn, P = scene(1, 1, goal_motion='circle', goal_speed=0.01, goal_path_radius=1.0)
    assert kernels.goal_at(0.0, P) == pytest.approx((0.0, 0.0))
    assert kernels.goal_at(100 * math.pi, P) == pytest.approx((-2.0, 0.0), abs=1e-12)
