"""Initial conditions of Fig. 1: every robot uniform in the start disc, headings uniform."""
from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError

MAX_ATTEMPTS = 10000
# Rejection sampling places robots covering up to this fraction of the disc of radius
# start_radius + robot_radius (the area their bodies may take) in a few attempts per robot:
# random sequential adsorption jams at about 0.55; measured at 0.3, R / r from 0.01 to 40,
# 20 seeds each: at most 5.3 attempts per robot. The config refuses more (max_robots).
SPAWN_DENSITY = 0.3


def max_robots(start_radius: float, robot_radius: float) -> int:
    """Return how many robots of radius `robot_radius` the start disc takes (at least 1)."""
    return max(1, int(SPAWN_DENSITY * ((start_radius + robot_radius) / robot_radius) ** 2))


def start_centre(scn) -> tuple[float, float]:
    return (scn.goal_x + scn.start_distance * math.cos(scn.start_bearing),
            scn.goal_y + scn.start_distance * math.sin(scn.start_bearing))


def _draw_key(rng) -> int:
    return int(rng.integers(0, 2 ** 63 - 1, dtype=np.int64))


def noise_key(seed: int) -> int:
    """Return the noise key of trial `seed`, as `initial_state` draws it (`World.noise_key`)."""
    return _draw_key(np.random.default_rng(int(seed)))


def initial_state(scn, seed: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Return (noise key, pos (N, 2), theta (N,)) for one trial seed.

    Centres are uniform in the start disc, without overlaps (rejection sampling);
    shepherds come first, then sheep.
    """
    rng = np.random.default_rng(int(seed))
    key = _draw_key(rng)
    N = scn.n_agents
    r = scn.world.robot_radius
    cx, cy = start_centre(scn)
    R = scn.start_radius
    dmin2 = (2.0 * r) ** 2
    pos = np.empty((N, 2))
    placed = 0
    attempts = 0
    while placed < N:
        rho = R * math.sqrt(rng.random())
        phi = 2.0 * math.pi * rng.random()
        x, y = cx + rho * math.cos(phi), cy + rho * math.sin(phi)
        if placed and np.min((pos[:placed, 0] - x) ** 2 + (pos[:placed, 1] - y) ** 2) < dmin2:
            attempts += 1
            if attempts > MAX_ATTEMPTS * N:
                raise ConfigError(f'cannot place {N} robots of radius {r} m without overlap in a '
                                  f'start disc of radius {R} m; enlarge start_radius')
            continue
        pos[placed] = x, y
        placed += 1
    theta = rng.uniform(-math.pi, math.pi, N)
    return key, pos, theta


def initial_states(scn, seeds) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack `initial_state` over seeds: keys (W,), pos (W, N, 2), theta (W, N)."""
    W = len(seeds)
    keys = np.empty(W, np.uint64)
    pos = np.empty((W, scn.n_agents, 2))
    theta = np.empty((W, scn.n_agents))
    for w, s in enumerate(seeds):
        k, pos[w], theta[w] = initial_state(scn, s)
        keys[w] = k
    return keys, pos, theta
