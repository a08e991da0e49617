"""Compile and cache the numba kernels of a single-world trial (what `sim_node` steps).

    python -m shepherd_sim.precompile

scripts/setup runs it beside `colcon build`, so that the first `shepherd run` loads the
kernels from NUMBA_CACHE_DIR instead of compiling them. Numba keys its cache on the
source file's path, so it must import this package from where the nodes import it
(build/shepherd_sim with --symlink-install). ROS-free: numpy and numba only.
"""
from __future__ import annotations

import sys
import time

import numpy as np


def precompile() -> list[str]:
    """Run one tick of the paper's scenario on every engine that a World steps here.

    Enki's too where Enki is installed (building shepherd's binding of it); return the
    engines compiled.
    """
    from .config import ScenarioConfig
    from .engines import enki_library
    from .errors import ConfigError
    from .world import World
    engines = ['fast']
    try:
        enki_library.library()
        engines.append('enki')
    except ConfigError:
        pass
    for engine in engines:
        world = World(ScenarioConfig(), 0, engine)
        world.readings()
        world.step(np.zeros((world.n_shepherds, 2)))
        world.outcome()
    return engines


def main() -> int:
    start = time.perf_counter()
    engines = precompile()
    print(f'numba kernels compiled in {time.perf_counter() - start:.1f} s '
          f'(engines {", ".join(engines)})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
