"""Evolution settings of the paper (Optimization Method, Results), one frozen dataclass."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from shepherd_sim import paper
from shepherd_sim.config import (coerce_fields, load_yaml, param, plain, ScenarioConfig,
                                 validate_fields)
from shepherd_sim.engines import ENGINES
from shepherd_sim.errors import ConfigError


@dataclass(frozen=True)
class EvolutionConfig:
    """CMA-ES with the paper's settings; `scenario` is the world every trial runs in."""

    popsize: int = param(paper.LAMBDA, '', 'lambda, candidates per generation', lo=2, hi=10000)
    sigma0: float = param(paper.SIGMA0, '', 'initial step size sigma^(0); m^(0) = 0', lo=0,
                          lo_open=True)
    generations: int = param(paper.GENERATIONS, '', 'generations per evolution', lo=1, hi=100000)
    trials: int = param(paper.TRIALS, '', 'N, trials per candidate', lo=1, hi=100000)
    runs: int = param(paper.RUNS, '', 'independent evolutions', lo=1, hi=10000)
    post_trials: int = param(paper.POST_TRIALS, '', 'post-evaluation trials per final best',
                             lo=0, hi=100000)
    seed: int = param(1, '', 'base seed of the whole experiment', lo=0, hi=2 ** 63 - 1)
    shared_starts: bool = param(True, '', 'all candidates of a generation share the same N '
                                'start configurations')
    engine: str = param('fast', '', 'simulation engine', choices=ENGINES)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)

    def __post_init__(self):
        validate_fields(self, '')

    @property
    def genes(self) -> int:
        """2d: two wheel speeds per sensor state (Eq. 2)."""
        return 2 * self.scenario.sensor_states

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name != 'scenario'}
        d['scenario'] = self.scenario.to_dict()
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> 'EvolutionConfig':
        data = dict(data or {})
        scn = data.pop('scenario', None)
        if scn is not None and not isinstance(scn, Mapping):
            raise ConfigError(f'scenario: expected a mapping, got {scn!r}')
        return cls(scenario=ScenarioConfig.from_dict(scn), **coerce_fields(cls, data))

    def to_yaml(self) -> str:
        import yaml
        return yaml.safe_dump(plain(self.to_dict()), sort_keys=False)

    @classmethod
    def from_yaml(cls, path: str | Path) -> 'EvolutionConfig':
        data = load_yaml(path, 'evolution config')
        if data is not None and not isinstance(data, Mapping):
            raise ConfigError(f'{path}: expected a mapping of evolution keys')
        return cls.from_dict(data)
