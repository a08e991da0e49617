"""The reactive controller as the engines see it: a (d, 2) table of normalised wheel speeds.

Eq. 2: row I holds (v_l,I, v_r,I) for sensor reading I. The controller package owns presets,
genomes and files; here only the shape and range are checked.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError


def as_table(controller, sensor_states: int) -> np.ndarray:
    """Flat (vl0, vr0, vl1, vr1, ...) or (d, 2) -> float64 (6, 2) table, rows past d zero."""
    values = np.asarray(getattr(controller, 'values', controller), dtype=float).reshape(-1)
    if values.size != 2 * sensor_states:
        raise ConfigError(f'controller has {values.size} values; a {sensor_states}-state sensor '
                          f'needs {2 * sensor_states}')
    bad = [(k, float(v)) for k, v in enumerate(values) if not math.isfinite(v) or abs(v) > 1.0]
    if bad:
        raise ConfigError(f'controller value {bad[0][0]} = {bad[0][1]!r} is outside [-1, 1]')
    table = np.zeros((6, 2))
    table[:sensor_states] = values.reshape(sensor_states, 2)
    return table


def as_tables(controllers, sensor_states: int, count: int) -> np.ndarray:
    """One controller for all `count` trials, or one per trial: float64 (count, 6, 2)."""
    arr = np.asarray(getattr(controllers, 'values', controllers), dtype=float)
    if arr.ndim == 2 and arr.shape[0] == count and arr.shape[1] == 2 * sensor_states:
        return np.stack([as_table(row, sensor_states) for row in arr])
    return np.repeat(as_table(arr, sensor_states)[None], count, axis=0)
