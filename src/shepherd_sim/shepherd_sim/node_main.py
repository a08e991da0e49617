"""The one main() of every shepherd node: init, build, spin, one-line errors, clean shutdown.

Works on Kilted and Jazzy. `rclpy.experimental.EventsExecutor` is used where rclpy has it;
its own spin() misses SIGINT and SIGTERM here, so nodes spin with spin_once in a loop.
SIGINT and SIGTERM only ask that loop to stop (rclpy's own handlers are off): `ros2 launch`
on Ctrl-C sends a node SIGINT twice (to the terminal's process group, then to the node), and
a KeyboardInterrupt raised inside a callback of the C++ EventsExecutor aborts the process.
"""
from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import tempfile
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException

from .errors import ShepherdError


def fast_executor(context=None):
    """Return the fastest executor rclpy has: EventsExecutor, else SingleThreadedExecutor.

    SHEPHERD_EXECUTOR=single forces the SingleThreadedExecutor (for comparisons).
    """
    if os.environ.get('SHEPHERD_EXECUTOR') == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    try:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)


def spin_until_shutdown(executor, stop=lambda: False) -> None:
    """Spin until rclpy shuts down (an external shutdown) or `stop()` is true."""
    while rclpy.ok() and not stop():
        executor.spin_once(timeout_sec=0.25)


class StopSignals:
    """The first SIGINT or SIGTERM sets `received`; later ones are ignored. Nothing raises."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.received = []
        self._old = {}
        for sig in self.SIGNALS:
            try:
                self._old[sig] = signal.signal(sig, self._on_signal)
            except ValueError:  # not the main thread: leave the handlers alone
                pass

    def _on_signal(self, signum, frame):
        self.received.append(signum)
        self.ignore()

    def ignore(self) -> None:
        for sig in self._old:
            signal.signal(sig, signal.SIG_IGN)

    def __call__(self) -> bool:
        return bool(self.received)

    def restore(self) -> None:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)


def params_files(args=None) -> list[str]:
    """Return the --params-file arguments of the ROS arguments in `args` (else sys.argv)."""
    argv = list(sys.argv if args is None else args)
    out, ros = [], False
    for k, arg in enumerate(argv):
        if arg == '--ros-args':
            ros = True
        elif arg == '--':
            ros = False
        elif ros and arg == '--params-file' and k + 1 < len(argv):
            out.append(argv[k + 1])
    return out


def check_params_files(args=None) -> None:
    """Read each --params-file: a missing file or invalid YAML is a one-line ConfigError."""
    from .config import load_yaml
    for path in params_files(args):
        load_yaml(path, 'params file')


def rcl_reason(exc: BaseException) -> str:
    """Return rcl's error on one line, without the C source locations it appends."""
    return re.sub(r', at /\S+:\d+', '', ' '.join(str(exc).split()))


@contextlib.contextmanager
def held_stderr():
    """Hold back what C code writes to stderr (fd 2); yield a list that gets the text at exit."""
    sys.stderr.flush()
    saved = os.dup(2)
    text = []
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            yield text
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            held.seek(0)
            text.append(held.read().decode(errors='replace'))


def run_nodes(prog: str, make_nodes: Callable[[], Sequence], args=None,
              make_executor: Callable = fast_executor) -> int:
    """Init rclpy, build the nodes, spin them; return the exit status (2 for user errors)."""
    from rclpy.signals import SignalHandlerOptions
    try:
        check_params_files(args)
    except ShepherdError as exc:
        print(f'{prog}: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    with held_stderr() as logged:   # rcl logs its own error lines before raising
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            failed = None
        except Exception as exc:  # malformed --ros-args, a params file rcl cannot take
            failed = exc
    if failed is not None:
        print(f'{prog}: {rcl_reason(failed)}', file=sys.stderr)
        return 2
    sys.stderr.write(''.join(logged))
    nodes = []
    stop = StopSignals()
    try:
        nodes.extend(make_nodes())
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        spin_until_shutdown(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ShepherdError as exc:
        print(f'{prog}: {" ".join(str(exc).split())}', file=sys.stderr)
        return 2
    except Exception:
        if rclpy.ok():
            raise
        # else: SIGINT or SIGTERM arrived while the nodes were being built; not an error
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()   # which may put back the default SIGINT and SIGTERM actions
        if stop():
            stop.ignore()      # exiting anyway: a second Ctrl-C must not kill us half-way
        else:
            stop.restore()
    return 0
