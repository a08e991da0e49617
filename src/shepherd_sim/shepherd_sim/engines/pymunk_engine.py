"""The reference engine: Chipmunk rigid bodies through pymunk, control layer from kernels.py.

Robots are dynamic discs with infinite moment, zero friction and zero elasticity. Every
physics step their velocity is set from the wheels (as Enki does), so contact impulses never
persist; overlaps are removed by Chipmunk's position bias. The goal is a static (or, when it
moves, kinematic) disc when `goal_solid` is set.
"""
from __future__ import annotations

import math

import pymunk

from .world_engine import WorldEngine
from .. import kernels

# Fraction of an overlap that Chipmunk leaves after one second; 1e-60 removes ~75% per 0.01 s.
COLLISION_BIAS = 1e-60
COLLISION_SLOP = 1e-5   # m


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

    def advance_tick(self, pos, theta, cmd, key, tick, S):
        """Advance one control tick: same contract as kernels.advance_tick, Chipmunk contacts."""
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


class PymunkEngine(WorldEngine):
    name = 'pymunk'
