"""The reference engine: Chipmunk rigid bodies through pymunk, control layer from kernels.py.

Robots are dynamic discs with infinite moment, zero friction and zero elasticity. Every
physics step their velocity is set from the wheels (as Enki does), so contact impulses never
persist; overlaps are removed by Chipmunk's position bias. The goal is a static (or, when it
moves, kinematic) disc when `goal_solid` is set.

A tick is two numba calls and, per physics step, one batch write of all velocities
(`pymunk.batch`) and `Space.step`: the wheels do not depend on positions within a tick, so
every step's velocities and headings are planned when the tick starts, and positions are
read once when it ends.
"""
from __future__ import annotations

import math

from numba import njit
import numpy as np
import pymunk
from pymunk import batch

from .world_engine import WorldEngine
from .. import kernels

# Fraction of an overlap that Chipmunk leaves after one second; 1e-60 removes ~75% per 0.01 s.
COLLISION_BIAS = 1e-60
COLLISION_SLOP = 1e-5   # m
VELOCITIES = batch.BodyFields.VELOCITY | batch.BodyFields.ANGULAR_VELOCITY   # vx, vy, omega


class PymunkPhysics:
    """Chipmunk space holding one world's robots (and the goal when it is solid)."""

    def __init__(self, P, pos, theta):
        self.P = P
        self.space = pymunk.Space()
        self.space.collision_bias = COLLISION_BIAS
        self.space.collision_slop = COLLISION_SLOP
        self.bodies = []
        for i in range(P.m + P.n):
            body = pymunk.Body(1.0, math.inf)
            body.position = float(pos[i, 0]), float(pos[i, 1])
            body.angle = float(theta[i])
            shape = pymunk.Circle(body, P.r)
            shape.elasticity = 0.0
            shape.friction = 0.0
            if P.collisions == 0:
                shape.filter = pymunk.ShapeFilter(group=1)    # robots pass through each other
            self.space.add(body, shape)
            self.bodies.append(body)
        self.goal_body = None
        if P.goal_solid:
            kind = pymunk.Body.STATIC if P.goal_motion == kernels.GOAL_STATIC \
                else pymunk.Body.KINEMATIC
            self.goal_body = pymunk.Body(body_type=kind)
            self.goal_body.position = kernels.goal_at(0.0, P)
            shape = pymunk.Circle(self.goal_body, P.goal_radius)
            shape.elasticity = 0.0
            shape.friction = 0.0
            self.space.add(self.goal_body, shape)
        self.slot = batch_slots(self.space, self.bodies, self.goal_body)
        # every physics step's (vx, vy, omega) per body in the batch API's order; the goal's
        # row stays zero unless it moves
        self.records = np.zeros((P.substeps, len(self.slot), 3))
        self.step_buffers = []
        for sub in range(P.substeps):
            buf = batch.Buffer()
            buf.set_float_buf(self.records[sub].reshape(-1))
            self.step_buffers.append(buf)
        self.goal_targets = np.zeros((P.substeps, 2))
        self.goal_row = int(np.flatnonzero(self.slot == P.m + P.n)[0]) if P.goal_solid else -1
        self.positions = batch.Buffer()

    def advance_tick(self, pos, theta, cmd, key, tick, S):
        """Advance one control tick: same contract as kernels.advance_tick, Chipmunk contacts."""
        P = self.P
        plan_tick(pos, theta, cmd, key, tick, P, S, self.slot, self.records, self.goal_targets)
        space, step, dt = self.space, self.space.step, P.dt
        moving_goal = self.goal_body is not None and P.goal_motion != kernels.GOAL_STATIC
        for sub, buf in enumerate(self.step_buffers):
            if moving_goal:
                x0, y0 = self.goal_body.position
                x1, y1 = self.goal_targets[sub].tolist()
                self.records[sub, self.goal_row, 0] = (x1 - x0) / dt
                self.records[sub, self.goal_row, 1] = (y1 - y0) / dt
            batch.set_space_bodies(space, VELOCITIES, buf)
            step(dt)
        self.positions.clear()
        batch.get_space_bodies(space, batch.BodyFields.POSITION, self.positions)
        return finish_tick(np.frombuffer(self.positions.float_buf()), self.slot, pos, tick, P)


def batch_slots(space, bodies, goal_body):
    """Per body in `pymunk.batch`'s order (Chipmunk's iteration): robot index, or N for the goal.

    Chipmunk lists dynamic and kinematic bodies in the order added, then static ones.
    """
    index = {body.id: i for i, body in enumerate(bodies)}
    if goal_body is not None:
        index[goal_body.id] = len(bodies)
    ids = batch.Buffer()
    batch.get_space_bodies(space, batch.BodyFields.BODY_ID, ids)
    slot = np.array([index.get(i, -1) for i in memoryview(ids.int_buf()).cast('P')], np.int64)
    if not np.array_equal(np.sort(slot), np.arange(len(index))):
        raise RuntimeError(f'pymunk.batch lists bodies {slot.tolist()}, not each robot once')
    return slot


@njit(cache=True)
def plan_tick(pos, theta, cmd, key, tick, P, S, slot, records, goal_targets):
    """Wheel speeds for tick `tick`, then every physics step's velocities (records, batch order).

    Turns theta and S.cs through the whole tick (Chipmunk never reads a robot's angle) and
    gives the goal's position at the end of each step (goal_targets).
    """
    N = P.m + P.n
    kernels.wheel_commands(pos, S.cs, cmd, P, S.nominal)
    if P.noise_per_step == 0:
        kernels.noisy_wheels(S.nominal, key, tick, P, S.wheels)
        kernels.prepare_motion(S.wheels, S.cs, P, S.motion)
    for sub in range(P.substeps):
        if P.noise_per_step == 1:
            kernels.noisy_wheels(S.nominal, key, tick * P.substeps + sub, P, S.wheels)
            kernels.prepare_motion(S.wheels, S.cs, P, S.motion)
        kernels.step_velocities(S.motion, P, S.vel)
        kernels.turn(theta, S.cs, S.motion, P)
        for k in range(slot.size):
            i = slot[k]
            if i < N:
                records[sub, k, 0] = S.vel[i, 0]
                records[sub, k, 1] = S.vel[i, 1]
                records[sub, k, 2] = S.vel[i, 2]
        gx, gy = kernels.goal_at(tick * P.period + (sub + 1) * P.dt, P)
        goal_targets[sub, 0] = gx
        goal_targets[sub, 1] = gy


@njit(cache=True)
def finish_tick(xy, slot, pos, tick, P):
    """Copy the robots' positions (x, y per body in batch order) into pos; return f(tick + 1)."""
    N = P.m + P.n
    for k in range(slot.size):
        i = slot[k]
        if i < N:
            pos[i, 0] = xy[2 * k]
            pos[i, 1] = xy[2 * k + 1]
    gx, gy = kernels.goal_at((tick + 1) * P.period, P)
    return kernels.flock_cost(pos, gx, gy, P)


class PymunkEngine(WorldEngine):
    name = 'pymunk'
