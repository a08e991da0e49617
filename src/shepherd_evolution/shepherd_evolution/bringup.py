"""Bring up a shepherd node graph without `ros2 launch`: processes, discovery, the trial client.

`Bringup` starts the node executables (`sim_node`, `controller_node`, `controller_container`,
`shepherd record`) as child processes, each in its own process group, with its output in a
log file; `check()` turns a child that died into a one-line ShepherdError; `shutdown()` (also
on leaving the `with` block, whatever the reason) sends SIGINT to every group, waits, and
SIGKILLs what is left after the grace period, so no process outlives the bringup.

`SimClient` is the rclpy side: it waits until the graph is connected, resets the world, runs
steps through the `simulate_steps` action, and keeps the `world_state` messages it is asked
to keep. `shepherd run`, the ROS tests and the lockstep benchmark all use these two.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import tempfile
import time

from shepherd_sim.errors import ShepherdError

GRACE = 5.0        # s between SIGINT and SIGKILL at shutdown
RECORDER_NODE = 'shepherd_recorder'


# --- isolated domains ----------------------------------------------------------------

DOMAIN_LOCKS = Path(tempfile.gettempdir()) / 'shepherd-ros-domains'
DOMAIN_IDS = range(1, 101)   # 0 is the ROS default; above 101 collides with ephemeral ports


@contextlib.contextmanager
def claim_domain_ids(n: int, exclude=()):
    """Hold n free ROS domain ids (file locks in DOMAIN_LOCKS, as the tests take theirs).

    For graphs that must not see each other on one machine; the ids are free again when the
    block ends. ShepherdError when fewer than n are free.
    """
    DOMAIN_LOCKS.mkdir(exist_ok=True)
    held = []
    try:
        for domain_id in DOMAIN_IDS:
            if len(held) == n:
                break
            if domain_id in exclude:
                continue
            f = open(DOMAIN_LOCKS / f'{domain_id}.lock', 'w')
            try:
                import fcntl
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            held.append((domain_id, f))
        if len(held) < n:
            raise ShepherdError(f'only {len(held)} of {n} ROS domain ids are free '
                                f'({DOMAIN_LOCKS})')
        yield [domain_id for domain_id, _ in held]
    finally:
        for _, f in held:
            f.close()


# --- command lines -------------------------------------------------------------------

def node_executable_dirs() -> list[Path]:
    """Where `ros2 run` finds the shepherd packages' executables: <prefix>/lib/<package>."""
    try:
        from ament_index_python.packages import get_packages_with_prefixes
    except ImportError:
        return []
    return [Path(prefix) / 'lib' / package
            for package, prefix in sorted(get_packages_with_prefixes().items())
            if package.startswith('shepherd_') and (Path(prefix) / 'lib' / package).is_dir()]


def node_executable(name: str) -> str:
    """`name` on PATH (scripts/env.sh puts them there), else in a colcon workspace's lib dir."""
    found = shutil.which(name)
    if found is None:
        found = next((str(d / name) for d in node_executable_dirs()
                      if os.access(d / name, os.X_OK)), None)
    return found or name


def ros_value(value) -> str:
    """Format a Python value as the YAML text of `-p name:=value` (types preserved)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return '.inf' if value > 0 else '-.inf'
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a YAML double-quoted string
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(ros_value(v) for v in value) + ']'
    raise TypeError(f'cannot pass {value!r} as a ROS parameter')


def ros_args(namespace: str | None = None, params: dict | None = None,
             params_file: str | Path | None = None, remappings=()) -> list[str]:
    """Build `--ros-args [-r __ns:=NS] [-r A:=B ...] [--params-file F] [-p k:=v ...]`.

    [] if there is nothing to pass.
    """
    out = []
    if namespace:
        out += ['-r', f'__ns:={absolute(namespace)}']
    for source, target in remappings:
        out += ['-r', f'{source}:={target}']
    if params_file:
        out += ['--params-file', str(params_file)]
    for key, value in (params or {}).items():
        out += ['-p', f'{key}:={ros_value(value)}']
    return ['--ros-args'] + out if out else []


def absolute(namespace: str) -> str:
    """Return '/ns' for 'ns', '/ns/' or '/ns'; '' for the root."""
    ns = (namespace or '').strip('/')
    return '/' + ns if ns else ''


def topic(namespace: str, name: str) -> str:
    """Return the fully qualified name of a topic relative to namespace."""
    return f'{absolute(namespace)}/{name}'


def sim_command(namespace: str = '', params: dict | None = None,
                params_file: str | Path | None = None) -> list[str]:
    return ['sim_node'] + ros_args(namespace, params, params_file)


def controller_commands(processes: str, shepherds: int, namespace: str = '',
                        params: dict | None = None, sensing_params: dict | None = None
                        ) -> list[tuple[str, list[str]]]:
    """List (name, argv) of the controller processes: a container, or a node per shepherd.

    With `sensing_params` (camera sensing) every shepherd also gets a line_of_sight_node with
    those parameters: in the container, or as a process `shepherd_<i>_sensor`. The processes
    are shepherd_controller.graph's, which the launch files start too.
    """
    from shepherd_controller.graph import controller_processes
    return [(p.name, [p.executable, *p.arguments]
             + ros_args(p.namespace, p.parameters, remappings=p.remappings))
            for p in controller_processes(processes, shepherds, namespace, params,
                                          sensing_params)]


# --- processes ---------------------------------------------------------------------

class Child:
    """One started process: its name, command line, Popen and log file."""

    def __init__(self, name, argv, popen, log_path, ends=()):
        self.name, self.argv, self.popen, self.log_path = name, argv, popen, log_path
        self.stopped = False  # stopped on purpose (stop, kill): not a failure for check()
        self.ends = tuple(ends)  # exit codes with which it ends by itself: not for check()

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def signal(self, sig) -> None:
        """Signal the child's whole process group (no-op once the child is reaped)."""
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.popen.pid, sig)

    def tail(self, lines: int = 3) -> str:
        if self.log_path is None:
            return ''
        try:
            text = Path(self.log_path).read_text(errors='replace')
        except OSError:
            return ''
        kept = [ln.strip() for ln in text.splitlines() if ln.strip()]
        return ' | '.join(kept[-lines:])


class Bringup:
    """Child processes of one graph (see the module docstring). Use as a context manager."""

    def __init__(self, env: dict | None = None, log_dir: str | Path | None = None,
                 grace: float = GRACE, echo: bool = False):
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        self._tmp = None  # a log directory of our own, removed unless a child failed
        if log_dir is None:
            log_dir = self._tmp = tempfile.mkdtemp(prefix='shepherd-logs-')
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.grace = grace
        self.echo = echo   # children write to our stderr instead of log files
        self.children: dict[str, Child] = {}

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        # Keep the logs when something failed (a ShepherdError names them), not on Ctrl-C.
        self.shutdown(keep_logs=exc_type is not None and not issubclass(
            exc_type, (KeyboardInterrupt, SystemExit)))
        return False

    def start(self, name: str, argv: list[str], ends=()) -> Child:
        """Start argv as child `name` (which must not be running).

        `ends`: exit codes with which the child finishes its job by itself (`shepherd record
        --stop-on` once it has the trial), which check() does not take for a failure.
        """
        old = self.children.get(name)
        if old is not None and old.alive():
            raise ShepherdError(f'{name} is already running (pid {old.pid})')
        log_path = None if self.echo else self.log_dir / f'{name}.log'
        out = subprocess.DEVNULL
        try:
            if log_path is not None:
                out = open(log_path, 'ab')
            popen = subprocess.Popen([node_executable(argv[0]), *argv[1:]], env=self.env,
                                     stdin=subprocess.DEVNULL,
                                     stdout=None if self.echo else out,
                                     stderr=None if self.echo else subprocess.STDOUT,
                                     start_new_session=True)  # own process group
        except FileNotFoundError:
            raise ShepherdError(f'{argv[0]}: command not found (source scripts/env.sh, or run '
                                'scripts/setup)') from None
        finally:
            if log_path is not None and out is not subprocess.DEVNULL:
                out.close()
        child = Child(name, argv, popen, log_path, ends)
        self.children[name] = child
        return child

    def restart(self, name: str) -> Child:
        old = self.children[name]
        return self.start(name, old.argv, old.ends)

    def kill(self, name: str) -> int:
        """SIGKILL child `name` (a crash, for fault tests) and reap it."""
        child = self.children[name]
        child.stopped = True
        child.signal(signal.SIGKILL)
        return child.popen.wait()

    def stop(self, name: str, timeout: float | None = None) -> int:
        """Stop child `name` cleanly: SIGINT, then SIGKILL after the grace period."""
        self.children[name].stopped = True
        return self._stop([self.children[name]], self.grace if timeout is None else timeout)[0]

    def check(self, names=None) -> None:
        """Raise ShepherdError if a child (all, or those named) has exited unasked."""
        for child in self.children.values():
            if child.stopped or (names is not None and child.name not in names):
                continue
            rc = child.popen.poll()
            if rc is not None and rc not in child.ends:
                tail = child.tail()
                raise ShepherdError(f'{child.name} exited with code {rc}'
                                    + (f': {tail}' if tail else '')
                                    + (f' (log: {child.log_path})' if child.log_path else ''))

    def running(self) -> list[Child]:
        return [c for c in self.children.values() if c.alive()]

    def shutdown(self, keep_logs: bool = False) -> None:
        """Stop every child (SIGINT, wait, SIGKILL); safe to call twice."""
        try:
            self._stop(list(self.children.values()), self.grace)
        finally:
            if self._tmp is not None and not keep_logs:
                shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    @staticmethod
    def _stop(children, grace) -> list[int]:
        try:
            for child in children:
                if child.alive():
                    child.signal(signal.SIGINT)
            deadline = time.monotonic() + grace
            for child in children:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    child.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
        finally:  # also when a second Ctrl-C cuts the grace period short
            for child in children:
                if child.alive():
                    child.signal(signal.SIGKILL)
                    child.popen.wait()
        return [child.popen.returncode for child in children]


@contextlib.contextmanager
def exit_on_signals(signals=(signal.SIGTERM, signal.SIGHUP)):
    """Turn SIGTERM/SIGHUP into SystemExit(128 + signal) so `finally` cleanups run."""
    received = []

    def handler(signum, frame):
        received.append(signum)
        raise SystemExit(128 + signum)

    def interrupt(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt
    old = {}
    try:
        for sig in signals:
            old[sig] = signal.signal(sig, handler)
        old[signal.SIGINT] = signal.signal(signal.SIGINT, interrupt)
    except ValueError:  # not the main thread: leave the handlers alone
        pass
    try:
        yield
    except Exception:
        # Raised inside rclpy (a C extension), the signal's exception surfaces as another error.
        if received and received[0] == signal.SIGINT:
            raise KeyboardInterrupt from None
        if received:
            raise SystemExit(128 + received[0]) from None
        raise
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


# --- the client --------------------------------------------------------------------

class SimClient:
    """An rclpy node that drives the sim node in `namespace` (see the module docstring).

    `keep(tick) -> bool` selects the world_state messages stored in `states` (tick -> msg);
    the last one received is always in `last_state`. `check` is called while waiting (e.g.
    `Bringup.check`), so a dead child ends a wait at once.
    """

    def __init__(self, namespace: str = '', domain_id: int | None = None, keep=None,
                 check=None, name: str = 'shepherd_run'):
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from shepherd_msgs.action import SimulateSteps
        from shepherd_msgs.msg import TrialResult, WorldState
        from shepherd_msgs.srv import ResetWorld, StepWorld
        from shepherd_sim import conversions as conv
        from std_srvs.srv import SetBool

        self.namespace = absolute(namespace)
        self.context = rclpy.Context()
        init = {'signal_handler_options': SignalHandlerOptions.NO}
        if domain_id is not None:
            init['domain_id'] = int(domain_id)
        rclpy.init(args=[], context=self.context, **init)
        self.node = rclpy.create_node(name, namespace=self.namespace or None,
                                      context=self.context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.keep = keep or (lambda tick: False)
        self.check = check or (lambda: None)
        self.states = {}
        self.last_state = None
        self._seen = set()  # ticks of the world_state messages since the last reset
        self.results = []
        self._state_sub = self.node.create_subscription(WorldState, 'world_state',
                                                        self._on_state, conv.STATE_LIVE_QOS)
        self.node.create_subscription(TrialResult, 'trial_result', self.results.append,
                                      conv.LATCHED_QOS)
        self._reset = self.node.create_client(ResetWorld, 'reset_world')
        self._step = self.node.create_client(StepWorld, 'step_world')
        self._pause = self.node.create_client(SetBool, 'pause')
        self._simulate = ActionClient(self.node, SimulateSteps, 'simulate_steps')
        self._types = {'ResetWorld': ResetWorld, 'StepWorld': StepWorld, 'SetBool': SetBool,
                       'SimulateSteps': SimulateSteps}

    def _on_state(self, msg):
        self.last_state = msg
        self._seen.add(msg.tick)
        if self.keep(msg.tick):
            self.states[msg.tick] = msg

    def close(self) -> None:
        import rclpy
        for close in (self._simulate.destroy, self.executor.shutdown, self.node.destroy_node):
            with contextlib.suppress(Exception):
                close()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # waiting

    def spin_until(self, condition, timeout: float | None, what: str):
        """Spin until condition() is true; ShepherdError naming `what` on timeout."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            value = condition()
            if value:
                return value
            self.check()
            if deadline is not None and time.monotonic() > deadline:
                raise ShepherdError(f'timed out after {timeout:g} s waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def _call(self, client, request, timeout, what):
        self.spin_until(client.service_is_ready, timeout, f'the {what} service')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'the answer of {what}')
        return future.result()

    def missing(self, shepherds: int, recorder: bool = False, camera: bool = False
                ) -> list[str]:
        """List what the graph still lacks, by name (empty when connected).

        `camera`: the sim publishes images, and a line_of_sight_node per shepherd must read them.
        """
        from shepherd_sim.conversions import CAMERA_IMAGE, LINE_OF_SIGHT, robot_topic, WHEEL_CMD
        out = []
        for i in range(shepherds if camera else 0):
            if self.node.count_subscribers(topic(self.namespace,
                                                 robot_topic(i, CAMERA_IMAGE))) == 0:
                out.append(f'line_of_sight_node {i}')
        if not self._simulate.server_is_ready():
            out.append('simulate_steps')
        if not self._reset.service_is_ready():
            out.append('reset_world')
        if self._state_sub.get_publisher_count() == 0:
            out.append('world_state')
        for i in range(shepherds):
            if (self.node.count_publishers(topic(self.namespace, robot_topic(i, WHEEL_CMD))) == 0
                    or self.node.count_subscribers(
                        topic(self.namespace, robot_topic(i, LINE_OF_SIGHT))) == 0):
                out.append(f'controller {i}')
        if recorder:
            out += [f'recorder on {name}' for name in self.unrecorded(shepherds)]
            if not self._reports_progress():
                out.append('recorder progress')
        return out

    def _reports_progress(self) -> bool:
        """Tell whether the recorder publishes its progress and the sim listens to it."""
        from shepherd_sim.conversions import RECORDER_PROGRESS
        pubs = self.node.get_publishers_info_by_topic(RECORDER_PROGRESS)
        subs = self.node.get_subscriptions_info_by_topic(RECORDER_PROGRESS)
        return (any(i.node_name == RECORDER_NODE for i in pubs)
                and any(i.node_name == 'sim_node' for i in subs))

    def unrecorded(self, shepherds: int, clock_topic: str = '/clock') -> list[str]:
        """List the trial's topics the recorder has no subscription on with the publishers' QoS.

        Reliable, and transient local where the publishers offer it: then it also gets what
        was published before its subscription matched (their history).
        """
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

        from .recording.completeness import expected_counts
        out = []
        for name in expected_counts(self.namespace, shepherds, 0, clock_topic=clock_topic,
                                    publish_every=1):
            pubs = self.node.get_publishers_info_by_topic(name)
            subs = [i.qos_profile for i in self.node.get_subscriptions_info_by_topic(name)
                    if i.node_name == RECORDER_NODE]
            latched = bool(pubs) and all(
                i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in pubs)
            if not pubs or not any(
                    q.reliability == ReliabilityPolicy.RELIABLE
                    and (q.durability == DurabilityPolicy.TRANSIENT_LOCAL) == latched
                    for q in subs):
                out.append(name)
        return out

    def wait_ready(self, shepherds: int, timeout: float = 60.0, recorder: bool = False,
                   camera: bool = False):
        """Wait until the sim, its services and all m controllers are in the graph."""
        deadline = time.monotonic() + timeout
        while True:
            missing = self.missing(shepherds, recorder, camera)
            if not missing:
                return
            self.check()
            if time.monotonic() > deadline:
                shown = ', '.join(missing[:4]) + (' ...' if len(missing) > 4 else '')
                raise ShepherdError(f'the node graph did not come up within {timeout:g} s '
                                    f'(missing: {shown})')
            self.executor.spin_once(timeout_sec=0.1)

    # requests

    def reset(self, seed: int, timeout: float = 30.0, **fields):
        """reset_world with `seed`; the ResetWorld fields not given keep the sim's values."""
        req = self._types['ResetWorld'].Request(seed=int(seed))
        for key, value in fields.items():
            setattr(req, key, value)
        self._seen.clear()
        return self._call(self._reset, req, timeout, 'reset_world')

    def step(self, steps: int, timeout: float | None = 60.0):
        return self._call(self._step, self._types['StepWorld'].Request(steps=int(steps)),
                          timeout, 'step_world')

    def pause(self, paused: bool, timeout: float = 10.0):
        return self._call(self._pause, self._types['SetBool'].Request(data=bool(paused)),
                          timeout, 'pause')

    def simulate(self, steps: int = 0, feedback=None, timeout: float | None = None,
                 sync: bool = True):
        """Run the simulate_steps action; returns its Result (trial outcome included).

        With `sync`, also wait for the world_state of the tick reached (it travels on
        another topic than the result), so that `states` and `last_state` are complete.
        """
        action = self._types['SimulateSteps']
        self.spin_until(self._simulate.server_is_ready, 30.0, 'the simulate_steps action')
        sent = self._simulate.send_goal_async(
            action.Goal(steps=int(steps)),
            feedback_callback=None if feedback is None else (lambda m: feedback(m.feedback)))
        self.spin_until(sent.done, 30.0, 'simulate_steps to accept the goal')
        handle = sent.result()
        if not handle.accepted:
            raise ShepherdError('simulate_steps rejected the goal (is a trial already running, '
                                'or over?)')
        self._goal = handle
        result = handle.get_result_async()
        self.spin_until(result.done, timeout, 'the end of simulate_steps')
        self._goal = None
        answer = result.result().result
        if sync and self._state_sub.get_publisher_count():
            self.wait_state(answer.tick)
        return answer

    def cancel(self, timeout: float = 5.0) -> None:
        """Cancel a running simulate_steps goal (best effort)."""
        handle = getattr(self, '_goal', None)
        if handle is not None:
            future = handle.cancel_goal_async()
            with contextlib.suppress(ShepherdError):
                self.spin_until(future.done, timeout, 'the cancel of simulate_steps')

    def wait_state(self, tick: int, timeout: float = 10.0):
        """Wait for the world_state of `tick` (since the last reset); return the last state.

        Gives up after `timeout` s without a new world_state: while they come, this process
        is catching up (on a busy machine, with a live view forwarding every topic).
        """
        while tick not in self._seen:
            count = len(self._seen)
            self.spin_until(lambda: tick in self._seen or len(self._seen) != count, timeout,
                            f'the world_state of tick {tick}')
        return self.last_state

    def set_parameters(self, node: str, values: dict, timeout: float = 10.0,
                       atomic: bool = False):
        """Set parameters of node `node` (name relative to our namespace, or absolute).

        Returns one SetParametersResult per value, or a single one if `atomic`.
        """
        from rcl_interfaces.srv import SetParameters, SetParametersAtomically
        from rclpy.parameter import Parameter
        name = node if node.startswith('/') else topic(self.namespace, node)
        kind, service = ((SetParametersAtomically, 'set_parameters_atomically') if atomic
                         else (SetParameters, 'set_parameters'))
        client = self.node.create_client(kind, f'{name}/{service}')
        try:
            req = kind.Request(parameters=[
                Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
            res = self._call(client, req, timeout, f'{name}/{service}')
            return [res.result] if atomic else res.results
        finally:
            self.node.destroy_client(client)

    def get_parameters(self, node: str, names, timeout: float = 10.0) -> dict:
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        name = node if node.startswith('/') else topic(self.namespace, node)
        client = self.node.create_client(GetParameters, f'{name}/get_parameters')
        try:
            res = self._call(client, GetParameters.Request(names=list(names)), timeout,
                             f'{name}/get_parameters')
            return {k: parameter_value_to_python(v) for k, v in zip(names, res.values)}
        finally:
            self.node.destroy_client(client)
