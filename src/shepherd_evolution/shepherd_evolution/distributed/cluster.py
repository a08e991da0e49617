"""Connecting to a Ray cluster: the --cluster option, address checks and one-line errors.

ADDRESS is one of

- ``auto``: an existing cluster (RAY_ADDRESS, else the one `ray start` began on this machine);
- ``ray://HOST:PORT``: a cluster's Ray Client server (`ray start --head` listens on 10001);
- ``local``: a private Ray instance on this machine, bound to 127.0.0.1, stopped at exit.

Ray is imported here, lazily, and only when a command is given --cluster.
"""
from __future__ import annotations

from dataclasses import dataclass
import os
import re
import socket
import sys
import threading
import time

from shepherd_sim.errors import ConfigError, ShepherdError

ADDRESSES = ('auto', 'ray://HOST:PORT', 'local')
CLIENT = re.compile(r'^ray://(?P<host>\[[^\]]+\]|[^:/\s]+):(?P<port>\d{1,5})$')
# Loopback only for the private instance (Ray otherwise binds the machine's public address).
LOOPBACK = '127.0.0.1'
CONNECT_TIMEOUT = 3.0     # s, TCP check of a ray:// address before Ray's own (slow) retries


class ClusterError(ShepherdError):
    """The cluster cannot be used: unreachable, wrong version, bad address."""


def add_cluster_arguments(parser) -> None:
    """--cluster, --task-cpus and --chunk (shared by every command that simulates)."""
    g = parser.add_argument_group('cluster (Ray)')
    g.add_argument('--cluster', metavar='ADDRESS', default=None,
                   help='run the trials as Ray tasks: auto (an existing cluster), '
                        'ray://HOST:PORT (Ray Client) or local (a private instance on this '
                        'machine); default: in-process')
    g.add_argument('--task-cpus', type=int, default=None, metavar='C',
                   help='CPUs of one Ray task = its numba threads (default: 1)')
    g.add_argument('--runtime-env', default=None, metavar='JSON|FILE',
                   help='Ray runtime_env of the tasks: JSON text or a .json/.yaml file, e.g. '
                        'py_modules and pip to ship the workspace (docs/CLUSTER.md)')
    g.add_argument('--chunk', type=int, default=None, metavar='TRIALS',
                   help='trials per Ray task (default: about 16 tasks per CPU of the cluster, '
                        '2 to 32 trials per CPU)')


def parse_address(text: str) -> str:
    """Return the address when it is one of ADDRESSES; else raise a ConfigError."""
    address = (text or '').strip()
    if address in ('auto', 'local'):
        return address
    m = CLIENT.match(address)
    if m and 1 <= int(m['port']) <= 65535:
        return address
    raise ConfigError(f'--cluster {text!r} is not allowed; use one of: {", ".join(ADDRESSES)}')


@dataclass(frozen=True)
class ClusterOptions:
    """The cluster options of a command, parsed once at the command boundary."""

    address: str | None = None        # --cluster
    task_cpus: int | None = None
    chunk: int | None = None
    runtime_env: str | None = None    # JSON text or a .json/.yaml file
    jobs: int | None = None           # the in-process --jobs, refused with an address

    @classmethod
    def from_args(cls, args) -> 'ClusterOptions':
        return cls(getattr(args, 'cluster', None), getattr(args, 'task_cpus', None),
                   getattr(args, 'chunk', None), getattr(args, 'runtime_env', None),
                   getattr(args, 'jobs', None))

    def argv(self) -> list[str]:
        """Return the options as command-line arguments (a report passes them on)."""
        out = []
        for opt, value in (('cluster', self.address), ('task-cpus', self.task_cpus),
                           ('chunk', self.chunk), ('runtime-env', self.runtime_env)):
            if value is not None:
                out += [f'--{opt}', str(value)]
        return out


def check_options(opts: ClusterOptions) -> None:
    """Reject cluster-only options without --cluster, and in-process options with it."""
    if opts.address is None:
        for opt in ('task_cpus', 'chunk', 'runtime_env'):
            if getattr(opts, opt) is not None:
                raise ConfigError(f'--{opt.replace("_", "-")} needs --cluster ADDRESS')
        return
    runtime_env(opts.runtime_env)
    parse_address(opts.address)
    if opts.jobs is not None:
        raise ConfigError('--jobs sets in-process threads; with --cluster use --task-cpus')
    for opt in ('task_cpus', 'chunk'):
        v = getattr(opts, opt)
        if v is not None and v < 1:
            raise ConfigError(f'--{opt.replace("_", "-")}={v} must be >= 1')


def runtime_env(text: str | None) -> dict | None:
    """Parse --runtime-env: JSON text or a .json/.yaml file holding one mapping."""
    if text is None:
        return None
    import json
    from pathlib import Path
    path = Path(text)
    if not text.lstrip().startswith('{') and path.suffix.lower() in ('.json', '.yaml', '.yml'):
        from shepherd_sim.config import load_yaml
        data = load_yaml(path, '--runtime-env file')      # YAML reads JSON too
    else:
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise ConfigError(f'--runtime-env {text!r} is neither a JSON object nor a .json/'
                              f'.yaml file ({_one_line(exc)})') from None
    if not isinstance(data, dict):
        raise ConfigError(f'--runtime-env {text!r} must be a mapping (e.g. {{"pip": [...]}})')
    return data


def _reachable(host: str, port: int) -> str | None:
    """None when a TCP connection to host:port opens, else the reason."""
    try:
        with socket.create_connection((host.strip('[]'), port), timeout=CONNECT_TIMEOUT):
            return None
    except OSError as exc:
        return exc.strerror or type(exc).__name__


def _one_line(exc) -> str:
    return ' '.join(str(exc).split())


def connect(address: str, *, num_cpus: int | None = None, temp_dir: str | None = None,
            env: dict | None = None):
    """Join (or start, for ``local``) the cluster; returns the ray module.

    Already connected (a report running several figures, a test fixture): reuse it.
    """
    address = parse_address(address)
    if address == 'local':
        # Must be set before ray is imported: every process of the instance binds loopback.
        os.environ.setdefault('RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER', '0')
    import ray

    from .auth import check_token
    if address == 'auto':
        gcs = _check_auto(ray)
        if gcs is not None:
            check_token(address, gcs, client=False)
    m = CLIENT.match(address)
    if m:
        why = _reachable(m['host'], int(m['port']))
        if why is not None:
            raise ClusterError(f'--cluster {address}: cannot reach the Ray Client server ({why}); '
                               'is `ray start --head` running there, with port '
                               f'{m["port"]} open?')
        check_token(address, f'{m["host"]}:{m["port"]}', client=True)
    if ray.is_initialized():
        return ray
    _one_line_cluster_errors()
    kwargs = {'include_dashboard': False, 'log_to_driver': False,
              'configure_logging': True, 'logging_level': 'warning'}
    if address == 'local':
        # Ray lowers its workers' priority (nice 15) for the sake of its own daemons; here the
        # tasks are the command's work, as the in-process engine's threads would be.
        kwargs.update(address='local', num_cpus=num_cpus, _node_ip_address=LOOPBACK,
                      _system_config={'worker_niceness': 0})
        if temp_dir:
            kwargs['_temp_dir'] = temp_dir
    else:
        kwargs = {'address': address, 'log_to_driver': False, 'logging_level': 'warning'}
    if env:
        kwargs['runtime_env'] = env
    try:
        ray.init(**kwargs)
    except (ConnectionError, RuntimeError, ValueError, TimeoutError, OSError) as exc:
        raise ClusterError(_describe(address, exc)) from None
    except Exception as exc:  # grpc and Ray Client errors have no common base class
        raise ClusterError(_describe(address, exc)) from None
    return ray


def _check_auto(ray) -> str | None:
    """Return the head's GCS address of `auto` (None: Ray will resolve it itself).

    Fail fast when it resolves to nothing or to a dead head (a stale address file of Ray's).
    """
    try:
        from ray._private.services import canonicalize_bootstrap_address_or_die
        where = canonicalize_bootstrap_address_or_die('auto')
    except ConnectionError:
        raise ClusterError('--cluster auto: no running Ray cluster found (start one with '
                           '`ray start --head`, or set RAY_ADDRESS)') from None
    except (ImportError, ValueError):
        return None         # let ray.init report it
    host, _, port = str(where).rpartition(':')
    if host and port.isdigit() and not str(where).startswith('ray://'):
        why = _reachable(host, int(port))
        if why is not None:
            raise ClusterError(f'--cluster auto: the Ray head at {where} is not reachable '
                               f'({why}); is the cluster still running?')
        return str(where)
    return None


REPEAT_SECONDS = 30.0     # the same cluster error again within this time is not printed


def cluster_error_line(data: dict) -> str:
    """Return one line for an error the cluster publishes to its drivers.

    Ray prints them in full: a dead node's is its raylet's last 20 log lines, sent by two
    of its processes.
    """
    text = str(data.get('error_message', ''))
    text = re.split(r'\s*(?:Last \d+ lines|The last \d+ lines|Possible reasons)', text)[0]
    text = ' '.join(text.split())
    kind = str(data.get('type', '') or 'error').replace('_', ' ')
    if len(text) > 160:
        text = text[:157] + '...'
    return f'shepherd: Ray cluster: {kind}: {text}' if text else f'shepherd: Ray cluster: {kind}'


def _one_line_cluster_errors() -> None:
    """Make the driver print each cluster error event as one line on stderr.

    `log_to_driver=False` stops the workers' output, but Ray's driver also runs
    `listen_error_messages` (ray/_private/worker.py), which prints every published error
    in full to stdout; ray.init starts it by that module-level name, so it is replaced here.
    """
    try:
        import ray._private.worker as ray_worker
        from ray._raylet import JobID
    except ImportError:
        return
    if getattr(ray_worker.listen_error_messages, 'shepherd', False):
        return
    original = ray_worker.listen_error_messages

    def listen(worker, threads_stopped: threading.Event):
        try:
            worker.gcs_error_subscriber.subscribe()
            expected = {worker.current_job_id.binary(), JobID.nil().binary()}
            seen: dict[str, float] = {}
            while not threads_stopped.is_set():
                _, data = worker.gcs_error_subscriber.poll()
                if data is None or (data.get('job_id') is not None
                                    and data['job_id'] not in expected):
                    continue
                line, now = cluster_error_line(data), time.monotonic()
                if now - seen.get(line, -REPEAT_SECONDS) >= REPEAT_SECONDS:
                    print(line, file=sys.stderr, flush=True)
                seen[line] = now
        except (OSError, ConnectionError, AttributeError):
            return
    listen.shepherd = True
    listen.original = original
    ray_worker.listen_error_messages = listen


def _describe(address: str, exc: Exception) -> str:
    text = _one_line(exc)
    m = re.search(r'cluster was started with: Ray: (\S+) Python: (\S+) This process on .*? '
                  r'was started with: Ray: (\S+) Python: (\S+)', text)
    if m:
        return (f'--cluster {address}: Ray/Python version mismatch: the cluster runs Ray '
                f'{m[1]} on Python {m[2]}, this machine Ray {m[3]} on Python {m[4]}; install '
                'the same versions on both (scripts/setup pins them)')
    if 'version' in text.lower() and 'mismatch' in text.lower():
        return f'--cluster {address}: Ray/Python version mismatch: {text}'
    if address == 'auto' and ('Could not find any running Ray instance' in text
                              or 'Could not read' in text):
        return ('--cluster auto: no running Ray cluster found (start one with `ray start '
                '--head`, or set RAY_ADDRESS)')
    return f'--cluster {address}: cannot connect: {text}'


def cluster_engine(opts: ClusterOptions, engine_name: str = 'fast', *, on_trials=None):
    """Connect to --cluster and return a ClusterEngine (workers warm), or None without it."""
    check_options(opts)
    if opts.address is None:
        return None
    connect(opts.address, env=runtime_env(opts.runtime_env))
    from .ray_evaluator import ClusterEngine
    return ClusterEngine(engine_name, task_cpus=opts.task_cpus, chunk=opts.chunk,
                         on_trials=on_trials)


def cluster_cpus(ray) -> int:
    """Count the CPUs of the alive nodes (at least 1)."""
    return max(1, int(ray.cluster_resources().get('CPU', 0)))


def node_count(ray) -> int:
    return sum(1 for n in ray.nodes() if n.get('Alive'))
