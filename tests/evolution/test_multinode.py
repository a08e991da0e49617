"""A real 2-node cluster (`ray start` head and worker, token authentication) in a private
network namespace: evolve equals in-process, both nodes take their share, tasks run at the
command's priority, and a worker node killed with SIGKILL mid-run changes nothing.

Skipped where `unshare -n` is refused. Only there may a multi-node `ray start` cluster run:
on a normal network stack Ray would bind the machine's interface address.
"""
import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile

import pytest

from shepherd_evolution.cli import main

from .test_evolve import logs

HARNESS = Path(__file__).with_name('netns_cluster.py')
# The head declares a node dead after 3 missed health checks 1 s apart (Ray's default: 5,
# 3 s apart), so the killed worker stalls its tasks for about 3 s instead of 15.
HEALTH_CHECKS = ('--system-config={"health_check_period_ms":1000,'
                 '"health_check_timeout_ms":1000,"health_check_failure_threshold":3}')
ARGS = ['--runs', '2', '--trials', '4', '--popsize', '6', '--post-trials', '5', '--seed',
        '5', '--shepherds', '3', '--sheep', '5', '--duration', '60', '--quiet']


def _unshare_refused() -> str | None:
    if shutil.which('unshare') is None or shutil.which('ip') is None:
        return 'unshare or ip is not installed'
    done = subprocess.run(['unshare', '-n', 'ip', 'link', 'set', 'lo', 'up'],
                          capture_output=True, text=True)
    if done.returncode != 0:
        return f'unshare -n is refused here: {" ".join(done.stderr.split())}'
    return None


REFUSED = _unshare_refused()
pytestmark = pytest.mark.skipif(REFUSED is not None, reason=REFUSED or '')


@pytest.fixture(scope='module')
def netns_run():
    """One namespace cluster for the module: an evaluate on fresh workers, an evolve, an
    evolve with a kill."""
    root = Path(tempfile.mkdtemp(prefix='rns', dir='/tmp'))    # short Unix socket paths
    commands = [
        {'args': ['evaluate', '--trials', '8', '--duration', '20', '--shepherds', '3',
                  '--sheep', '5', '--json', '--no-progress']},
        {'args': ['evolve', '--out', str(root / 'even'), '--generations', '4', *ARGS]},
        {'args': ['evolve', '--out', str(root / 'killed'), '--generations', '4', *ARGS],
         'kill_worker_after': 1},
    ]
    tiny = ['evaluate', '--trials', '1', '--duration', '1', '--no-progress']
    commands += [{'args': tiny, 'env': {'RAY_AUTH_MODE': None, 'RAY_AUTH_TOKEN': None,
                                        'RAY_AUTH_TOKEN_PATH': str(root / 'none')}},
                 {'args': tiny, 'env': {'RAY_AUTH_TOKEN': 'f' * 64}},
                 {'args': tiny + ['--task-cpus', '2']}]
    (root / 'commands.json').write_text(json.dumps(commands))
    env = {k: v for k, v in os.environ.items() if k != 'RAY_ADDRESS'}
    done = subprocess.run(['unshare', '-n', sys.executable, str(HARNESS), str(root / 'c'),
                           str(root / 'commands.json'), f'--head-args={HEALTH_CHECKS}'],
                          capture_output=True, text=True, timeout=1200, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    report['root'] = root
    yield report
    shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """The in-process evolve both cluster evolves must equal."""
    ref = tmp_path_factory.mktemp('ref') / 'ref'
    assert main(['evolve', '--out', str(ref), '--generations', '4', *ARGS]) == 0
    return ref


def _shares(stdout: str) -> list[int]:
    line = next(ln for ln in stdout.splitlines() if ln.startswith('cluster:'))
    return [int(n) for n in re.findall(r': (\d+) = \d+ % of the trials', line)]


def test_no_ray_process_outlives_the_namespace(netns_run):
    assert netns_run['leftover'] == 0


def test_evolve_on_two_nodes_equals_in_process_and_spreads_evenly(netns_run, reference):
    run = netns_run['commands'][1]
    assert run['returncode'] == 0, run['stderr'][-2000:]
    ref = reference
    got = netns_run['root'] / 'even'
    assert logs(got) == logs(ref)
    assert (got / 'post_evaluation.csv').read_text() == (ref / 'post_evaluation.csv').read_text()
    shares = _shares(run['stdout'])
    assert len(shares) == 2, run['stdout']
    for n in shares:                     # 1 CPU each: 50 % of the trials +- 25 % of that
        assert 0.375 <= n / sum(shares) <= 0.625, run['stdout']


def test_tasks_on_a_ray_start_cluster_run_at_the_commands_priority(netns_run):
    run = netns_run['commands'][0]
    assert run['returncode'] == 0, run['stderr'][-2000:]
    nice = json.loads(run['stdout'])['cluster']['nice_per_node']
    assert len(nice) == 2
    own = os.getpriority(os.PRIO_PROCESS, 0)
    for node in nice.values():
        assert node['given'] == 15                 # Ray's worker_niceness, fresh workers
        if os.geteuid() == 0:                      # may lower it again
            assert node['ran_at'] == own
    if os.geteuid() != 0:
        assert 'run at nice 15' in run['stderr']


def test_a_worker_node_killed_mid_run_leaves_the_result_unchanged(netns_run, reference):
    run = netns_run['commands'][2]
    assert run.get('killed', 0) > 0
    assert run['returncode'] == 0, run['stderr'][-2000:]
    ref = reference
    got = netns_run['root'] / 'killed'
    assert logs(got) == logs(ref)
    assert (got / 'post_evaluation.csv').read_text() == (ref / 'post_evaluation.csv').read_text()
    ray_lines = [ln for ln in run['stderr'].splitlines() if ln.strip()]
    assert len(ray_lines) <= 6, run['stderr']        # one line per event, no raylet dump


@pytest.mark.parametrize('index, words', [
    (3, 'authentication failed: the cluster requires a token and this machine has none'),
    (4, 'authentication failed: the cluster rejects the token of this machine (from '
        'RAY_AUTH_TOKEN)'),
    (5, '--task-cpus 2: no node has 2 CPUs; the largest has 1'),
])
def test_a_missing_or_wrong_token_and_too_many_task_cpus_give_one_line(netns_run, index, words):
    run = netns_run['commands'][index]
    assert run['returncode'] == 2, run['stderr'][-2000:]
    ours = [ln for ln in run['stderr'].splitlines() if ln.startswith('shepherd evaluate:')]
    assert len(ours) == 1 and words in ours[0], run['stderr']
    assert 'Traceback' not in run['stderr']
