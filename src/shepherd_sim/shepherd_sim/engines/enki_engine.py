"""The paper's simulator: Enki owns bodies, wheels and collisions; our core owns the rest.

Every control tick the controllers answer the shepherds' readings and the sheep's Eqs. 3-4
(kernels.wheel_commands) give their wheel speeds; Enki then runs `substeps` calls of
World::step(dt): its DifferentialWheeled moves each e-puck along its mid-step heading,
collisions are Enki's, and by default its wheel noise is Enki's own, a uniform factor in
[1 - a, 1 + a] per wheel per physics step from its generator, seeded per trial from our seed.
The new speeds move the robots from the tick's first physics step, as those of an Enki
controller that runs in the robots' control step (enki_shim.cpp, Puck).

Sensing (`world.enki_sensing`):
* `camera`: every shepherd carries an Enki CircularCam at the sensor's origin (the front edge,
  as the e-puck's camera, or the centre) and height 2.2 cm, with half field of view
  `sensor_half_angle` and CAMERA_PIXELS pixels at the cone's edges. Enki draws a disc on every
  pixel its angular span reaches (floor/ceil of its span), so both pixels show the object with
  the nearest centre in the cone; the reading is that pixel's colour (COLOURS, within
  COLOUR_TOLERANCE per channel). The 6-state sensor's goal bit is a second pass of the same
  camera that draws the goal alone: the goal is seen through robots, and a robot behind the
  goal is hidden by it (Eq. 8).
* `geometry`: our line-of-sight code (kernels.sense_all) on Enki's poses.
"""
from __future__ import annotations

import math

from numba import njit
import numpy as np

from . import enki_library
from .world_engine import WorldEngine
from .. import kernels, paper
from ..errors import ConfigError

# Version of this engine's digits beyond Enki and the binding (their hashes are in
# engine_version): bump it with every change here that alters a trial's result.
ENKI_ENGINE_VERSION = 1
CM = 100.0                   # Enki's lengths are cm
EPUCK_HEIGHT = 4.7           # cm, enki/robots/e-puck/EPuck.cpp: setCylindric(3.7, 4.7, 152)
EPUCK_MASS = 152.0           # g, same line
CAMERA_HEIGHT = 2.2          # cm, the e-puck's camera: camera(this, Vector(3.7, 0), 2.2, ...)
GOAL_HEIGHT = EPUCK_HEIGHT   # cm; the paper gives none, and any height above the camera is seen
CAMERA_PIXELS = 2
# Reference colours: Enki's e-puck green (EPuck.cpp), red sheep, the blue goal, and the
# background, World()'s grey (the camera's image starts as the world's colour).
COLOURS = ((paper.NOTHING, (0.5, 0.5, 0.5)), (paper.SHEEP, (1.0, 0.0, 0.0)),
           (paper.SHEPHERD, (0.0, 0.7, 0.0)), (paper.GOAL, (0.0, 0.0, 1.0)))
COLOUR_TOLERANCE = 0.05
REFERENCE_COLOURS = np.array([(k, *rgb) for k, rgb in COLOURS], dtype=np.float64)
STREAM_ENKI = np.uint64(3)   # our random stream that seeds Enki's generator
SENSINGS = ('camera', 'geometry')
WHEEL_NOISES = ('enki', 'model')


def check_model(scn) -> None:
    """Refuse, in one line, every model key that Enki cannot honour."""
    w = scn.world
    if w.collisions != 'enki':
        raise ConfigError(f'world.collisions={w.collisions!r}: engine enki always collides '
                          "its bodies; use 'enki' or another engine")
    if w.collision_iterations != 1:
        raise ConfigError(f'world.collision_iterations={w.collision_iterations}: engine enki '
                          'resolves contacts once per step as Enki does; use 1')
    if w.integrator != 'midpoint':
        raise ConfigError(f'world.integrator={w.integrator!r}: Enki moves along the mid-step '
                          "heading; use 'midpoint' or another engine")
    if w.enki_wheel_noise == 'enki' and w.wheel_noise_model != 'per_control':
        raise ConfigError(f'world.wheel_noise_model={w.wheel_noise_model!r} chooses our own '
                          "wheel noise: set world.enki_wheel_noise='model' (Enki's own noise, "
                          'the default, is drawn every physics step)')
    if w.enki_sensing == 'camera':
        if w.sensor_depth != 'centre':
            raise ConfigError(f"world.sensor_depth={w.sensor_depth!r}: Enki's camera draws "
                              "the nearest centre; use 'centre' or world.enki_sensing='geometry'")
        if w.sensor_half_angle <= 0.0:
            raise ConfigError("world.sensor_half_angle=0 (a ray): Enki's camera needs a field "
                              "of view > 0; use world.enki_sensing='geometry' for a ray")


def enki_seed(key) -> int:
    """Seed of Enki's generator for the trial with noise key `key`."""
    return int(kernels.stream_key(np.uint64(key), STREAM_ENKI))


@njit(cache=True)
def _wheel_speeds(pos, cs, cmd, key, counter, own_noise, P, S, out):
    """Wheel speeds for Enki (cm/s): Eq. 2 and Eqs. 3-4, with our noise if own_noise."""
    kernels.wheel_commands(pos, cs, cmd, P, S.nominal)
    if own_noise:
        kernels.noisy_wheels(S.nominal, key, counter, P, S.wheels)
        src = S.wheels
    else:
        src = S.nominal
    for i in range(P.m + P.n):
        out[i, 0] = src[i, 0] * 100.0
        out[i, 1] = src[i, 1] * 100.0


@njit(cache=True)
def _take_poses(poses, pos, theta, cs, t, P):
    """Copy Enki's poses (cm, rad) into pos (m), theta (continuous) and cs; return f(t)."""
    for i in range(P.m + P.n):
        pos[i, 0] = poses[i, 0] / 100.0
        pos[i, 1] = poses[i, 1] / 100.0
        a = poses[i, 2]
        d = a - theta[i]
        theta[i] += d - 2.0 * math.pi * math.floor(d / (2.0 * math.pi) + 0.5)
        cs[i, 0] = math.cos(a)
        cs[i, 1] = math.sin(a)
    gx, gy = kernels.goal_at(t, P)
    return kernels.flock_cost(pos, gx, gy, P)


@njit(cache=True)
def _classify(rgb, refs, tol):
    """Classify one pixel colour by refs (rows: class, r, g, b); -1 if none matches."""
    for j in range(refs.shape[0]):
        if abs(rgb[0] - refs[j, 1]) <= tol and abs(rgb[1] - refs[j, 2]) <= tol \
                and abs(rgb[2] - refs[j, 3]) <= tol:
            return int(refs[j, 0])
    return -1


@njit(cache=True)
def _camera_readings(rgb, depth2, goal_depth2, refs, tol, key, tick, P, out):
    """Compute readings I from the cameras (m, px, 3), (m, px) and goal pass; -1: bad colour."""
    big = 1e300
    for i in range(P.m):
        k = 0
        for p in range(depth2.shape[1]):
            if depth2[i, p] < depth2[i, k]:
                k = p
        cls = _classify(rgb[i, k], refs, tol)
        if cls < 0:
            out[i] = -1
            continue
        z = depth2[i, k]
        depth = math.sqrt(z) / 100.0 if z < big else math.inf
        dg = math.inf
        if P.states == 6:
            zg = goal_depth2[i, 0]
            for p in range(1, goal_depth2.shape[1]):
                zg = min(zg, goal_depth2[i, p])
            if zg < big:
                dg = math.sqrt(zg) / 100.0
        kind = 0
        best = math.inf
        if cls == 3:
            dg = depth
        elif cls != 0:
            kind = cls
            best = depth
        out[i] = kernels.reading_of(kind, best, dg, i, key, tick, P)


class EnkiPhysics:
    """One Enki world (shepherd's binding) for one trial; World steps it tick by tick."""

    def __init__(self, scn, P, pos, theta, key):
        check_model(scn)
        self.lib = enki_library.library()
        self.P = P
        w = scn.world
        N = P.m + P.n
        self.camera = w.enki_sensing == 'camera'
        self.own_noise = w.enki_wheel_noise == 'model'
        self.per_substep = (self.own_noise and P.noise_per_step == 1) or \
            (P.goal_solid == 1 and P.goal_motion != kernels.GOAL_STATIC)
        pose = np.ascontiguousarray(np.column_stack([pos * CM, theta]), dtype=np.float64)
        vmax = max(P.vmax_shepherd, P.vmax_sheep) * CM       # Enki clamps after its noise
        robot = np.array([P.r * CM, EPUCK_HEIGHT, EPUCK_MASS, P.axle * CM, vmax,
                          0.0 if self.own_noise else P.wheel_noise])
        gx, gy = kernels.goal_at(0.0, P)
        goal = np.array([gx * CM, gy * CM, P.goal_radius * CM, GOAL_HEIGHT])
        cam = np.array([P.origin_offset * CM, CAMERA_HEIGHT, P.half_angle, CAMERA_PIXELS])
        self._scene = self.lib.shepherd_enki_create(
            P.m, P.n, enki_library.pointer(pose), enki_library.pointer(robot),
            enki_library.pointer(goal), int(P.goal_solid), enki_library.pointer(cam),
            enki_seed(key))
        self._speeds = np.zeros((N, 2))
        self._poses = np.zeros((N, 3))
        self._rgb = np.zeros((P.m, CAMERA_PIXELS, 3))
        self._depth2 = np.zeros((P.m, CAMERA_PIXELS))
        self._goal_rgb = np.zeros((P.m, CAMERA_PIXELS, 3))
        self._goal_depth2 = np.zeros((P.m, CAMERA_PIXELS))
        self._ptr = {k: enki_library.pointer(getattr(self, k)) for k in (
            '_speeds', '_poses', '_rgb', '_depth2', '_goal_rgb', '_goal_depth2')}

    def __del__(self):
        scene, self._scene = getattr(self, '_scene', None), None
        if scene:
            self.lib.shepherd_enki_destroy(scene)

    def advance_tick(self, pos, theta, cmd, key, tick, S):
        """Advance one control tick: the contract of kernels.advance_tick, Enki's physics."""
        P, lib, scene = self.P, self.lib, self._scene
        if not self.per_substep:
            _wheel_speeds(pos, S.cs, cmd, key, tick, self.own_noise, P, S, self._speeds)
            lib.shepherd_enki_set_speeds(scene, self._ptr['_speeds'], P.dt)
            lib.shepherd_enki_step(scene, P.dt, P.substeps, 1)
        else:
            own_per_step = self.own_noise and P.noise_per_step == 1
            moving_goal = P.goal_solid == 1 and P.goal_motion != kernels.GOAL_STATIC
            for sub in range(P.substeps):
                if sub == 0 or own_per_step:
                    counter = tick * P.substeps + sub if P.noise_per_step == 1 else tick
                    _wheel_speeds(pos, S.cs, cmd, key, counter, self.own_noise, P, S,
                                  self._speeds)
                    lib.shepherd_enki_set_speeds(scene, self._ptr['_speeds'], P.dt)
                if moving_goal:
                    gx, gy = kernels.goal_at(tick * P.period + (sub + 1) * P.dt, P)
                    lib.shepherd_enki_set_goal(scene, gx * CM, gy * CM)
                last = sub == P.substeps - 1
                lib.shepherd_enki_step(scene, P.dt, 1, int(last or own_per_step))
        lib.shepherd_enki_poses(scene, self._ptr['_poses'])
        return _take_poses(self._poses, pos, theta, S.cs, (tick + 1) * P.period, P)

    def sense(self, pos, cs, tick, key, out) -> None:
        """Write the readings I of every shepherd at tick `tick` (camera or geometry, noise on)."""
        P = self.P
        if not self.camera:
            kernels.sense_all(pos, cs, tick, key, P, out)
            return
        lib, scene = self.lib, self._scene
        if P.goal_motion != kernels.GOAL_STATIC:
            gx, gy = kernels.goal_at(tick * P.period, P)
            lib.shepherd_enki_set_goal(scene, gx * CM, gy * CM)
        lib.shepherd_enki_cameras(scene, 0, self._ptr['_rgb'], self._ptr['_depth2'])
        if P.states == 6:
            lib.shepherd_enki_cameras(scene, 1, self._ptr['_goal_rgb'],
                                      self._ptr['_goal_depth2'])
        _camera_readings(self._rgb, self._depth2, self._goal_depth2, REFERENCE_COLOURS,
                         COLOUR_TOLERANCE, key, tick, P, out)
        bad = np.flatnonzero(out[:P.m] < 0)
        if bad.size:
            i = int(bad[0])
            raise RuntimeError(f'Enki camera of shepherd {i} shows colour '
                               f'{tuple(self._rgb[i, 0])}, which is none of {COLOURS}')


class EnkiEngine(WorldEngine):
    name = 'enki'

    def check(self, scn) -> None:
        check_model(scn)
