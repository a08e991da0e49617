"""The lane-group batch kernel (lanes.py) against the one-world kernels, bit for bit."""
import math

import numpy as np
import pytest

from shepherd_sim import kernels, lanes, paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_tables
from shepherd_sim.engines import make_engine
from shepherd_sim.seeding import trial_seeds
from shepherd_sim.spawn import initial_states

DENSE = ScenarioConfig(n_shepherds=4, n_sheep=9, duration=15.0, start_radius=0.3,
                       start_distance=0.8)
SIX = (0.9, 0.85, 0.0, 1.0, 0.55, 0.6, 1.0, 0.94, 0.2, 0.9, -0.5, 0.7)

# every switch of the model that takes another branch in a kernel
VARIANTS = {
    'default': {},
    'per-step noise, euler': dict(wheel_noise_model='per_step', integrator='euler'),
    '6-state, noise on all': dict(sensor_states=6, sensor_noise=0.3),
    'shepherd noise, surface depth': dict(sensor_noise=0.4, sensor_noise_on='shepherd',
                                          sensor_depth='surface'),
    'thin ray from the centre': dict(sensor_half_angle=0.0, sensor_origin='centre'),
    'wide cone (general sight)': dict(sensor_half_angle=1.0),
    'occlusion, no fear override': dict(sheep_occlusion=True, sheep_fear_overrides=False),
    'literal ranges': dict(sheep_shepherd_range=math.inf, sheep_sheep_range=math.inf,
                           sheep_fear_overrides=False, sheep_turn_sign=1.0, sheep_min_speed=0.0),
    'solid moving goal, 3 passes': dict(goal_solid=True, goal_motion='line', goal_speed=0.01,
                                        collision_iterations=3, start_distance=0.3),
    'circle goal, no contacts': dict(goal_motion='circle', goal_speed=0.01,
                                     collisions='none'),
    'no wheel noise': dict(wheel_noise=0.0),
    'sweep and prune': dict(n_shepherds=20, n_sheep=40, start_radius=0.6, duration=5.0),
}


def one_world_batch(scn, ctrl, seeds, counts=False, frame_every=0):
    """kernels.run_batch: one world per thread, the reference the lanes must reproduce."""
    P = kernels.kernel_params(scn)
    keys, pos0, theta0 = initial_states(scn, seeds)
    W, N = len(seeds), scn.n_agents
    tables = as_tables(ctrl, scn.sensor_states, W)
    cnt = np.zeros((W, P.ticks, 6) if counts else (0, 1, 6), np.int32)
    nf = P.ticks // frame_every + 1 if frame_every else 0
    frames = np.zeros((W, nf, N, 3) if frame_every else (0, 1, N, 3))
    out = np.zeros((W, 2 + 3 * N))
    kernels.run_batch(pos0, theta0, keys, tables, P, cnt, max(frame_every, 1), frames, out)
    return out, cnt, frames


@pytest.mark.parametrize('variant', sorted(VARIANTS))
def test_lane_groups_reproduce_the_one_world_kernel(variant):
    scn = DENSE.replace(**VARIANTS[variant])
    ctrl = SIX if scn.sensor_states == 6 else paper.TABLE1
    seeds = trial_seeds(41, 5)
    ref, _, _ = one_world_batch(scn, ctrl, seeds)
    assert np.isfinite(ref).all()
    for group in (1, 2, 8):                          # 5 trials: groups 1+1+.., 2+2+1, 5
        P = kernels.kernel_params(scn)
        keys, pos0, theta0 = initial_states(scn, seeds)
        out = np.zeros_like(ref)
        lanes.run_batch(pos0, theta0, keys, as_tables(ctrl, scn.sensor_states, len(seeds)), P,
                        np.zeros((0, 1, 6), np.int32), 1,
                        np.zeros((0, 1, scn.n_agents, 3)), out, group)
        assert np.array_equal(out, ref), (variant, group)


def test_fast_engine_counts_and_frames_match_the_one_world_kernel():
    seeds = trial_seeds(3, 3)
    ref, cnt, frames = one_world_batch(DENSE, paper.TABLE1, seeds, counts=True, frame_every=7)
    r = make_engine('fast', jobs=2).run(DENSE, paper.TABLE1, seeds, counts=True, frame_every=7)
    assert np.array_equal(r.fitness, ref[:, 0])
    assert np.array_equal(r.counts, cnt[:, :, :4])
    assert np.array_equal(r.frames, frames)
    assert cnt.sum() == 3 * DENSE.ticks * DENSE.n_shepherds


def test_lane_sensor_matches_the_one_world_sensor_in_every_situation():
    """Readings of sense_lanes equal kernels.sense over random scenes (all sight modes)."""
    rng = np.random.default_rng(8)
    for kw in ({}, dict(sensor_half_angle=0.0), dict(sensor_half_angle=1.2),
               dict(sensor_depth='surface', sensor_origin='centre'),
               dict(sensor_states=6, sensor_noise=0.5)):
        scn = ScenarioConfig(n_shepherds=6, n_sheep=10).replace(**kw)
        P = kernels.kernel_params(scn)
        N, L = scn.n_agents, 8
        pos = rng.uniform(-0.4, 0.4, (N, 2, L))
        pos[1] = pos[0] + 0.02                        # overlapping robots
        theta = rng.uniform(-math.pi, math.pi, (N, L))
        cs = np.ascontiguousarray(np.stack([np.cos(theta), np.sin(theta)], axis=1))
        keys = rng.integers(1, 2 ** 62, L).astype(np.uint64)
        out = np.zeros((scn.n_shepherds, L), np.int64)
        lanes.sense_lanes(pos, cs, 5, keys, P, np.zeros(L), np.zeros(L, np.int64), np.zeros(L),
                          out)
        for l in range(L):
            ref = np.zeros(scn.n_shepherds, np.int64)
            kernels.sense_all(np.ascontiguousarray(pos[:, :, l]),
                              np.ascontiguousarray(cs[:, :, l]), 5, keys[l], P, ref)
            assert np.array_equal(out[:, l], ref), (kw, l)
        assert len(np.unique(out)) >= 3               # the scenes show several kinds
