"""sim_worker nodes and the RemoteEvaluator: same numbers as in-process, shared work, faults."""
import math
import os
import shutil
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from shepherd_evolution.evaluation import EngineEvaluator
from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.errors import ShepherdError
from shepherd_sim.seeding import trial_seeds

SCENARIO = ScenarioConfig(n_shepherds=3, n_sheep=5, duration=30.0)


def start_worker(env, name, *params):
    exe = shutil.which('sim_worker', path=env.get('PATH'))
    assert exe, 'sim_worker is not on PATH (source scripts/env.sh)'
    args = [exe, '--ros-args', '-r', f'__ns:=/shepherd_worker_{name}', '-p', 'jobs:=1']
    for p in params:
        args += ['-p', p]
    return subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def ros(ros_env):
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    procs = []

    def worker(name, *params):
        p = start_worker(ros_env.env, name, *params)
        procs.append(p)
        return p
    yield context, worker
    for p in procs:
        stop(p)
    rclpy.shutdown(context=context)


def genomes_and_seeds(G=4, N=6, seed=0):
    rng = np.random.default_rng(seed)
    genomes = rng.normal(0, 0.72, (G, 8))
    seeds = np.tile(trial_seeds(seed + 11, N), (G, 1))
    return genomes, seeds


def test_worker_action_returns_the_engine_fitness(ros):
    from rclpy.action import ActionClient
    from shepherd_msgs.action import EvaluateTrials
    from rclpy.executors import SingleThreadedExecutor
    import rclpy
    context, worker = ros
    worker('solo', 'feedback_every:=2')
    node = rclpy.create_node('probe', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    client = ActionClient(node, EvaluateTrials, '/shepherd_worker_solo/evaluate_trials')
    assert client.wait_for_server(timeout_sec=30)
    seeds = trial_seeds(5, 5)
    feedback = []

    def call(**goal):
        fut = client.send_goal_async(EvaluateTrials.Goal(**goal),
                                     feedback_callback=lambda m: feedback.append(m.feedback))
        ex.spin_until_future_complete(fut, timeout_sec=30)
        res = fut.result().get_result_async()
        ex.spin_until_future_complete(res, timeout_sec=60)
        return res.result()

    r = call(scenario_yaml=SCENARIO.to_yaml(), controller=list(paper.TABLE1),
             seeds=[int(s) for s in seeds])
    assert r.result.success, r.result.message
    ref = EngineEvaluator(SCENARIO)(np.zeros((1, 8)), seeds[None], per_trial=True)
    from shepherd_sim.engines import make_engine
    direct = make_engine('fast').run(SCENARIO, paper.TABLE1, seeds)
    assert list(r.result.fitness) == direct.fitness.tolist()
    assert list(r.result.success_rate) == direct.success.tolist()
    assert ref[0].shape == (1, 5)
    # feedback and result travel on separate topics: the last feedback may come after it
    deadline = time.monotonic() + 30.0
    while len(feedback) < 3 and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.1)
    assert [f.done for f in feedback] == [2, 4, 5] and {f.total for f in feedback} == {5}
    bad = call(scenario_yaml='', controller=[0.5, 0.5, 0.5], seeds=[1])
    assert not bad.result.success and '3 values' in bad.result.message
    bad = call(scenario_yaml='n_sheep: -1', controller=list(paper.TABLE1), seeds=[1])
    assert not bad.result.success and 'n_sheep=-1' in bad.result.message
    node.destroy_node()


def test_two_workers_share_a_generation_and_match_the_local_evaluator(ros):
    from shepherd_evolution.distributed.remote import RemoteEvaluator
    context, worker = ros
    worker('a')
    worker('b')
    ev = RemoteEvaluator(SCENARIO, min_workers=2, chunk_trials=2, context=context)
    try:
        genomes, seeds = genomes_and_seeds()
        fit, succ = ev(genomes, seeds, per_trial=True)
        ref_fit, ref_succ = EngineEvaluator(SCENARIO)(genomes, seeds, per_trial=True)
        assert np.array_equal(fit, ref_fit) and np.array_equal(succ, ref_succ)
        mean_fit, _ = ev(genomes, seeds)
        assert np.array_equal(mean_fit, ref_fit.mean(axis=1))
        assert sorted(ev.stats) == ['/shepherd_worker_a/evaluate_trials',
                                    '/shepherd_worker_b/evaluate_trials']
        assert all(n > 0 for n in ev.stats.values())
        assert sum(ev.stats.values()) == 2 * genomes.shape[0] * seeds.shape[1]
    finally:
        ev.close()


def test_a_dying_worker_loses_no_trials(ros):
    from shepherd_evolution.distributed.remote import RemoteEvaluator
    context, worker = ros
    scn = SCENARIO.replace(duration=1500.0)      # about 0.1 s a trial
    doomed = worker('doomed', 'feedback_every:=1')
    worker('steady', 'feedback_every:=1')
    ev = RemoteEvaluator(scn, min_workers=2, chunk_trials=4, goal_timeout=5.0, inflight=2,
                         context=context)
    try:
        genomes, seeds = genomes_and_seeds(G=8, N=8)
        ev.wait_for_workers(2)
        name = '/shepherd_worker_doomed/evaluate_trials'

        def kill_when_busy():           # once the doomed worker has answered and is busy
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                w = ev.workers.get(name)
                if w is not None and w.done > 0 and w.active:
                    break
                time.sleep(0.01)
            os.kill(doomed.pid, signal.SIGKILL)
        kill = threading.Thread(target=kill_when_busy)
        kill.start()
        t0 = time.monotonic()
        fit, succ = ev(genomes, seeds, per_trial=True)
        kill.join()
        assert doomed.poll() is not None, 'the worker finished before it was killed'
        ref_fit, ref_succ = EngineEvaluator(scn)(genomes, seeds, per_trial=True)
        assert np.array_equal(fit, ref_fit) and np.array_equal(succ, ref_succ)
        assert ev.stats.get('/shepherd_worker_steady/evaluate_trials', 0) > 0
        # the steady worker too may be dropped for slow feedback on a loaded machine (and is
        # taken back): what matters is that the doomed one was, with its goals re-sent
        doomed_drops = [(why, resent) for name, why, resent in ev.dropped if name ==
                        '/shepherd_worker_doomed/evaluate_trials']
        assert doomed_drops and sum(resent for _, resent in doomed_drops) >= 1, ev.dropped
        assert time.monotonic() - t0 < 120      # a lost worker's goals do not hang the call
    finally:
        ev.close()


def test_a_worker_dropped_while_alive_is_taken_back_and_the_tries_are_bounded(ros):
    """Dropped for slow feedback (here: a timeout shorter than any answer), the only worker
    is taken back; each task is tried max_tries times, then a one-line error (the old
    evaluator spun forever with every worker dropped)."""
    from shepherd_evolution.distributed.remote import RemoteEvaluator
    context, worker = ros
    worker('slow')
    ev = RemoteEvaluator(SCENARIO.replace(duration=1500.0), goal_timeout=1e-3, max_tries=3,
                         context=context)
    try:
        with pytest.raises(ShepherdError, match=r'failed 3 times \(max_tries\)'):
            ev(*genomes_and_seeds(G=1, N=2))
        drops = [name for name, _, _ in ev.dropped]
        assert drops == ['/shepherd_worker_slow/evaluate_trials'] * len(drops), ev.dropped
        assert len(drops) >= 2
    finally:
        ev.close()


def test_no_workers_is_a_one_line_error(ros):
    from shepherd_evolution.distributed.remote import RemoteEvaluator
    context, _ = ros
    ev = RemoteEvaluator(SCENARIO, pattern='/nobody_*/evaluate_trials', discovery_timeout=0.5,
                         context=context)
    try:
        with pytest.raises(ShepherdError, match='found 0 of 1 sim workers'):
            ev(*genomes_and_seeds(G=1, N=1))
    finally:
        ev.close()


@pytest.mark.parametrize('param, line', [
    ('jobs:=-1', 'sim_worker: jobs=-1 must be >= 0'),
    ('jobs:=abc', "sim_worker: jobs='abc' must be an integer"),
    ('engine:=bullet', "sim_worker: engine='bullet' is not allowed; choose one of: fast, "
                       'pymunk, enki'),
    ('feedback_every:=-3', 'sim_worker: feedback_every=-3 must be >= 0'),
    ('job:=2', "sim_worker: unknown parameter 'job' (from --params-file or -p) for "
               '/shepherd_worker_bad/sim_worker; did you mean jobs?'),
    ('scenario_file:=/nonexistent/scn.yaml', "'/nonexistent/scn.yaml'"),
])
def test_a_bad_worker_parameter_ends_it_with_one_line(ros_env, param, line):
    exe = shutil.which('sim_worker', path=ros_env.env.get('PATH'))
    done = subprocess.run([exe, '--ros-args', '-r', '__ns:=/shepherd_worker_bad', '-p', param],
                          env=ros_env.env, capture_output=True, text=True, timeout=120)
    err = done.stderr
    assert done.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('sim_worker: ') and line in lines[0], err


def test_hostile_goals_are_refused_with_one_line_and_the_worker_goes_on(ros):
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    import rclpy
    from rclpy.parameter_client import AsyncParameterClient
    from shepherd_msgs.action import EvaluateTrials
    context, worker = ros
    proc = worker('hostile', 'feedback_every:=1')
    node = rclpy.create_node('probe', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    client = ActionClient(node, EvaluateTrials, '/shepherd_worker_hostile/evaluate_trials')
    assert client.wait_for_server(timeout_sec=60)

    def send(feedback=None, **goal):
        fut = client.send_goal_async(EvaluateTrials.Goal(**goal), feedback_callback=feedback)
        ex.spin_until_future_complete(fut, timeout_sec=30)
        return fut.result()

    def call(**goal):
        res = send(**goal).get_result_async()
        ex.spin_until_future_complete(res, timeout_sec=120)
        return res.result().result

    table = [float(v) for v in paper.TABLE1]
    for goal, needle in (
            (dict(controller=[math.nan] * 8, seeds=[1]), 'controller value 0 = nan is outside'),
            (dict(controller=[math.inf, *table[1:]], seeds=[1]), 'value 0 = inf is outside'),
            (dict(controller=table, seeds=[2 ** 63]), 'is not a trial seed; allowed: 0 to'),
            (dict(scenario_yaml='{{{', controller=table, seeds=[1]), 'scenario_yaml'),
            (dict(scenario_yaml='n_sheep: 100000', controller=table, seeds=[1]),
             'fit (spawn density'),
            (dict(scenario_yaml='duration: .nan', controller=table, seeds=[1]), 'duration=nan'),
            (dict(scenario_yaml='x' * 100000, controller=table, seeds=[1]), 'scenario_yaml')):
        r = call(**goal)
        assert not r.success and needle in r.message and '\n' not in r.message, (goal, r)
    # the parameters are read at start-up: a change is refused, not ignored
    params = AsyncParameterClient(node, '/shepherd_worker_hostile/sim_worker')
    assert params.wait_for_services(timeout_sec=30)
    fut = params.set_parameters([Parameter('jobs', value=4)])
    ex.spin_until_future_complete(fut, timeout_sec=30)
    refused, = fut.result().results
    assert not refused.successful and 'read-only' in refused.reason, refused
    # a canceled goal stops after the trial under way
    scn = ScenarioConfig(n_shepherds=3, n_sheep=5, duration=300.0)
    got = []
    handle = send(feedback=lambda m: got.append(m.feedback.done),
                  scenario_yaml=scn.to_yaml(), controller=table, seeds=list(range(1, 200)))
    deadline = time.monotonic() + 60
    while not got and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.1)
    cancel = handle.cancel_goal_async()
    ex.spin_until_future_complete(cancel, timeout_sec=30)
    res = handle.get_result_async()
    ex.spin_until_future_complete(res, timeout_sec=120)
    done = res.result().result
    assert not done.success and done.message.startswith('canceled after'), done
    assert int(done.message.split()[2]) < 199
    # and the worker goes on, with the in-process result
    seeds = trial_seeds(5, 3)
    r = call(scenario_yaml=SCENARIO.to_yaml(), controller=table, seeds=[int(s) for s in seeds])
    from shepherd_sim.engines import make_engine
    assert r.success and list(r.fitness) == \
        make_engine('fast').run(SCENARIO, paper.TABLE1, seeds).fitness.tolist()
    assert proc.poll() is None
    node.destroy_node()
