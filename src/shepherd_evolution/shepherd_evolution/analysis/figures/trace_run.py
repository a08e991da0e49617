"""Options shared by the traced measurements (scaling_mechanism, noise_deadline).

`add_trace_arguments` declares them; `TraceRunOptions.from_args` parses them once at the
command boundary; below that only the frozen options travel.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

from shepherd_sim.errors import ConfigError

from .paths import figures_dir


def add_trace_arguments(parser, *, trials: int, quick_trials: int, deadlines: str,
                        frame_seconds: float, out: str):
    """Add the run arguments (common.add_run_arguments), --controller and --deadlines, ...

    ... and --frame-seconds.
    """
    from .common import add_run_arguments
    add_run_arguments(parser, trials=trials, quick_trials=quick_trials, out=figures_dir() / out)
    parser.add_argument('--controller', default='table1', metavar='NAME|FILE',
                        help='preset name or controller YAML file (default: table1)')
    parser.add_argument('--deadlines', default=deadlines, metavar='S1,S2,...',
                        help='deadlines (s) at which success is counted; a trial lasts the '
                             f'longest (default: {deadlines})')
    parser.add_argument('--frame-seconds', type=float, default=frame_seconds, metavar='S',
                        help='interval of the traced frames, s; a deadline must be a '
                             f'multiple of it (default: {frame_seconds:g})')
    parser.set_defaults(_trace_trials=(trials, quick_trials), _trace_out=out)


def number_list(text: str, name: str, kind=float) -> tuple:
    """Parse a comma-separated list of numbers; a bad or empty list is a one-line error."""
    try:
        values = tuple(kind(x) for x in str(text).split(',') if x.strip())
    except ValueError:
        raise ConfigError(f'{name}={text!r} must be a comma-separated list of numbers') \
            from None
    if not values:
        raise ConfigError(f'{name} is empty')
    return values


@dataclass(frozen=True)
class TraceRunOptions:
    """Where and how a traced measurement runs; parsed once from the command line."""

    out: Path
    cache: Path
    trials: int
    seed: int
    jobs: int | None
    engine: str
    progress: bool
    controller: str
    deadlines: tuple[float, ...]
    frame_seconds: float

    @classmethod
    def from_args(cls, args) -> 'TraceRunOptions':
        from .common import count_trials
        from .options import check_engine
        trials = count_trials(args._trace_trials, args.trials, args.quick, args.jobs)
        check_engine(args.engine)
        if not (args.frame_seconds > 0 and math.isfinite(args.frame_seconds)):
            raise ConfigError(f'--frame-seconds={args.frame_seconds} must be > 0')
        deadlines = tuple(sorted(set(number_list(args.deadlines, '--deadlines'))))
        for d in deadlines:
            k = d / args.frame_seconds
            if not d > 0 or abs(k - round(k)) > 1e-9:
                raise ConfigError(f'--deadlines: {d:g} must be > 0 and a multiple of '
                                  f'--frame-seconds={args.frame_seconds:g}')
        out = Path(args.out) if args.out else figures_dir() / args._trace_out
        cache = Path(args.cache) if args.cache else out / 'data'
        for what, d in (('output', out), ('cache', cache)):
            try:
                d.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f'cannot create {what} folder {str(d)!r}: {exc.strerror}') \
                    from None
        return cls(out=out, cache=cache, trials=trials, seed=args.seed, jobs=args.jobs,
                   engine=args.engine, progress=not args.no_progress,
                   controller=args.controller, deadlines=deadlines,
                   frame_seconds=float(args.frame_seconds))

    @property
    def duration(self) -> float:
        """Trial length: the longest deadline."""
        return max(self.deadlines)

    def frame_every(self, scn) -> int:
        """Ticks between traced frames."""
        return max(1, int(round(self.frame_seconds / scn.world.control_period)))

    def sweep(self, name: str):
        """Make a TraceSweep with the trial seeds of --seed, shared by every cell."""
        from shepherd_sim.seeding import trial_seeds
        from ..traces import TraceSweep
        return TraceSweep(name, self.cache, seeds=trial_seeds(self.seed, self.trials),
                          engine_name=self.engine, jobs=self.jobs, progress=self.progress)

    def load_controller(self):
        """Load the controller of --controller (a table controller)."""
        from shepherd_controller.presets import load_controller
        from shepherd_sim.kinds import is_kind
        ctrl = load_controller(self.controller)
        if is_kind(ctrl):
            raise ConfigError(f'--controller={self.controller!r} is a computing kind; this '
                              'measurement needs a table controller')
        return ctrl
