"""Shared pytest setup: ROS 2 isolation for every test process.

At import time, before any test can call ``rclpy.init()``, this module
restricts DDS discovery to this machine and gives the process a ROS domain id
that no other concurrent test process on the machine holds, so that parallel
runs (two checkouts, CI next to a developer) never see each other's nodes.
Nodes started as subprocesses inherit both through ``os.environ``.
"""

import fcntl
import os
from pathlib import Path
import tempfile
from types import SimpleNamespace

import pytest

# Domain ids 1..100: 0 is the ROS default (what an unisolated `ros2` shell uses),
# and ids above 101 would collide with the ephemeral port range on Linux.
_DOMAIN_IDS = range(1, 101)
_LOCK_DIR = Path(tempfile.gettempdir()) / 'shepherd-ros-domains'
_lock_file = None


def _claim_domain_id():
    """Hold an exclusive lock on one domain id for the life of this process."""
    global _lock_file
    start = os.getpid() % len(_DOMAIN_IDS)
    for k in range(len(_DOMAIN_IDS)):
        domain_id = _DOMAIN_IDS[(start + k) % len(_DOMAIN_IDS)]
        try:
            _LOCK_DIR.mkdir(exist_ok=True)
            f = open(_LOCK_DIR / f'{domain_id}.lock', 'w')
        except OSError:
            break  # no usable lock dir: fall back to the pid-derived id
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _lock_file = f  # the lock lasts as long as the file stays open
        return domain_id
    return _DOMAIN_IDS[start]


ROS_DOMAIN_ID = _claim_domain_id()
os.environ['ROS_DOMAIN_ID'] = str(ROS_DOMAIN_ID)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.pop('ROS_LOCALHOST_ONLY', None)  # deprecated; conflicts with the range


def _node_executables_on_path():
    """Tests start node executables by name; in a plain colcon workspace (`colcon test`)
    they are not on PATH as scripts/env.sh puts them, so add <prefix>/lib/<package>."""
    try:
        from shepherd_evolution.bringup import node_executable_dirs
    except ImportError:
        return
    path = os.environ.get('PATH', '').split(os.pathsep)
    missing = [str(d) for d in node_executable_dirs() if str(d) not in path]
    if missing:
        os.environ['PATH'] = os.pathsep.join(missing + path)


_node_executables_on_path()


# The test files that take longest (a minute or more on 2 cores), longest first: scripts/test's
# workers take whole files in collection order, so these start early and the workers end
# together. Order only; a test never depends on it.
LONG_FILES = ('sim/test_engines.py', 'sim/test_enki.py', 'evolution/test_multinode.py',
              'evolution/test_cluster.py',
              'ros/test_launch_files.py', 'ros/test_recording_complete.py',
              'evolution/test_concurrent_runs.py', 'ros/test_live_view.py', 'ros/test_load.py',
              'ros/test_faults.py', 'ros/test_run_cli.py', 'ros/test_camera_sensing.py',
              'ros/test_hostile_input.py', 'ros/test_reset_and_params.py',
              'evolution/test_cli_evolve.py', 'ros/test_fuzz.py')
_TESTS = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items):
    rank = {name: k for k, name in enumerate(LONG_FILES)}

    def key(item):
        path = Path(str(item.path)).resolve()
        rel = path.relative_to(_TESTS).as_posix() if _TESTS in path.parents else ''
        return rank.get(rel, len(rank))
    items.sort(key=key)   # stable: the order within a file stays


def pytest_configure(config):
    for name, doc in [('linter', 'code style checks'),
                      ('flake8', 'flake8 (ament_flake8)'),
                      ('pep257', 'docstring style (ament_pep257)')]:
        config.addinivalue_line('markers', f'{name}: {doc}')


@pytest.fixture
def ros_env():
    """ROS isolation settings of this test process.

    ``domain_id`` is this process's ROS_DOMAIN_ID; ``env`` is a copy of
    ``os.environ`` (with the isolation settings) for starting node subprocesses.
    """
    return SimpleNamespace(domain_id=ROS_DOMAIN_ID, env=dict(os.environ))
