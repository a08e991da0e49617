"""Trials, sweeps and evolutions on a Ray cluster equal the in-process run; faults and errors.

One simulated cluster for the module (ray.cluster_utils.Cluster: a head without CPUs and two
1-CPU worker nodes on 127.0.0.1, in a private temp dir); the node-failure test runs last.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

# Every Ray process binds 127.0.0.1 (read when ray is imported).
os.environ['RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER'] = '0'

from shepherd_controller.presets import load_controller  # noqa: E402
from shepherd_evolution.analysis.sweep import Cell, Sweep  # noqa: E402
from shepherd_evolution.cli import main  # noqa: E402
from shepherd_evolution.config import EvolutionConfig  # noqa: E402
from shepherd_evolution.distributed.cluster import connect  # noqa: E402
from shepherd_evolution.distributed.ray_evaluator import chunk_trials, ClusterEngine  # noqa: E402,E501
from shepherd_evolution.evaluation import EngineEvaluator  # noqa: E402
from shepherd_evolution.experiment import prepare, run_experiment  # noqa: E402
from shepherd_sim.config import ScenarioConfig  # noqa: E402
from shepherd_sim.engines import make_engine  # noqa: E402
from shepherd_sim.kinds import KindController  # noqa: E402
from shepherd_sim.seeding import trial_seeds  # noqa: E402

from .test_evolve import logs  # noqa: E402

SCENARIO = ScenarioConfig(n_shepherds=3, n_sheep=5, duration=20.0)
CFG = EvolutionConfig(popsize=6, generations=3, trials=4, runs=3, post_trials=5, seed=11,
                      scenario=SCENARIO)
EVOLVE_ARGS = ['--runs', '2', '--generations', '6', '--trials', '4', '--popsize', '6',
               '--post-trials', '5', '--seed', '11', '--shepherds', '3', '--sheep', '5',
               '--duration', '60', '--quiet']


@pytest.fixture(scope='module')
def cluster():
    from ray.cluster_utils import Cluster
    temp = tempfile.mkdtemp(prefix='rt', dir='/tmp')      # Unix socket paths: keep it short
    node = {'node_ip_address': '127.0.0.1', 'temp_dir': temp, 'include_dashboard': False}
    c = Cluster(initialize_head=True, head_node_args={**node, 'num_cpus': 0})
    workers = [c.add_node(num_cpus=1, **node) for _ in range(2)]
    c.wait_for_nodes()
    os.environ['RAY_ADDRESS'] = c.address
    ray = connect('auto')
    c.workers, c.temp = workers, temp
    yield c
    ray.shutdown()
    os.environ.pop('RAY_ADDRESS', None)
    c.shutdown()
    shutil.rmtree(temp, ignore_errors=True)


def in_process(scn, controller, seeds, **kw):
    return make_engine('fast', 1).run(scn, controller, seeds, **kw)


def same(a, b):
    assert np.array_equal(a.seeds, b.seeds)
    assert np.array_equal(a.fitness, b.fitness)
    assert np.array_equal(a.in_goal, b.in_goal)
    assert np.array_equal(a.final_pos, b.final_pos)
    assert np.array_equal(a.final_theta, b.final_theta)


def test_trials_equal_the_in_process_run_for_any_chunk_size(cluster):
    seeds = trial_seeds(5, 13)
    rng = np.random.default_rng(0)
    per_trial = rng.uniform(-1, 1, (len(seeds), 8))
    ref_one = in_process(SCENARIO, load_controller('table1'), seeds)
    ref_many = in_process(SCENARIO, per_trial, seeds)
    for chunk in (1, 4, None):
        engine = ClusterEngine(chunk=chunk)
        same(engine.run(SCENARIO, load_controller('table1'), seeds), ref_one)
        same(engine.run(SCENARIO, per_trial, seeds), ref_many)
    assert len(engine.stats.trials) == 2        # both worker nodes took trials
    assert engine.stats.total == 2 * len(seeds)


def test_enki_trials_on_the_cluster_equal_the_in_process_run(cluster):
    pytest.importorskip('shepherd_sim.engines.enki_library').library()
    seeds = trial_seeds(6, 5)
    ref = make_engine('enki', 1).run(SCENARIO, load_controller('table1'), seeds)
    engine = ClusterEngine('enki', chunk=2)
    same(engine.run(SCENARIO, load_controller('table1'), seeds), ref)
    assert engine.stats.total == len(seeds)


def test_chunks_grow_where_the_one_driver_would_limit_the_cluster():
    # the paper's generation round: 30 runs x 20 x 50 trials of 30 robots, 0.167 s each,
    # 8 ms of driver CPU a task (bench_cluster --simulate 8x4 on 2 cores)
    costs = (0.167, 0.008)
    assert chunk_trials(1000, 30, 32, 1, 30) == chunk_trials(1000, 30, 32, 1, 30, *costs) == 32
    assert chunk_trials(1000, 30, 800, 1, 30) == 3       # 1,600 tasks/s: the driver does 125
    assert chunk_trials(1000, 30, 800, 1, 30, *costs) == 38   # one task per slot
    assert chunk_trials(100, 1, 800, 1, 30, *costs) == 2      # fewer trials than slots


def test_the_engine_sizes_chunks_from_measured_costs(cluster, monkeypatch):
    engine = ClusterEngine(chunk=1)
    assert engine.costs()[0] is None
    seeds = trial_seeds(8, 40)
    same(engine.run(SCENARIO, load_controller('table1'), seeds),
         in_process(SCENARIO, load_controller('table1'), seeds))
    trial_s, driver_s = engine.costs()
    assert trial_s > 0 and driver_s > 0
    engine.chunk = None
    monkeypatch.setattr(type(engine.dispatcher), 'slots', property(lambda self: 800))
    size = engine.chunk_size(1000, SCENARIO.n_agents, 30)
    assert size == chunk_trials(1000, 30, 800, 1, SCENARIO.n_agents, trial_s, driver_s)
    assert size > chunk_trials(1000, 30, 800, 1, SCENARIO.n_agents)


def test_a_computing_kind_on_the_cluster_equals_the_in_process_run(cluster):
    seeds = trial_seeds(6, 7)
    dog = load_controller('strombom_arc')
    rows = np.repeat(np.asarray(dog.params)[None], len(seeds), axis=0)
    rows[:, 0] = np.linspace(0.05, 0.15, len(seeds))         # r_a per trial
    per_trial = KindController('strombom_arc', rows)
    engine = ClusterEngine(chunk=3)
    same(engine.run(SCENARIO, dog, seeds), in_process(SCENARIO, dog, seeds))
    same(engine.run(SCENARIO, per_trial, seeds), in_process(SCENARIO, per_trial, seeds))


def test_a_sweep_on_the_cluster_writes_the_cells_of_the_in_process_sweep(cluster, tmp_path):
    table1 = load_controller('table1').values
    cells = [Cell(key=f'vl0={v:+.1f}', scenario=SCENARIO, controller=(v,) + tuple(table1[1:]))
             for v in (-0.5, 0.0, 0.5)]
    dog = load_controller('strombom')        # same scenario as the table cells: its own batch
    cells += [Cell(key=f'strombom_r_a={r:.2f}', scenario=SCENARIO,
                   controller=KindController('strombom', (r,) + dog.params[1:]))
              for r in (0.06, 0.12)]
    cells.append(Cell(key='counts', scenario=SCENARIO.replace(n_sheep=4), controller=table1,
                      trials=3, counts=True))
    seeds = trial_seeds(3, 6)
    local = Sweep('s', tmp_path / 'local', seeds=seeds, jobs=1, progress=False).run(cells)
    remote = Sweep('s', tmp_path / 'remote', seeds=seeds, progress=False,
                   engine=ClusterEngine(chunk=2)).run(cells)
    for key, res in local.items():
        assert np.array_equal(res.fitness, remote[key].fitness)
        assert np.array_equal(res.in_goal, remote[key].in_goal)
    assert np.array_equal(local['counts'].counts_mean, remote['counts'].counts_mean)
    names = sorted(p.name for p in (tmp_path / 'remote' / 's').iterdir())
    assert names == sorted(p.name for p in (tmp_path / 'local' / 's').iterdir())


def test_concurrent_runs_on_the_cluster_give_the_serial_in_process_experiment(cluster, tmp_path):
    serial = run_experiment(prepare(tmp_path / 'a', CFG), tmp_path / 'a',
                            EngineEvaluator(SCENARIO, 'fast', 1))
    remote = run_experiment(prepare(tmp_path / 'b', CFG), tmp_path / 'b',
                            EngineEvaluator(SCENARIO, ClusterEngine(chunk=3)), concurrent=True)
    assert logs(tmp_path / 'a') == logs(tmp_path / 'b')
    assert [r.final_genome for r in serial.results] == [r.final_genome for r in remote.results]
    assert (tmp_path / 'a' / 'post_evaluation.csv').read_text() == \
        (tmp_path / 'b' / 'post_evaluation.csv').read_text()


def test_figure_evaluate_and_fidelity_commands_give_in_process_numbers(cluster, tmp_path,
                                                                       capsys):
    tiny = ['--quick', '--trials', '2', '--duration', '20', '--no-progress']
    for where, opts in (('a', []), ('b', ['--cluster', 'auto', '--chunk', '3'])):
        assert main(['figure', '6', '--out', str(tmp_path / where), *tiny, *opts]) == 0
    assert (tmp_path / 'a' / 'fig_6.csv').read_text() == \
        (tmp_path / 'b' / 'fig_6.csv').read_text()
    assert 'cluster: 82 trials on 2 nodes' in capsys.readouterr().out

    def evaluate(*opts):
        argv = ['evaluate', '--trials', '6', '--duration', '20', '--shepherds', '3', '--sheep',
                '5', '--json', *opts]
        assert main(argv) == 0
        return json.loads(capsys.readouterr().out)
    a, b = evaluate(), evaluate('--cluster', 'auto', '--task-cpus', '1')
    assert sum(b.pop('cluster')['trials_per_node'].values()) == 6
    assert {k: v for k, v in a.items() if k != 'seconds'} == \
        {k: v for k, v in b.items() if k != 'seconds'}

    def fidelity(*opts):
        argv = ['fidelity', '--variants', 'printed', 'chosen', '--trials', '2', *opts]
        assert main(argv) == 0
        return capsys.readouterr().out
    assert fidelity() == fidelity('--cluster', 'auto')


def test_a_killed_driver_resumes_to_the_same_result(cluster, tmp_path):
    ref = tmp_path / 'ref'
    assert main(['evolve', '--out', str(ref), *EVOLVE_ARGS]) == 0
    out = tmp_path / 'killed'
    cmd = [sys.executable, '-m', 'shepherd_evolution.cli', 'evolve', '--out', str(out),
           *EVOLVE_ARGS, '--cluster', 'auto']
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    log = out / 'run_00' / 'log.jsonl'
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        if log.exists() and log.read_text().count('\n') >= 1:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / 'post_evaluation.csv').exists()
    done = subprocess.run(cmd + ['--resume'], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert 'cluster:' in done.stdout and 'trials on' in done.stdout
    assert logs(out) == logs(ref)
    assert (out / 'post_evaluation.csv').read_text() == (ref / 'post_evaluation.csv').read_text()


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.mark.parametrize('address, words', [
    ('ray://127.0.0.1:{port}', 'cannot reach the Ray Client server'),
    ('127.0.0.1:{port}', 'is not allowed'),
    ('auto', 'is not reachable'),
])
def test_bad_or_unreachable_addresses_give_one_line(cluster, capsys, monkeypatch, address,
                                                    words):
    port = _free_port()
    monkeypatch.setenv('RAY_ADDRESS', f'127.0.0.1:{port}')     # a head that is gone
    argv = ['evaluate', '--trials', '1', '--duration', '1', '--cluster',
            address.format(port=port)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count('\n') == 1


def test_a_ray_version_mismatch_gives_one_line(cluster):
    code = ('import sys, ray; ray.__version__ = "2.0.0"\n'
            'from shepherd_evolution.cli import main\n'
            'sys.exit(main(["evaluate", "--trials", "1", "--cluster", "auto"]))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.startswith('shepherd evaluate:')]
    assert len(lines) == 1
    assert 'version mismatch' in lines[0] and 'Ray 2.0.0' in lines[0]


def test_commands_without_cluster_do_not_import_ray(tmp_path):
    code = ('import sys\n'
            'from shepherd_evolution.cli import main\n'
            'assert main(["evaluate", "--trials", "2", "--duration", "1", "--no-progress"]) == 0\n'
            'assert "ray" not in sys.modules, "ray was imported"\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize('argv, words', [
    (['--chunk', '4'], '--chunk needs --cluster'),
    (['--cluster', 'local', '--jobs', '2'], 'with --cluster use --task-cpus'),
    (['--cluster', 'local', '--task-cpus', '0'], '--task-cpus=0 must be >= 1'),
    (['--cluster', 'local', '--runtime-env', '{"pip": '], 'is neither a JSON object'),
    (['--cluster', 'local', '--runtime-env', '[1]'], 'must be a mapping'),
    (['--cluster', 'local', '--runtime-env', 'missing.yaml'], 'missing.yaml'),
])
def test_cluster_options_are_checked_before_connecting(capsys, argv, words):
    assert main(['evaluate', '--trials', '1', *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count('\n') == 1


def test_task_cpus_larger_than_every_node_give_one_line(cluster, capsys):
    argv = ['evaluate', '--trials', '1', '--duration', '1', '--cluster', 'auto',
            '--task-cpus', '3']
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert '--task-cpus 3: no node has 3 CPUs; the largest has 1' in err
    assert err.count('\n') == 1


def test_a_worker_node_removed_mid_generation_is_retried_to_the_same_result(cluster):
    seeds = trial_seeds(9, 24)
    ref = in_process(SCENARIO, load_controller('table1'), seeds)
    engine = ClusterEngine(chunk=2)
    removed = []

    def progress(done):
        if not removed:                  # the first chunk is back: the rest is in flight
            cluster.remove_node(cluster.workers[0], allow_graceful=False)
            removed.append(done)
    res = engine.run(SCENARIO, load_controller('table1'), seeds, progress=progress)
    assert removed and removed[0] < len(seeds)
    same(res, ref)
