"""evolution_node end to end: remote evaluation, progress, recording through the graph.

Remote evaluation runs on two sim workers; the recording runs a generation's best through
sim_node and the controller nodes.
"""
import json
from pathlib import Path
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
from shepherd_evolution.config import EvolutionConfig
from shepherd_evolution.evaluation import EngineEvaluator
from shepherd_evolution.experiment import prepare, run_experiment
from shepherd_sim.config import ScenarioConfig
import yaml

SCENARIO = ScenarioConfig(n_shepherds=3, n_sheep=5, duration=20.0)
CFG = EvolutionConfig(popsize=4, generations=2, trials=3, runs=1, post_trials=2, seed=5,
                      scenario=SCENARIO)


def exe(env, name):
    path = shutil.which(name, path=env.get('PATH'))
    assert path, f'{name} is not on PATH (source scripts/env.sh)'
    return path


@pytest.fixture
def procs(ros_env):
    started = []

    def start(name, *args):
        p = subprocess.Popen([exe(ros_env.env, name), *args], env=ros_env.env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        started.append(p)
        return p
    yield start
    for p in started:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def logs(out):
    return [{k: v for k, v in json.loads(line).items() if k != 'seconds'}
            for line in (Path(out) / 'run_00' / 'log.jsonl').read_text().splitlines()]


def node_args(out, *extra):
    return ['--ros-args', '-p', f'out_dir:={out}', *sum((['-p', e] for e in extra), [])]


def test_remote_evolution_matches_the_local_one(tmp_path, procs):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from shepherd_msgs.msg import EvolutionProgress
    config = tmp_path / 'evo.yaml'
    config.write_text(EvolutionConfig.from_dict(dict(CFG.to_dict(), seed=99)).to_yaml())
    for name in ('a', 'b'):
        procs('sim_worker', '--ros-args', '-r', f'__ns:=/shepherd_worker_{name}',
              '-p', 'jobs:=1')
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('progress_listener', context=context)
        got = []
        latched = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(EvolutionProgress, '/progress', got.append, latched)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        evo = procs('evolution_node', *node_args(
            tmp_path / 'remote', f'config_file:={config}', 'seed:=5', 'evaluator:=remote',
            'min_workers:=2', 'chunk_trials:=2', 'shutdown_when_done:=false'))
        best_yaml = tmp_path / 'remote' / 'best.yaml'
        deadline = time.monotonic() + 180
        while evo.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
            if best_yaml.exists() and len(got) == 2:
                break
        evo.send_signal(signal.SIGINT)
        out, _ = evo.communicate(timeout=30)
    finally:
        rclpy.shutdown(context=context)
    assert evo.returncode == 0, out
    assert EvolutionConfig.from_yaml(tmp_path / 'remote' / 'config.yaml') == CFG
    local = tmp_path / 'local'
    run_experiment(prepare(local, CFG), local, EngineEvaluator(SCENARIO))
    assert logs(tmp_path / 'remote') == logs(local)
    assert yaml.safe_load((tmp_path / 'remote' / 'best.yaml').read_text())['genome'] == \
        yaml.safe_load((local / 'best.yaml').read_text())['genome']
    assert [(m.run, m.generation, m.generations) for m in got] == [(0, 1, 2), (0, 2, 2)]
    records = logs(local)
    best = min(records, key=lambda r: r['best'])
    assert got[-1].best_fitness == best['best']
    assert list(got[-1].best_controller) == best['best_controller']
    assert got[0].mean_fitness == records[0]['mean'] and got[1].sigma == records[1]['sigma']


def test_the_best_is_recorded_through_the_node_graph(tmp_path, procs):
    from rosbags.highlevel import AnyReader
    ns = '/evo_graph'
    procs('sim_node', '--ros-args', '-r', f'__ns:={ns}')   # evolution_node sets the scenario
    procs('controller_container', '--shepherds', '3', '--namespace', ns)
    out = tmp_path / 'exp'
    evo = procs('evolution_node', *node_args(
        out, 'runs:=1', 'generations:=1', 'popsize:=4', 'trials:=3', 'post_trials:=0',
        'scenario.n_shepherds:=3', 'scenario.n_sheep:=5', 'scenario.duration:=20.0',
        'record_every:=1', 'graph_timeout:=60.0', f'sim_node:={ns}/sim_node',
        f'reset_service:={ns}/reset_world', f'simulate_action:={ns}/simulate_steps',
        f'controller_nodes:={ns}/shepherd_*/controller_node'))
    try:
        text, _ = evo.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        evo.kill()
        text, _ = evo.communicate()
    assert evo.returncode == 0, text
    index = (out / 'recordings' / 'index.csv').read_text().splitlines()
    assert len(index) == 2, text
    row = dict(zip(index[0].split(','), index[1].split(',')))
    path = out / 'recordings' / row['file']
    assert path.name == 'gen_001.mcap' and int(row['ticks']) == 200
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts.get('/clock', 0) > 0, counts
        for topic in ('world_state', 'markers', 'trial_result', 'shepherds/poses',
                      'sheep/poses'):
            assert counts.get(f'{ns}/{topic}', 0) > 0, (topic, counts)
        # Transient local with a history of 1000: a recorder matched late still gets them all.
        for i in range(3):
            assert counts[f'{ns}/shepherd_{i}/line_of_sight'] == 200
            assert counts[f'{ns}/shepherd_{i}/wheel_cmd'] == 200
        assert counts[f'{ns}/world_state'] == 201 and counts['/clock'] == 201
        conn = next(c for c in reader.connections if c.topic == f'{ns}/trial_result')
        [result] = [reader.deserialize(raw, conn.msgtype) for _, _, raw in
                    reader.messages([conn])]
    # Lockstep through the graph = the in-process engine, bit for bit.
    best = logs(out)[0]
    from shepherd_sim.engines import make_engine
    ref = make_engine('fast').run(SCENARIO, best['best_controller'], [int(row['seed'])])
    assert result.fitness == ref.fitness[0]
    assert result.sheep_in_goal == ref.in_goal[0] and result.ticks == 200
    assert np.isclose(float(row['fitness']), ref.fitness[0], rtol=1e-8)
