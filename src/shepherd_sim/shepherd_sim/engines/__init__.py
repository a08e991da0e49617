"""Simulation engines behind one interface: `make_engine(name)`.

`fast` runs whole batches of trials in a numba kernel, one world per thread; `pymunk` is the
rigid-body reference built on Chipmunk; `enki` is the paper's simulator (enki_engine.py). All
share our controllers and sheep (kernels.py); pymunk differs from fast only in contact physics,
Enki also in its bodies, wheels, wheel noise and camera.
"""
from __future__ import annotations

from ..errors import ConfigError

ENGINES = ('fast', 'pymunk', 'enki')


def engine_version(name: str) -> str:
    """Identify the code that produces an engine's digits; part of every cache fingerprint.

    `kernels.ENGINE_VERSION` (shared control layer and the fast engine's contacts), plus
    pymunk's version for the Chipmunk engine, Enki's package and library and our binding of it
    for Enki.
    """
    from .. import kernels
    if name == 'fast':
        return f'fast-{kernels.ENGINE_VERSION}'
    if name == 'pymunk':
        import pymunk
        return f'pymunk-{kernels.ENGINE_VERSION}-{pymunk.version}'
    if name == 'enki':
        from . import enki_library
        from .enki_engine import ENKI_ENGINE_VERSION
        return (f'enki-{kernels.ENGINE_VERSION}.{ENKI_ENGINE_VERSION}-'
                f'{enki_library.enki_version()}-{enki_library.binding_version()}')
    raise ConfigError(f'engine={name!r} is not allowed; choose one of: {", ".join(ENGINES)}')


def check_scenario(name: str, scn) -> None:
    """Refuse, in one line, a scenario that engine `name` cannot run (before any trial)."""
    if name == 'enki':
        from .enki_engine import check_model
        check_model(scn)


def make_engine(name: str = 'fast', jobs: int | None = None):
    if name == 'fast':
        from .fast import FastEngine
        return FastEngine(jobs)
    if name == 'pymunk':
        from .pymunk_engine import PymunkEngine
        return PymunkEngine(jobs)
    if name == 'enki':
        from . import enki_library
        from .enki_engine import EnkiEngine
        enki_library.library()      # Enki missing: one line now, not in every worker
        return EnkiEngine(jobs)
    raise ConfigError(f'engine={name!r} is not allowed; choose one of: {", ".join(ENGINES)}')
