"""Hand-built scenes for the core tests."""
from __future__ import annotations

import math

import numpy as np

from shepherd_sim import kernels
from shepherd_sim.config import ScenarioConfig


def scene(m, n, **kw):
    """Build a hand-checkable scenario and its kernel parameters.

    No noise of any kind, a thin ray from the centre and Eqs. 3-4 exactly as printed
    (all agents, fy to the left), unless a test asks otherwise.
    """
    kw.setdefault('wheel_noise', 0.0)
    kw.setdefault('sensor_half_angle', 0.0)
    kw.setdefault('sensor_origin', 'centre')
    kw.setdefault('sheep_turn_sign', 1.0)
    kw.setdefault('sheep_sheep_range', math.inf)
    kw.setdefault('sheep_shepherd_range', math.inf)
    kw.setdefault('sheep_fear_overrides', False)
    scn = ScenarioConfig(n_shepherds=m, n_sheep=n).replace(**kw)
    return scn, kernels.kernel_params(scn)


def reading(P, pos, theta, i=0, goal=(0.0, 0.0), tick=0, key=1):
    gx, gy = goal
    theta = np.asarray(theta, float)
    cs = np.column_stack([np.cos(theta), np.sin(theta)])
    return kernels.sense(i, np.asarray(pos, float), cs, gx, gy, np.uint64(key), tick, P)


def far():
    """Return a position far away from everything, behind the observer."""
    return (-50.0, -60.0)


def deg(a):
    return math.radians(a)
