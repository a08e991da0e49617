"""Figure commands, the resumable sweep runner and `shepherd report` (tiny settings)."""
from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from shepherd_evolution import cli
from shepherd_evolution.analysis.figures import figure_names
from shepherd_evolution.analysis.sweep import Cell, Sweep
from shepherd_sim import paper
from shepherd_sim.config import ScenarioConfig
from shepherd_sim.results import TrialResults

# Short trials and tiny grids: every figure runs in about a second.
TINY = ['--trials', '1', '--duration', '20', '--no-progress']
SIX_STATE = [0.9998, 0.8520, 0.0082, 0.9996, 0.5471, 0.6098, 0.9993, 0.9447,
             0.9993, 0.9447, 0.9993, 0.9447]


@pytest.fixture
def extended(tmp_path):
    path = tmp_path / 'ext.yaml'
    path.write_text('name: ext\nvalues: [' + ', '.join(map(str, SIX_STATE)) + ']\n')
    return str(path)


def figure(name, out, *extra):
    return cli.main(['figure', name, '--quick', '--out', str(out), *TINY, *extra])


def read(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_every_figure_module_is_offered():
    assert {'3', '4', '5', '6', '7', '8', 'dynamic_goal', 'baselines'} <= set(figure_names())


def test_fig3_snapshots_csv_and_animation(tmp_path):
    assert figure('3', tmp_path, '--animate', '--frame-step', '5') == 0
    header, rows = read(tmp_path / 'fig_3.csv')
    assert header[:2] == ['time_s', 'in_goal_fraction']
    assert len(rows) == 21                        # one frame a second, 0..20 s
    assert (tmp_path / 'fig_3.png').stat().st_size > 0
    assert (tmp_path / 'fig_3.gif').stat().st_size > 0


def test_fig4_counts(tmp_path):
    assert figure('4', tmp_path, '--trials', '2') == 0
    header, rows = read(tmp_path / 'fig_4.csv')
    assert header == ['time_s', 'nothing', 'sheep', 'shepherd', 'goal']
    assert len(rows) == 20
    for row in rows:                              # every shepherd has exactly one reading
        assert sum(float(x) for x in row[1:]) == pytest.approx(paper.M_SHEPHERDS)
    assert (tmp_path / 'fig_4.png').exists()


def test_fig5_noise(tmp_path):
    assert figure('5', tmp_path, '--levels', '0,0.5') == 0
    header, rows = read(tmp_path / 'fig_5.csv')
    assert header[:5] == ['noise_on', 'p', 'trials', 'success_mean', 'success_std']
    assert [(r[0], float(r[1])) for r in rows] == [
        (on, p) for on in ('all', 'sheep', 'shepherd', 'goal') for p in (0.0, 0.5)]
    assert (tmp_path / 'fig_5.png').exists()


def test_fig6_sensitivity(tmp_path):
    assert figure('6', tmp_path, '--step', '1') == 0
    header, rows = read(tmp_path / 'fig_6.csv')
    assert header[:4] == ['param', 'value', 'trials', 'success_mean']
    assert len(rows) == 1 + 8 * 3                 # unchanged + 8 parameters x {-1, 0, 1}
    assert rows[0][0] == 'unchanged'
    assert [r[0] for r in rows[1:4]] == ['vl0'] * 3
    assert (tmp_path / 'fig_6.png').exists()


def test_fig7_two_panels(tmp_path, extended):
    grid = ['--shepherds-grid', '2,3', '--sheep-grid', '2,4']
    assert figure('7', tmp_path, *grid, '--controller', 'table1', '--controller', extended) == 0
    header, rows = read(tmp_path / 'fig_7.csv')
    assert header[:5] == ['panel', 'controller', 'sensor_states', 'm', 'n']
    assert [(r[0], r[2], r[3], r[4]) for r in rows] == [
        (p, s, m, n) for p, s in (('a', '4'), ('b', '6')) for m in '23' for n in '24']
    assert (tmp_path / 'fig_7.png').exists()


def test_fig7_panels_are_named_after_the_sensor(tmp_path, extended):
    from shepherd_evolution.analysis.figures import fig_7
    grid = ['--shepherds-grid', '2', '--sheep-grid', '2']
    assert figure('7', tmp_path, *grid, '--controller', extended) == 0
    _, rows = read(tmp_path / 'fig_7.csv')
    assert {r[0] for r in rows} == {'b'}          # a 6-state panel alone is still (b)
    assert fig_7.panel_letters([6, 4]) == ['b', 'a']
    assert fig_7.panel_letters([4, 4]) == ['a', 'b']
    assert fig_7.panel_title('a', 'table1', 4) == '(a) Table 1 / 4-state'
    assert fig_7.panel_title('b', 'extended', 6) == '(b) extended / 6-state'


def test_fig8_and_dynamic_goal(tmp_path, extended):
    assert figure('8', tmp_path, '--controller', extended, '--sheep', '5') == 0
    assert (tmp_path / 'fig_8.png').exists() and (tmp_path / 'fig_8.csv').exists()
    assert figure('dynamic_goal', tmp_path, '--goal-speed', '0.05') == 0
    header, rows = read(tmp_path / 'fig_dynamic_goal.csv')
    assert header[:2] == ['motion', 'goal_speed_m_s']
    assert [r[0] for r in rows] == ['static', 'line', 'circle']
    assert (tmp_path / 'fig_dynamic_goal.png').exists()


@pytest.mark.parametrize('argv, message', [
    (['7', '--shepherds', '5'], 'sets --shepherds itself'),
    (['6', '--step', '0.3'], 'must divide 2'),
    (['5', '--levels', '0,2'], 'within 0..1'),
    (['4', '--trials', '0'], 'must be >= 1'),
    (['3', '--controller', 'nosuch'], 'neither a preset'),
])
def test_bad_input_is_one_line(tmp_path, capsys, argv, message):
    assert cli.main(['figure', *argv, '--out', str(tmp_path), '--no-progress']) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and '\n' not in err and 'Traceback' not in err


class FakeEngine:
    """Counts calls and trials; success is a pure function of (controller, seed)."""

    def __init__(self, fail_on_call=None):
        self.calls, self.trials, self.fail_on_call = 0, 0, fail_on_call

    def run(self, scn, controller, seeds, counts=False, frame_every=0, chunk=None,
            progress=None):
        self.calls += 1
        if self.calls == self.fail_on_call:
            raise KeyboardInterrupt
        seeds = np.asarray(seeds)
        self.trials += len(seeds)
        ctrl = np.asarray(controller, float).reshape(len(seeds), -1)
        m, n, w = scn.n_shepherds, scn.n_sheep, len(seeds)
        in_goal = (np.abs(ctrl[:, 0] * 7 + seeds % 5) % (n + 1)).astype(np.int64)
        if progress:
            progress(w)
        return TrialResults(seeds=seeds, fitness=in_goal * 1.0, in_goal=in_goal, n_shepherds=m,
                            n_sheep=n, final_pos=np.zeros((w, m + n, 2)),
                            final_theta=np.zeros((w, m + n)), goal=np.zeros((w, 2)))


def cells(k=6, scn=None):
    scn = scn or ScenarioConfig()
    return [Cell(key=f'v={v:+.2f}', scenario=scn, controller=(v,) + paper.TABLE1[1:],
                 meta={'value': v}) for v in np.linspace(-1, 1, k)]


def sweep(tmp_path, engine, **kw):
    return Sweep('test', tmp_path, seeds=[11, 12, 13], engine=engine, progress=False,
                 batch_cost=2 * 3 * 30 ** 2, **kw)     # two cells of 3 trials per batch


def test_sweep_batches_and_caches(tmp_path):
    eng = FakeEngine()
    first = sweep(tmp_path, eng).run(cells())
    assert eng.calls == 3 and eng.trials == 18
    assert all(list(r.seeds) == [11, 12, 13] for r in first.values())   # same seeds everywhere
    again = sweep(tmp_path, eng).run(cells())
    assert eng.calls == 3                         # nothing recomputed
    assert all(r.cached for r in again.values())
    for k in first:
        np.testing.assert_array_equal(first[k].success, again[k].success)


def test_sweep_resumes_after_interrupt(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        sweep(tmp_path, FakeEngine(fail_on_call=2)).run(cells())
    eng = FakeEngine()
    sw = sweep(tmp_path, eng)
    sw.run(cells())
    assert eng.trials == 12 and sw.computed == 4  # the first batch (2 cells) was kept


def test_sweep_recomputes_only_changed_cells(tmp_path):
    sweep(tmp_path, FakeEngine()).run(cells())
    next(iter(sorted((tmp_path / 'test').glob('v=+1.00__*.json')))).unlink()
    eng = FakeEngine()
    sweep(tmp_path, eng).run(cells())
    assert eng.trials == 3
    eng = FakeEngine()                            # another model: a new fingerprint, all new
    sweep(tmp_path, eng).run(cells(scn=ScenarioConfig().replace(sheep_u=0.0)))
    assert eng.trials == 18


def test_cells_of_another_engine_version_are_not_served(tmp_path, monkeypatch):
    from shepherd_sim import kernels
    first = sweep(tmp_path, FakeEngine()).run(cells(2))
    eng = FakeEngine()
    sweep(tmp_path, eng).run(cells(2))
    assert eng.trials == 0                        # same engine version: served from the cache
    monkeypatch.setattr(kernels, 'ENGINE_VERSION', kernels.ENGINE_VERSION + 1)
    eng = FakeEngine()
    again = sweep(tmp_path, eng).run(cells(2))
    assert eng.trials == 6 and not any(r.cached for r in again.values())
    assert len(list((tmp_path / 'test').glob('*.json'))) == 4     # old cells kept beside
    assert set(first) == set(again)


def test_report_quick_indexes_every_png(tmp_path, monkeypatch, extended):
    from shepherd_evolution.analysis.figures import fig_5, fig_6, fig_7, fig_baselines
    monkeypatch.setattr(fig_baselines, 'QUICK_M', (2,))
    monkeypatch.setattr(fig_baselines, 'QUICK_N', (3,))
    monkeypatch.setattr(fig_baselines, 'QUICK_LEVELS', (0.0,))
    monkeypatch.setattr(fig_5, 'QUICK_LEVELS', (0.0, 0.5))
    monkeypatch.setattr(fig_6, 'QUICK_STEP', 1.0)
    monkeypatch.setattr(fig_7, 'QUICK_SHEPHERDS', (2,))
    monkeypatch.setattr(fig_7, 'QUICK_SHEEP', (2, 3))
    out = tmp_path / 'report'
    argv = ['report', '--quick', '--out', str(out), '--cache', str(tmp_path / 'cache'),
            '--trials', '1', '--set', 'duration=20', '--no-progress', '--extended', extended]
    assert cli.main(argv) == 0
    index = (out / 'index.md').read_text()
    pngs = sorted(p.name for p in out.glob('*.png'))
    assert pngs == ['baselines_grid.png', 'baselines_robustness.png', 'fig_3.png', 'fig_4.png',
                    'fig_5.png', 'fig_6.png', 'fig_7.png', 'fig_8.png', 'fig_dynamic_goal.png']
    for png in pngs:
        assert f']({png})' in index
        assert (out / png.replace('.png', '.csv')).exists()
    assert 'shepherd figure 5 --out' in index
    assert '| The paper says (section) | We measured | Verdict |' in index
    assert re.search(r'Fig\. 2.*\n\n\*skipped', index)
    page = (out / 'report.html').read_text()
    for png in pngs:
        assert f'<img src="{png}"' in page
    assert 'Low-trial preview (--quick)' in page and 'Low-trial preview (--quick)' in index
    marks = re.findall(r'<td class="(pass|deviate|unshown|missing)">. (pass|deviate|not shown '
                       r'at this trial count|not measured)</td>', page)
    assert marks and all({'pass': 'pass', 'deviate': 'deviate', 'missing': 'not measured',
                          'unshown': 'not shown at this trial count'}[a] == b for a, b in marks)
    verdicts = re.findall(r'\| . (pass|deviate|not shown at this trial count|not measured) \|',
                          index)
    assert sorted(verdicts) == sorted(b for _, b in marks)    # the same checks on both pages


@pytest.mark.parametrize('extra, scale', [((), 'log'), (('--linear',), 'linear')])
def test_fig2_median_band_of_the_runs_on_a_log_axis(tmp_path, monkeypatch, extra, scale):
    import json

    from shepherd_evolution.analysis.figures import style
    best = {'run_00': [9e17, 4e14], 'run_01': [3e18, 2e13], 'run_02': [1e18]}  # 02 stopped
    for run, values in best.items():
        (tmp_path / run).mkdir()
        (tmp_path / run / 'log.jsonl').write_text(''.join(
            json.dumps({'generation': g, 'best': v}) + '\n' for g, v in enumerate(values, 1)))
    saved = []
    monkeypatch.setattr(style, 'save', lambda fig, path: saved.append(fig))
    assert cli.main(['figure', '2', str(tmp_path), '--out', str(tmp_path / 'f.png'),
                     *extra]) == 0
    header, rows = read(tmp_path / 'f.csv')
    assert header == ['generation', 'runs', 'best_mean', 'best_min', 'best_max', 'best_median']
    assert [float(x) for x in rows[0][1:]] == pytest.approx([3, 4.9e18 / 3, 9e17, 3e18, 1e18], rel=1e-5)
    assert [float(x) for x in rows[1][1:]] == pytest.approx([2, 2.1e14, 2e13, 4e14, 2.1e14], rel=1e-5)
    assert saved[0].axes[0].get_yscale() == scale
