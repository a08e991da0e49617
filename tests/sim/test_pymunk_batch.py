"""The batched pymunk engine reproduces the per-body loop it replaced, digit for digit."""
import numpy as np
import pymunk
from pymunk import batch
import pytest

from shepherd_sim import kernels, paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.controller_table import as_table
from shepherd_sim.engines import pymunk_engine
from shepherd_sim.seeding import trial_seeds
from shepherd_sim.world import World

BATCHED = pymunk_engine.PymunkPhysics
BASE = ScenarioConfig(duration=30.0)       # m = 10, n = 20: contacts from the first seconds
VARIANTS = {
    'paper scenario': {},
    'solid static goal': dict(goal_solid=True, start_distance=0.3),
    'solid goal on a line': dict(goal_solid=True, goal_motion='line', goal_speed=0.01,
                                 start_distance=0.3),
    'noise every physics step': dict(wheel_noise_model='per_step'),
    'solid goal on a circle, no contacts, noise every step': dict(
        goal_solid=True, goal_motion='circle', goal_speed=0.01, start_distance=0.3,
        collisions='none', wheel_noise_model='per_step'),
}


class PerBodyPymunkPhysics(BATCHED):
    """The slow reference: the per-body loop (engine version 2) the batch API replaced."""

    def advance_tick(self, pos, theta, cmd, key, tick, S):
        P = self.P
        kernels.wheel_commands(pos, S.cs, cmd, P, S.nominal)
        if P.noise_per_step == 0:
            kernels.noisy_wheels(S.nominal, key, tick, P, S.wheels)
            kernels.prepare_motion(S.wheels, S.cs, P, S.motion)
        vel = S.vel
        for sub in range(P.substeps):
            if P.noise_per_step == 1:
                kernels.noisy_wheels(S.nominal, key, tick * P.substeps + sub, P, S.wheels)
                kernels.prepare_motion(S.wheels, S.cs, P, S.motion)
            kernels.step_velocities(S.motion, P, vel)
            kernels.turn(theta, S.cs, S.motion, P)
            for i, body in enumerate(self.bodies):
                body.velocity = float(vel[i, 0]), float(vel[i, 1])
                body.angular_velocity = float(vel[i, 2])
            if self.goal_body is not None and P.goal_motion != kernels.GOAL_STATIC:
                t1 = tick * P.period + (sub + 1) * P.dt
                x0, y0 = self.goal_body.position
                x1, y1 = kernels.goal_at(t1, P)
                self.goal_body.velocity = (x1 - x0) / P.dt, (y1 - y0) / P.dt
            self.space.step(P.dt)
            for i, body in enumerate(self.bodies):
                p = body.position
                pos[i, 0] = p.x
                pos[i, 1] = p.y
        gx, gy = kernels.goal_at((tick + 1) * P.period, P)
        return kernels.flock_cost(pos, gx, gy, P)


def trial(scn, seed, physics, monkeypatch):
    """One pymunk trial under Table 1 with the given physics class: (world, outcome)."""
    monkeypatch.setattr(pymunk_engine, 'PymunkPhysics', physics)
    world = World(scn, seed, 'pymunk')
    assert type(world._physics) is physics
    return world, world.run(as_table(paper.TABLE1, scn.sensor_states))


@pytest.mark.parametrize('variant', sorted(VARIANTS))
def test_batched_engine_is_bit_identical_to_the_per_body_loop(variant, monkeypatch):
    scn = BASE.replace(**VARIANTS[variant])
    for seed in trial_seeds(17, 2):
        ref, ref_out = trial(scn, seed, PerBodyPymunkPhysics, monkeypatch)
        new, new_out = trial(scn, seed, BATCHED, monkeypatch)
        assert new_out.fitness == ref_out.fitness
        assert new_out.in_goal == ref_out.in_goal
        assert np.array_equal(new.pos, ref.pos)
        assert np.array_equal(new.theta, ref.theta)
        assert np.array_equal(new.heading_vectors(), ref.heading_vectors())


def test_the_solid_goal_variants_touch_the_goal():
    # the comparison above exercises goal contacts: a solid goal changes these trials
    seed = int(trial_seeds(17, 1)[0])
    for variant in ('solid static goal', 'solid goal on a line'):
        scn = BASE.replace(**VARIANTS[variant])
        solid, hollow = World(scn, seed, 'pymunk'), World(scn.replace(goal_solid=False), seed,
                                                         'pymunk')
        table = as_table(paper.TABLE1, scn.sensor_states)
        solid.run(table)
        hollow.run(table)
        assert not np.array_equal(solid.pos, hollow.pos)


def test_batch_order_maps_every_body_to_its_robot():
    scn = BASE.replace(goal_solid=True, goal_motion='line', goal_speed=0.01)
    world = World(scn, 3, 'pymunk')
    physics = world._physics
    bodies = physics.bodies + [physics.goal_body]
    assert sorted(physics.slot.tolist()) == list(range(len(bodies)))
    for k in range(len(bodies)):
        physics.records[0, k] = (k + 1.0, -k, 0.5 * k)
    batch.set_space_bodies(physics.space, pymunk_engine.VELOCITIES, physics.step_buffers[0])
    for k, i in enumerate(physics.slot):
        assert tuple(bodies[i].velocity) == (k + 1.0, -k)
        assert bodies[i].angular_velocity == 0.5 * k


def test_a_foreign_body_in_the_space_is_refused():
    world = World(BASE, 3, 'pymunk')
    physics = world._physics
    physics.space.add(pymunk.Body(body_type=pymunk.Body.STATIC))
    with pytest.raises(RuntimeError, match='not each robot once'):
        pymunk_engine.batch_slots(physics.space, physics.bodies, physics.goal_body)
