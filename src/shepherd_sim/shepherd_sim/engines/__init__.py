"""Simulation engines behind one interface: `make_engine(name)`.

`fast` runs whole batches of trials in a numba kernel, one world per thread; `pymunk` is the
rigid-body reference built on Chipmunk. Both share the control layer of kernels.py, so they
differ only in contact physics.
"""
from __future__ import annotations

from ..errors import ConfigError

ENGINES = ('fast', 'pymunk')


def engine_version(name: str) -> str:
    """Identify the code that produces an engine's digits; part of every cache fingerprint.

    `kernels.ENGINE_VERSION` (shared control layer and the fast engine's contacts), plus
    pymunk's version for the Chipmunk engine.
    """
    from .. import kernels
    if name == 'fast':
        return f'fast-{kernels.ENGINE_VERSION}'
    if name == 'pymunk':
        import pymunk
        return f'pymunk-{kernels.ENGINE_VERSION}-{pymunk.version}'
    raise ConfigError(f'engine={name!r} is not allowed; choose one of: {", ".join(ENGINES)}')


def make_engine(name: str = 'fast', jobs: int | None = None):
    if name == 'fast':
        from .fast import FastEngine
        return FastEngine(jobs)
    if name == 'pymunk':
        from .pymunk_engine import PymunkEngine
        return PymunkEngine(jobs)
    raise ConfigError(f'engine={name!r} is not allowed; choose one of: {", ".join(ENGINES)}')
