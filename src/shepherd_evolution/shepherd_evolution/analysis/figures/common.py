"""Options and helpers shared by the figure modules (not a figure itself)."""
from __future__ import annotations

import csv
import math
from pathlib import Path
import time

from shepherd_sim.errors import ConfigError

from .options import FigureOptions
from .paths import data_dir, figures_dir
from ...scenario_args import add_scenario_arguments, scenario_from_args

EXTENDED = 'extended'      # preset name of the evolved 6-state controller (Figs. 7b, 8)


def add_common_arguments(parser, *, trials: int, quick_trials: int, controller: str | None,
                         scenario: bool = True):
    """Add the run arguments (add_run_arguments), --controller, the scenario's and the cluster's.

    The cluster options are --cluster, --task-cpus and --chunk.
    """
    add_run_arguments(parser, trials=trials, quick_trials=quick_trials, out=figures_dir(),
                      quick_help=f'small, fast version ({quick_trials} trials per point and '
                                 'coarser grids unless given)')
    if controller is not None:
        parser.add_argument('--controller', default=None, metavar='NAME|FILE',
                            help=f'preset name or controller YAML file (default: {controller})')
    if scenario:
        add_scenario_arguments(parser)
    from ...distributed.cluster import add_cluster_arguments
    add_cluster_arguments(parser)
    parser.set_defaults(_trials=(trials, quick_trials), _controller=controller)


def add_run_arguments(parser, *, trials: int, quick_trials: int, out: Path,
                      quick_help: str | None = None) -> None:
    """Add --quick, --out, --cache, --trials, --seed, --jobs, --engine and --no-progress."""
    from .options import add_engine_argument
    parser.add_argument('--quick', action='store_true',
                        help=quick_help or f'{quick_trials} trials per point unless --trials '
                                           'is given')
    parser.add_argument('--out', metavar='DIR', default=None,
                        help=f'output folder (default: {out})')
    parser.add_argument('--cache', metavar='DIR', default=None,
                        help='folder of the cached simulation results (default: OUT/data)')
    parser.add_argument('--trials', type=int, default=None,
                        help=f'trials per point (default: {trials}; --quick: {quick_trials})')
    parser.add_argument('--seed', type=int, default=1,
                        help='base seed; every point uses the same trial seeds (default: 1)')
    parser.add_argument('--jobs', type=int, default=None,
                        help='threads (fast) or processes (pymunk, enki); default: all cores')
    add_engine_argument(parser)
    parser.add_argument('--no-progress', action='store_true', help='hide the progress bar')


def count_trials(default: tuple[int, int], trials: int | None, quick: bool,
                 jobs: int | None) -> int:
    """Trials per point: --trials, else the (full, quick) default; --jobs checked too."""
    full, quick_trials = default
    n = trials if trials is not None else (quick_trials if quick else full)
    if n < 1:
        raise ConfigError(f'--trials={n} must be >= 1')
    if jobs is not None and jobs < 1:
        raise ConfigError(f'--jobs={jobs} must be >= 1')
    return n


def trials(opts: FigureOptions) -> int:
    return count_trials(opts.default_trials, opts.trials, opts.quick, opts.jobs)


def controller(opts: FigureOptions, spec: str | None = None):
    """Load the controller of `spec`, else of --controller, else the figure's default."""
    from shepherd_controller.presets import load_controller, preset_names
    given = opts.controller if isinstance(opts.controller, str) else None
    name = spec or given or opts.default_controller
    if name == EXTENDED and EXTENDED not in preset_names():
        raise ConfigError(f'the {EXTENDED!r} 6-state preset is not shipped yet; pass '
                          '--controller FILE.yaml with a 6-state controller')
    return load_controller(name)


def has_extended() -> bool:
    from shepherd_controller.presets import preset_names
    return EXTENDED in preset_names()


def forbid(opts: FigureOptions, figure: str, options: tuple[str, ...]) -> None:
    """Reject scenario options that the figure sweeps itself."""
    for opt in options:
        if getattr(opts.scenario, opt.lstrip('-').replace('-', '_'), None) is not None:
            raise ConfigError(f'figure {figure} sets {opt} itself; leave it out')


def scenario(opts: FigureOptions, sensor_states: int | None):
    return scenario_from_args(opts.scenario, sensor_states=sensor_states)


def out_dir(opts: FigureOptions) -> Path:
    out = opts.out or figures_dir()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f'cannot create output folder {str(out)!r}: {exc.strerror}') from None
    return out


def cache_dir(opts: FigureOptions) -> Path:
    if opts.cache:
        try:
            opts.cache.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f'cannot create cache folder {str(opts.cache)!r}: '
                              f'{exc.strerror}') from None
        return opts.cache
    return data_dir(out_dir(opts))


def engine(opts: FigureOptions):
    """Return the ClusterEngine of --cluster (connected once per command), or None."""
    from ...distributed.cluster import check_options, cluster_engine
    if opts.cluster.address is None:
        check_options(opts.cluster)
        return None
    if opts.runtime.cluster_engine is None:
        opts.runtime.cluster_engine = cluster_engine(opts.cluster, opts.engine)
    return opts.runtime.cluster_engine


def sweep(opts: FigureOptions, name: str, n_trials: int):
    """Make a Sweep with the trial seeds of --seed, shared by every cell."""
    from shepherd_sim.seeding import trial_seeds
    from ..sweep import Sweep
    return Sweep(name, cache_dir(opts), seeds=trial_seeds(opts.seed, n_trials),
                 engine_name=opts.engine, jobs=opts.jobs, engine=engine(opts),
                 progress=opts.progress)


def write_csv(path, rows: list[dict], columns: list[str] | None = None) -> None:
    """Rows of dicts as CSV; floats with 6 significant digits."""
    if columns is None:
        columns = list(rows[0]) if rows else []
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow([_fmt(row.get(c, '')) for c in columns])


def read_csv(path) -> list[dict]:
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _fmt(v):
    if isinstance(v, float):
        return 'nan' if math.isnan(v) else f'{v:.6g}'
    return v


def grid(text: str | None, default, kind=float, name='--grid'):
    """Parse a comma-separated list option; None gives the default."""
    if text is None:
        return tuple(default)
    try:
        vals = tuple(kind(x) for x in text.split(',') if x.strip())
    except ValueError:
        raise ConfigError(f'{name}={text!r} must be a comma-separated list of numbers') from None
    if not vals:
        raise ConfigError(f'{name} is empty')
    return vals


def done(path, started: float, extra: str = '') -> None:
    """Print where a figure went and how long it took (and, on a cluster, where it ran)."""
    print(f'wrote {path}{" " + extra if extra else ""} ({time.perf_counter() - started:.1f} s)')


def cluster_summary(opts) -> None:
    """Print the final line of a figure run with --cluster: trials per node, wall time."""
    runtime = getattr(opts, 'runtime', None)
    eng = runtime.cluster_engine if runtime is not None else None
    if eng is not None and eng.stats.total:
        print(eng.summary())
