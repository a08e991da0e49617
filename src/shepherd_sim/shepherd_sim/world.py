"""One world stepped a control tick at a time: what the sim node wraps.

A tick k: `readings()` gives every shepherd's line-of-sight reading I for tick k, the
controllers answer, `step(commands)` applies them for one control period. With the same
scenario, seed and commands, a `World` on engine `fast` reproduces `FastEngine.run`
bit for bit (both call the same kernels in the same order).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels, kinds
from .errors import ConfigError
from .spawn import initial_state


@dataclass(frozen=True)
class TrialOutcome:
    seed: int
    ticks: int
    sim_time: float
    fitness: float
    in_goal: int
    n_sheep: int

    @property
    def success(self) -> float:
        return self.in_goal / self.n_sheep


class World:
    """A single trial; `engine` is 'fast' (numba kinematics), 'pymunk' (Chipmunk) or 'enki'."""

    def __init__(self, scn, seed: int, engine: str = 'fast'):
        from .engines import ENGINES
        if engine not in ENGINES:
            raise ConfigError(f'engine={engine!r} is not allowed; choose one of: '
                              f'{", ".join(ENGINES)}')
        self.scenario = scn
        self.seed = int(seed)
        self.engine = engine
        self.P = kernels.kernel_params(scn)
        self.key, pos, theta = initial_state(scn, seed)
        self.key = np.uint64(self.key)
        self.pos = pos
        self.theta = theta
        self.tick = 0
        self.fitness = 0.0
        N = scn.n_agents
        self._readings = np.zeros(scn.n_shepherds, np.int64)
        self._readings_tick = -1
        self._scratch = kernels.make_scratch(N)
        kernels.headings(self.theta, self.P, self._scratch.cs)
        self._physics = None
        self._kind_work = None
        if engine == 'pymunk':
            from .engines.pymunk_engine import PymunkPhysics
            self._physics = PymunkPhysics(self.P, self.pos, self.theta)
        elif engine == 'enki':
            from .engines.enki_engine import EnkiPhysics
            self._physics = EnkiPhysics(scn, self.P, self.pos, self.theta, self.key)
        self._sense = getattr(self._physics, 'sense', None)

    @property
    def n_shepherds(self) -> int:
        return self.P.m

    @property
    def n_sheep(self) -> int:
        return self.P.n

    @property
    def ticks(self) -> int:
        return self.P.ticks

    @property
    def done(self) -> bool:
        return self.tick >= self.P.ticks

    @property
    def sim_time(self) -> float:
        return self.tick * self.P.period

    @property
    def goal(self) -> tuple[float, float]:
        return kernels.goal_at(self.sim_time, self.P)

    def heading_vectors(self) -> np.ndarray:
        """(N, 2) (cos, sin) of every heading, exactly as the sensor uses them (a copy)."""
        return self._scratch.cs.copy()

    def readings(self) -> np.ndarray:
        """Return the readings I of all shepherds (noise included; cached per tick)."""
        if self._readings_tick != self.tick:
            if self._sense is not None:
                self._sense(self.pos, self._scratch.cs, self.tick, self.key, self._readings)
            else:
                kernels.sense_all(self.pos, self._scratch.cs, self.tick, self.key, self.P,
                                  self._readings)
            self._readings_tick = self.tick
        return self._readings.copy()

    def step(self, commands) -> None:
        """Apply normalised wheel commands (m, 2) in [-1, 1] for one control period."""
        cmd = np.ascontiguousarray(commands, dtype=np.float64)
        if cmd.shape != (self.P.m, 2):
            raise ValueError(f'commands must have shape ({self.P.m}, 2), got {cmd.shape}')
        if self._physics is None:
            f = kernels.advance_tick(self.pos, self.theta, cmd, self.key, self.tick, self.P,
                                     self._scratch)
        else:
            f = self._physics.advance_tick(self.pos, self.theta, cmd, self.key, self.tick,
                                           self._scratch)
        self.tick += 1
        self.fitness += self.tick * f

    def in_goal(self) -> int:
        gx, gy = self.goal
        return int(kernels.sheep_in_goal(self.pos, gx, gy, self.P))

    def outcome(self) -> TrialOutcome:
        return TrialOutcome(seed=self.seed, ticks=self.tick, sim_time=self.sim_time,
                            fitness=self.fitness, in_goal=self.in_goal(), n_sheep=self.P.n)

    @property
    def noise_key(self) -> int:
        """Return the trial's noise key: it seeds every random stream (a dog's tracking too)."""
        return int(self.key)

    def kind_commands(self, controller) -> np.ndarray:
        """(m, 2) wheel commands of a computing kind (kinds.KindController) for this tick."""
        if self._kind_work is None:
            self._kind_work = (np.zeros((self.P.m + self.P.n, 2)), np.zeros((self.P.m, 2)))
        obs, cmd = self._kind_work
        gx, gy = self.goal
        params = np.asarray(controller.params, dtype=np.float64)
        kinds.commands(controller.code, self.pos, self.theta, gx, gy, self.tick, self.key,
                       self.P.m, params, obs, cmd)
        return cmd.copy()

    def run(self, controller) -> TrialOutcome:
        """Run to the end: the in-process reference loop.

        `controller`: a reactive (6, 2) table, or a computing kind (kinds.KindController).
        """
        if kinds.is_kind(controller):
            if controller.per_trial:
                raise ConfigError(f'{controller.kind}: one trial takes one parameter row')
            while not self.done:
                self.step(self.kind_commands(controller))
            return self.outcome()
        table = np.asarray(controller, dtype=np.float64)
        while not self.done:
            self.step(table[self.readings()])
        return self.outcome()
