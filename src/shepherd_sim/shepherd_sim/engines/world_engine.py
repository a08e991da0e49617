"""Engines whose trials are `World`s stepped tick by tick: pymunk and Enki.

Their physics hold the GIL (or a library's global state), so trials run in processes, one per
core; a trial's result depends only on its (scenario, controller, seed).
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import multiprocessing as mp
import os

import numpy as np

from ..controller_table import as_tables
from ..errors import ConfigError
from ..kinds import is_kind, KindController
from ..results import TrialResults


def _run_trial(args):
    """One trial; `policy` is a (6, 2) table or a computing kind (kinds.KindController)."""
    from ..world import World
    engine, scn, policy, seed, counts, frame_every = args
    world = World(scn, seed, engine=engine)
    T, N = world.ticks, scn.n_agents
    cnt = np.zeros((T, scn.sensor_states), np.int32) if counts else None
    frames = np.zeros((T // frame_every + 1, N, 3)) if frame_every else None
    while not world.done:
        k = world.tick
        if frames is not None and k % frame_every == 0:
            frames[k // frame_every] = np.column_stack([world.pos, world.theta])
        if is_kind(policy):
            world.step(world.kind_commands(policy))
            continue
        r = world.readings()
        if cnt is not None:
            np.add.at(cnt[k], r, 1)
        world.step(policy[r])
    if frames is not None and T % frame_every == 0:
        frames[T // frame_every] = np.column_stack([world.pos, world.theta])
    out = world.outcome()
    return out.fitness, out.in_goal, world.pos.copy(), world.theta.copy(), world.goal, cnt, frames


class WorldEngine:
    """Trials stepped by `World(engine=name)`, one process per core (`jobs`)."""

    name = ''

    def check(self, scn) -> None:
        """Refuse a scenario this engine cannot run (one-line ConfigError), before any worker."""

    def __init__(self, jobs: int | None = None):
        self.jobs = jobs or os.cpu_count() or 1
        self._pool = None

    def _workers(self) -> ProcessPoolExecutor:
        """Return the engine's worker processes, started once and kept for its later runs."""
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.jobs, mp_context=mp.get_context('spawn'))
        return self._pool

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(cancel_futures=True)

    def __del__(self):
        self.close()

    def run(self, scn, controller, seeds, *, counts: bool = False, frame_every: int = 0,
            chunk: int | None = None, progress=None) -> TrialResults:
        seeds = np.asarray(seeds, dtype=np.int64)
        self.check(scn)
        if is_kind(controller):
            if counts:
                raise ConfigError(f'counts (readings per tick, Fig. 4) need a table controller, '
                                  f'not {controller.kind}')
            rows = controller.rows(len(seeds))
            policies = [KindController(controller.kind, tuple(r), controller.name) for r in rows]
        else:
            policies = as_tables(controller, scn.sensor_states, len(seeds))
        tasks = [(self.name, scn, t, int(s), counts, frame_every) for t, s in zip(policies, seeds)]
        if self.jobs == 1 or len(tasks) == 1:
            outs = []
            for t in tasks:
                outs.append(_run_trial(t))
                if progress is not None:
                    progress(len(outs))
        else:
            outs = []
            for o in self._workers().map(_run_trial, tasks):
                outs.append(o)
                if progress is not None:
                    progress(len(outs))
        fit, ing, pos, th, goal, cnt, frames = zip(*outs)
        return TrialResults(
            seeds=seeds, fitness=np.array(fit), in_goal=np.array(ing, dtype=np.int64),
            n_shepherds=scn.n_shepherds, n_sheep=scn.n_sheep, final_pos=np.stack(pos),
            final_theta=np.stack(th), goal=np.array(goal),
            counts=np.stack(cnt) if counts else None,
            frames=np.stack(frames) if frame_every else None, frame_every=frame_every)
