"""Candidate evaluation: genomes -> controllers (Eq. 5) -> trials on an engine (or a cluster)."""
from __future__ import annotations

import numpy as np

from shepherd_controller.policy import params_from_genome
from shepherd_sim.engines import make_engine


class EngineEvaluator:
    """`evaluate(genomes (G, 2d), seeds (G, N)) -> (mean F (G,), mean success (G,))`."""

    def __init__(self, scenario, engine='fast', jobs: int | None = None):
        """`engine`: a name for make_engine, or an engine object (a ClusterEngine)."""
        self.scenario = scenario
        self.engine = make_engine(engine, jobs) if isinstance(engine, str) else engine

    def stop(self) -> None:
        """Make waiting calls return early (engines that wait for remote work)."""
        if hasattr(self.engine, 'stop'):
            self.engine.stop()

    def __call__(self, genomes, seeds, per_trial: bool = False):
        genomes = np.atleast_2d(np.asarray(genomes, dtype=float))
        seeds = np.asarray(seeds, dtype=np.int64)
        G, N = seeds.shape
        controllers = np.array([params_from_genome(g).values for g in genomes])
        res = self.engine.run(self.scenario, np.repeat(controllers, N, axis=0), seeds.reshape(-1))
        fit = res.fitness.reshape(G, N)
        succ = res.success.reshape(G, N)
        if per_trial:
            return fit, succ
        return fit.mean(axis=1), succ.mean(axis=1)
