"""The traced measurements: `figure scaling_mechanism`, `figure noise_deadline`, traces."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from shepherd_evolution import cli
from shepherd_evolution.analysis import traces
from shepherd_evolution.analysis.figures import fig_noise_deadline, fig_scaling_mechanism
from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.engines import make_engine
from shepherd_sim.seeding import trial_seeds

# Short trials on small grids: each command runs in seconds.
MECHANISM = ['figure', 'scaling_mechanism', '--grid-m', '10,12', '--grid-n', '20,1',
             '--trials', '2', '--deadlines', '20,40', '--settle', '10', '--no-progress']
DEADLINE = ['figure', 'noise_deadline', '--levels', '0.5,0.8', '--trials', '3',
            '--deadlines', '20,40', '--no-progress']


def read(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], [dict(zip(rows[0], r)) for r in rows[1:]]


def test_scaling_mechanism_writes_every_column(tmp_path):
    assert cli.main([*MECHANISM, '--out', str(tmp_path)]) == 0
    header, rows = read(tmp_path / 'scaling_mechanism.csv')
    assert header == fig_scaling_mechanism.columns((20.0, 40.0))
    assert [(r['n_sheep'], r['n_shepherds']) for r in rows] == [
        ('20', '10'), ('20', '12'), ('1', '10'), ('1', '12')] + [('20', '10'), ('20', '12')] * 2
    mech = fig_scaling_mechanism
    assert [r['controller'] for r in rows[4::2]] == [f'table1, {mech.DIAGNOSTIC}',
                                                     f'table1, {mech.SEE_THROUGH}']
    assert float(rows[6]['goal_visibility']) == 1.0     # a goal in the cone is always read
    for r in rows:
        assert all(r[c] != '' for c in header)
        assert float(r['trials']) == 2
        assert 0 <= float(r['success_40s_mean']) <= 1
        assert 0 <= float(r['goal_visibility']) <= 1
        assert 0 < float(r['ring_radius_m']) < 5
        assert float(r['window_s']) == pytest.approx(30.0)   # 10 s .. 40 s, nobody home yet
    assert (tmp_path / 'scaling_mechanism.png').stat().st_size > 0


def test_noise_deadline_writes_every_column(tmp_path):
    assert cli.main([*DEADLINE, '--out', str(tmp_path)]) == 0
    header, rows = read(tmp_path / 'noise_deadline.csv')
    assert header == fig_noise_deadline.COLUMNS
    assert [(r['noise_on'], float(r['p']), float(r['deadline_s'])) for r in rows] == [
        (on, p, d) for on, p in [('none', 0.0), ('sheep', 0.5), ('sheep', 0.8), ('goal', 0.5),
                                 ('goal', 0.8)] for d in (20.0, 40.0)]
    for r in rows:
        assert all(r[c] != '' for c in header)
        assert 0 <= float(r['cage_fraction']) <= 1
    assert (tmp_path / 'noise_deadline.png').stat().st_size > 0


def test_a_rerun_is_served_from_the_cache(tmp_path):
    argv = [*DEADLINE, '--levels', '0.5', '--out', str(tmp_path)]
    assert cli.main(argv) == 0
    files = {p: p.stat().st_mtime_ns for p in (tmp_path / 'data').rglob('*')}
    first = (tmp_path / 'noise_deadline.csv').read_text()
    assert cli.main(argv) == 0
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / 'data').rglob('*')} == files
    assert (tmp_path / 'noise_deadline.csv').read_text() == first


def test_success_at_a_deadline_is_the_trial_of_that_length():
    """The first T s of a traced longer trial give the success of an in-process T s trial."""
    scn = ScenarioConfig(duration=60.0, sensor_noise=0.5, sensor_noise_on='goal',
                         start_distance=1.0, start_radius=1.0)
    seeds = trial_seeds(3, 6)
    eng = make_engine('fast', jobs=1)
    every = 10
    long = eng.run(scn, paper.TABLE1, seeds, frame_every=every)
    tr = traces.traces(scn, long.frames, every)
    times = traces.frame_times(scn, every, tr.shape[1])
    got = {}
    for d in (30.0, 60.0):
        short = eng.run(scn.replace(duration=d), paper.TABLE1, seeds)
        got[d] = [traces.success_at(t, times, d, scn.n_sheep) for t in tr]
        assert got[d] == list(short.success)
    assert got[30.0] != got[60.0] and any(got[30.0])     # a check that can fail


def _frame(agents):
    """A frame (1, 1, N, 3) of agents (x, y, theta)."""
    return np.asarray(agents, float)[None, None]


def test_trace_tells_pointing_from_seeing():
    """A shepherd facing the goal sees it unless a robot stands in between."""
    scn = ScenarioConfig(n_shepherds=2, n_sheep=1, duration=1.0)
    clear = _frame([(1.0, 0.0, math.pi), (0.0, 2.0, 0.0), (3.0, 3.0, 0.0)])
    tr = traces.traces(scn, clear, 10)[0, 0]
    assert tr[traces.POINTING] == 1 and tr[traces.SEEING] == 1
    blocked = _frame([(1.0, 0.0, math.pi), (0.0, 2.0, 0.0), (0.5, 0.0, 0.0)])
    tr = traces.traces(scn, blocked, 10)[0, 0]
    assert tr[traces.POINTING] == 1 and tr[traces.SEEING] == 0
    assert tr[traces.GOAL_DISTANCE] == pytest.approx(0.5)
    assert tr[traces.RING_RADIUS] == pytest.approx((0.5 + math.hypot(0.5, 2.0)) / 2)
    assert tr[traces.IN_GOAL] == 1


def test_trial_summary_window_and_drift():
    times = np.arange(0.0, 101.0, 10.0)
    tr = np.zeros((len(times), len(traces.TRACE_COLUMNS)), np.float32)
    tr[:, traces.GOAL_DISTANCE] = 4.0 - 0.05 * times          # 5 cm/s towards the goal
    tr[:, traces.RING_RADIUS] = 0.5
    s = traces.trial_summary(tr, times, 20.0, 1.0)
    assert (s.start_s, s.end_s, s.arrived) == (20.0, 60.0, True)
    assert s.drift == pytest.approx(0.05)
    assert s.ring_radius == pytest.approx(0.5)
    s = traces.trial_summary(tr, times, 20.0, 1.0, until=40.0)
    assert (s.end_s, s.arrived) == (40.0, False)


@pytest.mark.parametrize('argv, message', [
    (['scaling_mechanism', '--engine', 'nosuch'], "--engine: invalid choice: 'nosuch'"),
    (['scaling_mechanism', '--deadlines', '15', '--frame-seconds', '10'],
     'a multiple of --frame-seconds'),
    (['scaling_mechanism', '--grid-m', '10,x'], 'comma-separated list'),
    (['scaling_mechanism', '--settle', '5000'], 'must lie within'),
    (['noise_deadline', '--levels', '0,0.5'], 'must lie within (0, 1]'),
    (['noise_deadline', '--controller', 'strombom'], 'needs a table controller'),
])
def test_bad_input_is_one_line(tmp_path, capsys, argv, message):
    assert cli.main(['figure', *argv, '--out', str(tmp_path), '--no-progress']) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and '\n' not in err and 'Traceback' not in err
