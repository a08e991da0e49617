"""A whole experiment of the paper: `runs` evolutions, post-evaluation, selection.

ROS-free; both `shepherd evolve` and `evolution_node` drive it. The run directory::

    DIR/config.yaml          resolved EvolutionConfig (what --resume reads back)
    DIR/meta.json            seed, git hash, package versions, machine, start/end times
    DIR/run_XX/log.jsonl     one GenerationRecord per generation
    DIR/run_XX/checkpoint.pkl  CMA-ES state after the last finished generation
    DIR/run_XX/final.yaml    best candidate of the last generation (controller file)
    DIR/post_evaluation.csv  every run's final best on the same post_trials new trials
    DIR/best.yaml            the selected controller (controller_node / shepherd evaluate)
    DIR/recordings/gen_XXX.mcap  (evolution_node with record_every > 0)
"""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timezone
import json
import os
from pathlib import Path
import platform
import socket
import subprocess
import sys
import threading
import time
from typing import Callable, Mapping

from shepherd_controller.policy import params_from_genome
from shepherd_controller.presets import write_controller
from shepherd_sim.config import load_yaml
from shepherd_sim.errors import ConfigError, ShepherdError

from .config import EvolutionConfig
from .evolve import evolve_run, GenerationRecord, load_checkpoint, post_evaluate, RunResult

CONFIG_FILE = 'config.yaml'
META_FILE = 'meta.json'

# A small experiment that runs in seconds: the smoke test of the whole pipeline.
QUICK = {'runs': 2, 'generations': 3, 'trials': 10, 'popsize': 6, 'post_trials': 10,
         'scenario': {'n_shepherds': 4, 'n_sheep': 8, 'duration': 60.0}}

PACKAGES = ('numpy', 'numba', 'cma', 'pymunk', 'mcap', 'pyyaml', 'tqdm', 'shepherd_sim',
            'shepherd_controller', 'shepherd_evolution')


def run_dir(out: Path, run: int) -> Path:
    return Path(out) / f'run_{run:02d}'


def merge(base: dict, over: Mapping) -> dict:
    """Deep merge of config dictionaries (nested scenario and world)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def load_config_dict(path) -> dict:
    """Raw config mapping of a YAML file: EvolutionConfig keys, or a ROS parameter file.

    A ROS parameter file (``evolution_node: ros__parameters: ...``) is unwrapped and its
    node-only keys (config_file, out_dir, evaluator, ...) are dropped.
    """
    p = Path(path)
    data = load_yaml(p, 'config file')
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(f'{p}: expected a mapping of evolution keys')
    for value in data.values():
        if isinstance(value, Mapping) and 'ros__parameters' in value:
            from .node_params import NODE_ONLY
            params = dict(value['ros__parameters'] or {})
            return {k: v for k, v in params.items() if k not in NODE_ONLY}
    return dict(data)


def git_revision() -> dict:
    here = Path(__file__).resolve().parent
    root = os.environ.get('SHEPHERD_ROOT') or str(here)

    def git(*args):
        try:
            r = subprocess.run(['git', '-C', root, *args], capture_output=True, text=True,
                               timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return r.stdout.strip() if r.returncode == 0 else None
    rev = git('rev-parse', 'HEAD')
    status = git('status', '--porcelain', '--untracked-files=no')
    return {'commit': rev, 'dirty': bool(status) if status is not None else None}


def package_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    out = {'python': platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def machine() -> dict:
    return {'hostname': socket.gethostname(), 'platform': platform.platform(),
            'machine': platform.machine(), 'processor': platform.processor(),
            'cpu_count': os.cpu_count()}


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec='seconds')


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix('.tmp')
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + '\n')
    os.replace(tmp, path)


def saved_config(out: Path) -> EvolutionConfig | None:
    p = Path(out) / CONFIG_FILE
    return EvolutionConfig.from_yaml(p) if p.exists() else None


def prepare(out, cfg: EvolutionConfig, *, resume: bool = False, extra: dict | None = None
            ) -> EvolutionConfig:
    """Create (or reopen with `resume`) the run directory; returns the config to run.

    A non-empty directory is never overwritten without `resume`. On resume the saved
    config is used, and a different requested config is an error.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ShepherdError(f'{str(out)!r} exists and is not a directory')
    nonempty = out.is_dir() and any(out.iterdir())
    saved = saved_config(out) if nonempty else None
    if nonempty and not resume:
        raise ShepherdError(f'{str(out)!r} is not empty; use --resume to continue it or choose '
                            'another --out')
    if nonempty and saved is None:
        raise ShepherdError(f'cannot resume {str(out)!r}: it has no {CONFIG_FILE}')
    if saved is not None:
        if saved.to_dict() != cfg.to_dict():
            diff = _first_difference(saved.to_dict(), cfg.to_dict())
            raise ShepherdError(f'cannot resume {str(out)!r} with a different config ({diff}); '
                                'resume without config options')
        meta = json.loads((out / META_FILE).read_text()) if (out / META_FILE).exists() else {}
        meta.setdefault('resumed', []).append({'time': _now(), 'argv': sys.argv,
                                               'git': git_revision()})
        meta['end_time'] = None
        _write_json(out / META_FILE, meta)
        return saved
    out.mkdir(parents=True, exist_ok=True)
    (out / CONFIG_FILE).write_text(cfg.to_yaml())
    meta = {'seed': cfg.seed, 'start_time': _now(), 'end_time': None, 'argv': sys.argv,
            'git': git_revision(), 'versions': package_versions(), 'machine': machine()}
    meta.update(extra or {})
    _write_json(out / META_FILE, meta)
    return cfg


def _first_difference(a: dict, b: dict, prefix: str = '') -> str:
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            d = _first_difference(va, vb, f'{prefix}{k}.')
            if d:
                return d
        elif va != vb:
            return f'{prefix}{k}: saved {va!r}, requested {vb!r}'
    return ''


def completed_generations(out, cfg: EvolutionConfig) -> int:
    """Count the generations already finished over all runs (progress bars on resume)."""
    done = 0
    for run in range(cfg.runs):
        ck = load_checkpoint(run_dir(out, run)) if run_dir(out, run).exists() else None
        done += len(ck['records']) if ck else 0
    return done


def _concurrent_runs(cfg, out, evaluate, resume, progress) -> list[RunResult]:
    """Every run in its own thread; the first failure (or Ctrl-C) stops the others."""
    from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
    stop = threading.Event()
    lock = threading.Lock()

    def report(rec):
        if progress is not None:
            with lock:
                progress(rec)

    pool = ThreadPoolExecutor(max_workers=cfg.runs, thread_name_prefix='run')
    futures = [pool.submit(evolve_run, cfg, run, evaluate, run_dir(out, run), resume=resume,
                           progress=report, stop=stop) for run in range(cfg.runs)]
    try:
        wait(futures, return_when=FIRST_EXCEPTION)
        failed = [f for f in futures if f.done() and f.exception() is not None]
        if failed:
            raise failed[0].exception()
        return [f.result() for f in futures]
    except BaseException:
        stop.set()
        if hasattr(evaluate, 'stop'):
            evaluate.stop()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@dataclass
class ExperimentResult:
    results: list            # RunResult per run
    post: list               # PostEvaluation per run ([] when post_trials == 0)
    best: int                # index of the selected run
    seconds: float


def run_experiment(cfg: EvolutionConfig, out, evaluate, *, resume: bool = False,
                   progress: Callable[[GenerationRecord], None] | None = None,
                   concurrent: bool = False) -> ExperimentResult:
    """All runs (each resumable), then post-evaluation and DIR/best.yaml.

    `prepare` must have been called. `progress` sees every new GenerationRecord; an
    exception it raises stops the experiment with every finished generation saved.
    `concurrent`: one thread (one CMA-ES driver) per run, all calling `evaluate` at once
    (a cluster evaluator); the results are those of the serial order.
    """
    out = Path(out)
    t0 = time.perf_counter()
    if concurrent and cfg.runs > 1:
        results = _concurrent_runs(cfg, out, evaluate, resume, progress)
    else:
        results = [evolve_run(cfg, run, evaluate, run_dir(out, run), resume=resume,
                              progress=progress) for run in range(cfg.runs)]
    if cfg.post_trials > 0:
        post, best = post_evaluate(cfg, results, evaluate, out)
    else:
        post = []
        best = min(range(len(results)), key=lambda i: results[i].final_fitness)
        chosen = results[best]
        write_controller(params_from_genome(chosen.final_genome, name='evolved'),
                         out / 'best.yaml', fitness=chosen.final_fitness,
                         source=f'run {chosen.run} of {out.name}: best final fitness '
                                '(no post-evaluation)')
    seconds = time.perf_counter() - t0
    meta_path = out / META_FILE
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    meta['end_time'] = _now()
    meta['selected_run'] = results[best].run
    meta.setdefault('seconds', 0.0)
    meta['seconds'] = float(meta['seconds']) + seconds
    _write_json(meta_path, meta)
    return ExperimentResult(results, post, best, seconds)
