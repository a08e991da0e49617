"""The options of a figure, parsed once at the command boundary into a frozen dataclass.

`commands/figure.py` and `commands/report.py` turn the argparse Namespace into the figure
module's `Options` (a subclass of `FigureOptions`) with `options_for(module, args)`; below
the command only these dataclasses travel. A module without its own `Options` gets one
made from its parser's options. The engine is a plain string, checked against
`shepherd_sim.engines.ENGINES`, so a new engine needs no change here.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any, ClassVar

from shepherd_sim.errors import ConfigError

from ...distributed.cluster import ClusterOptions
from ...scenario_args import ScenarioOptions


def engines() -> tuple[str, ...]:
    from shepherd_sim.engines import ENGINES
    return tuple(ENGINES)


def add_engine_argument(parser, help_text: str = 'simulation engine') -> None:
    parser.add_argument('--engine', choices=engines(), default='fast',
                        help=f'{help_text} (default: fast)')


def check_engine(name: str) -> str:
    if name not in engines():
        raise ConfigError(f'--engine={name!r} is not allowed; choose one of: '
                          f'{", ".join(engines())}')
    return name


class Runtime:
    """What a figure run connects to once and reuses: the cluster engine of --cluster."""

    def __init__(self):
        self.cluster_engine = None


@dataclass(frozen=True)
class FigureOptions:
    """The options every simulated figure shares (common.add_common_arguments)."""

    DESTS: ClassVar[dict[str, str]] = {}     # field -> the parser's dest, where they differ

    figure: str = ''
    quick: bool = False
    out: Path | None = None
    cache: Path | None = None
    trials: int | None = None
    seed: int = 1
    jobs: int | None = None
    engine: str = 'fast'
    progress: bool = True
    controller: Any = None                   # --controller: a spec (a tuple for Fig. 7)
    default_trials: tuple[int, int] = (1, 1)    # (paper scale, --quick)
    default_controller: str | None = None
    scenario: ScenarioOptions = field(default_factory=ScenarioOptions)
    cluster: ClusterOptions = field(default_factory=ClusterOptions)
    runtime: Runtime = field(default_factory=Runtime, compare=False, repr=False)

    @classmethod
    def from_args(cls, args) -> 'FigureOptions':
        """Read the Namespace of the figure's parser; every field is an option's dest."""
        values = {}
        for f in fields(cls):
            if f.name == 'scenario':
                values[f.name] = ScenarioOptions.from_args(args)
            elif f.name == 'cluster':
                values[f.name] = ClusterOptions.from_args(args)
            elif f.name == 'runtime':
                continue
            elif f.name == 'progress':
                values[f.name] = not getattr(args, 'no_progress', False)
            elif f.name == 'default_trials':
                values[f.name] = tuple(getattr(args, '_trials', (1, 1)))
            elif f.name == 'default_controller':
                values[f.name] = getattr(args, '_controller', None)
            elif f.name == 'figure':
                values[f.name] = getattr(args, 'figure', None) or ''
            elif hasattr(args, cls.DESTS.get(f.name, f.name)):
                values[f.name] = _frozen(getattr(args, cls.DESTS.get(f.name, f.name)))
        for name in ('out', 'cache'):
            if values.get(name) is not None:
                values[name] = Path(values[name])
        if 'engine' in values:
            check_engine(values['engine'])
        return cls(**values)


def _frozen(value):
    return tuple(value) if isinstance(value, list) else value


def options_for(module, args):
    """Parse a figure's Namespace into the module's Options (made from args without one).

    Without `Options` every entry of the Namespace becomes a frozen field beside the shared
    ones, so a module that reads its own options from it (`X.from_args(opts)`) still can.
    """
    cls = getattr(module, 'Options', None)
    if cls is None:
        known = {f.name for f in fields(FigureOptions)}
        extra = [k for k in vars(args) if k not in known]
        cls = make_dataclass('Options', [(k, Any, field(default=None)) for k in extra],
                             bases=(FigureOptions,), frozen=True)
    return cls.from_args(args)
