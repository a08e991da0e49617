"""`shepherd report --from-results`: the shipped results, sourced claims, missing inputs."""
from __future__ import annotations

from html import unescape
from pathlib import Path
import re
import shutil

import pytest

from shepherd_evolution import cli
from shepherd_evolution.analysis.figures import claims, report_results
from shepherd_evolution.analysis.figures.report_block import OURS_HEADING, PAPER_HEADING

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / 'results'
PAPER_PLACES = (ROOT.parent / 'shared' / 'paper.txt', Path('/work/shared/paper.txt'))
HEADINGS = ('Abstract', 'Introduction', 'Methods', 'Problem Formulation', 'Simulation Setup',
            'Shepherd', 'Sheep', 'Optimization Method', 'Objective Function', 'Results',
            'Selecting the Best Controller', 'Behavioral Analysis', 'Noise Analysis',
            'Sensitivity Analysis', 'Scalability Analysis', 'Conclusions')


@pytest.fixture(scope='module')
def paper() -> str:
    path = next((p for p in PAPER_PLACES if p.exists()), None)
    if path is None:
        pytest.skip('the paper\'s text (shared/paper.txt beside the repository) is not here')
    return path.read_text()


@pytest.fixture(scope='module')
def shipped(tmp_path_factory):
    out = tmp_path_factory.mktemp('report')
    assert cli.main(['report', '--from-results', str(RESULTS), '--out', str(out)]) == 0
    return out, (out / 'report.html').read_text(), (out / 'index.md').read_text()


def section_of(paper: str, quote: str) -> str:
    """Return the heading above the quote in the paper, or 'caption of Figure N'."""
    at = paper.index(quote)
    line = paper[paper.rfind('\n', 0, at) + 1:]
    caption = re.match(r'Figure (\d+):', line)
    if caption:
        return f'caption of Figure {caption[1]}'
    before = [ln.strip() for ln in paper[:at].splitlines()]
    return next(ln for ln in reversed(before) if ln in HEADINGS)


def test_both_sections_and_every_paper_row_quotes_the_paper(shipped, paper):
    _, page, index = shipped
    assert page.count('<h2>The paper&#x27;s claims</h2>') == 1
    assert page.count('<h2>This project&#x27;s claims</h2>') == 1
    assert f'## {PAPER_HEADING}\n' in index and f'## {OURS_HEADING}\n' in index
    rows = re.findall(r'<tr class="paper">(.*?)</tr>', page)
    assert len(rows) >= 15
    for row in rows:
        quotes = [unescape(q) for q in re.findall(r'<q class="quote">(.*?)</q>', row)]
        assert quotes, f'a paper row without a quote: {row[:120]}'
        section = unescape(re.search(r'<small>paper, (.*?)</small>', row)[1])
        for q in quotes:
            assert q in paper, f'not in the paper: {q!r}'
        assert section == section_of(paper, quotes[0])
    theirs, mine = page.split('<h2>The paper&#x27;s claims</h2>')[1].split(
        '<h2>This project&#x27;s claims</h2>')
    for moved in ('single shepherd', 'do not beat the computation-free'):   # ours, not theirs
        assert moved in mine and moved not in theirs
    assert 'results/figures/m3' not in page.split('<h2>This project')[0]   # the other model
    awaited = {'scaling_mechanism'}        # read by Fig. 7's occlusion row once it is shipped
    assert set(re.findall(r'not in results/: (\w+)', page)) <= awaited


def test_every_shipped_figure_is_in_the_report(shipped):
    out, page, _ = shipped
    for item in report_results.INPUTS:
        assert (RESULTS / item.path).exists()
        assert f'<img src="{item.name}/' in page, item.name
    for src in re.findall(r'<img src="([^"]+)"', page):
        assert (out / unescape(src)).stat().st_size > 0
    for figure in report_results.FIGURES:
        assert f'id="{figure}-' in page


def test_every_row_names_its_numbers_and_their_files(shipped):
    _, page, _ = shipped
    for row in re.findall(r'<tr class="(?:paper|ours)">(.*?)</tr>', page):
        ours = unescape(re.findall(r'<td>(.*?)</td>', row)[-1])
        assert 'results/' in ours, ours
        if 'not measured' not in row:
            assert ' vs ' in ours, ours


def test_fig8_compares_the_extended_controller_at_100_and_20_sheep(shipped):
    _, _, index = shipped
    row = next(ln for ln in index.splitlines() if 'twice the time than herding' in ln)
    assert 'extended, m = 10' in row and 'with 100 sheep' in row and 'with 20 sheep' in row
    grid = {(r['controller'], r['m'], r['n']): r['deliver_median_s'] for r in
            claims.read_csv(RESULTS / 'baselines' / 'baselines_grid.csv')}
    assert f'at {float(grid["extended", "10", "100"]):g} s with 100' in row
    assert f'{float(grid["extended", "10", "20"]):g} s with 20' in row


def copy_results(tmp_path) -> Path:
    dest = tmp_path / 'results'
    shutil.copytree(RESULTS, dest)
    return dest


def test_a_missing_figure_is_named_not_a_crash(tmp_path):
    results = copy_results(tmp_path)
    shutil.rmtree(results / 'figures' / 'fig7b')
    shutil.rmtree(results / 'figures' / 'fig3')
    out = tmp_path / 'out'
    assert cli.main(['report', '--from-results', str(results), '--out', str(out)]) == 0
    page = unescape((out / 'report.html').read_text())
    assert 'not in results/: fig7b' in page and 'not in results/: fig3' in page
    assert '<img src="fig7a/fig_7.png"' in page and '<img src="fig7b/' not in page
    row = re.search(r'scales far better with the number.*?</tr>', page)[0]
    assert 'not in results/: fig7b' in row and 'not measured' in row


def test_the_shipped_engine_study_is_in_this_projects_claims(tmp_path):
    out = tmp_path / 'out'
    assert cli.main(['report', '--from-results', str(RESULTS), '--out', str(out)]) == 0
    mine = (out / 'report.html').read_text().split('<h2>This project&#x27;s claims</h2>')[1]
    assert '<img src="engines/engines.png"' in mine


def test_a_new_study_folder_joins_this_projects_claims(tmp_path):
    results = copy_results(tmp_path)
    study = results / 'figures' / 'new_study'
    study.mkdir()
    (study / 'new_study.csv').write_text('engine,trials,success_mean\nfast,10,1\n')
    shutil.copyfile(results / 'figures' / 'fig6' / 'fig_6.png', study / 'new_study.png')
    out = tmp_path / 'out'
    assert cli.main(['report', '--from-results', str(results), '--out', str(out)]) == 0
    page = (out / 'report.html').read_text()
    mine = page.split('<h2>This project&#x27;s claims</h2>')[1]
    assert '<img src="new_study/new_study.png"' in mine and 'new_study/new_study.csv' in \
        (out / 'index.md').read_text()
    assert 'not recorded in sources.yaml' in mine


@pytest.mark.parametrize('argv, message', [
    (['--quick'], '--quick does nothing'),
    (['--trials', '3'], '--trials does nothing'),
])
def test_simulation_options_with_from_results_are_one_line(tmp_path, capsys, argv, message):
    assert cli.main(['report', '--from-results', str(RESULTS), '--out', str(tmp_path),
                     *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and '\n' not in err


def test_from_results_of_no_folder_is_one_line(tmp_path, capsys):
    assert cli.main(['report', '--from-results', str(tmp_path / 'none'), '--out',
                     str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err.strip()
    assert 'is not a folder' in err and '\n' not in err


@pytest.mark.parametrize('rate, threshold, verdict', [
    (claims.Rate(0.5, 2), 0.9, claims.UNSHOWN),      # 2 trials cannot show a deviation
    (claims.Rate(0.5, 100), 0.9, claims.FAILS),
    (claims.Rate(0.95, 2), 0.9, claims.HOLDS),
    (None, 0.9, claims.MISSING),
])
def test_a_deviation_needs_the_trials_to_show_it(rate, threshold, verdict):
    assert claims.at_least(rate, threshold) == verdict


def test_comparisons_follow_the_intervals():
    few, many = claims.Rate(0.7, 2), claims.Rate(0.7, 1000)
    assert claims.above(few, claims.Rate(0.8, 2)) == claims.UNSHOWN
    assert claims.above(many, claims.Rate(0.8, 1000)) == claims.FAILS
    assert claims.above(claims.Rate(0.9, 2), few) == claims.HOLDS
    assert claims.not_above(claims.Rate(1.0, 1000), claims.Rate(0.2, 1000)) == claims.FAILS
    lo, hi = claims.Rate(0.0, 100).interval
    assert lo == 0.0 and 0.03 < hi < 0.04                    # Wilson: 3.7 % at 0 of 100


MECHANISM = ['controller', 'n_sheep', 'n_shepherds', 'trials', 'success_1500s_mean',
             'success_1500s_sem', 'success_3000s_mean', 'success_3000s_sem', 'ring_radius_m',
             'ring_radius_sem', 'drift_cm_s', 'drift_sem', 'goal_visibility',
             'pointing_fraction', 'spread_m', 'window_s', 'arrived_fraction']


def write(path, header, rows):
    import csv
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, 'w', newline='') as f:
        csv.writer(f).writerows([header, *rows])


def test_the_mechanism_and_deadline_studies_are_checked_when_shipped(tmp_path):
    results = copy_results(tmp_path)
    see = 'table1, goal seen through robots (diagnostic)'
    write(results / 'figures' / 'scaling_mechanism' / 'scaling_mechanism.csv', MECHANISM, [
        ['table1', 20, 10, 20, 1, 0, 1, 0, 0.40, 0.01, 1.32, 0.1, 0.90, 0.2, 0.12, 400, 1],
        ['table1', 20, 13, 20, 0.658, 0.1, 1, 0, 0.60, 0.01, 0.2, 0.1, 0.90, 0.2, 0.2, 1400,
         0.6],
        ['table1', 20, 15, 20, 0, 0, 0, 0, 0.77, 0.01, 0.02, 0.01, 0.90, 0.2, 0.25, 2800, 0],
        [see, 20, 15, 20, 0, 0, 0, 0, 0.8, 0.01, 0.02, 0.01, 0.95, 0.2, 0.25, 2800, 0]])
    write(results / 'figures' / 'noise_deadline' / 'noise_deadline.csv',
          ['noise_on', 'p', 'deadline_s', 'trials', 'success_mean'],
          [['sheep', 0.5, 750, 100, 1.0], ['goal', 0.5, 750, 100, 0.49],
           ['sheep', 0.7, 3000, 100, 0.7], ['goal', 0.7, 3000, 100, 1.0]])
    out = tmp_path / 'out'
    assert cli.main(['report', '--from-results', str(results), '--out', str(out)]) == 0
    page = unescape((out / 'report.html').read_text())
    occluded = re.search(r'the sight of the goal is occluded.*?</tr>', page)[0]
    assert 'sees it 90 % of the time at m = 15 vs 90 % at m = 10' in occluded
    assert 'results/figures/scaling_mechanism/scaling_mechanism.csv' in occluded
    assert '✗ deviate' in occluded
    mine = page.split("<h2>This project's claims</h2>")[1]
    assert 'ring radius 0.77 m at m = 15 vs 0.40 m at m = 10' in mine
    assert 'm = 13: success 66 %' in mine and '100 % (20 trials' in mine
    assert '750 s: sheep 100 % vs goal 49 %; 3000 s: sheep 70 % vs goal 100 %' in mine
    fig5 = re.search(r'cannot reliably detect the goal \(blue curve\).*?</tr>', page)[0]
    assert 'by deadline: 750 s: sheep 100 % vs goal 49 %' in fig5
    assert 'not in results/' not in page


def test_a_low_trial_grid_does_not_claim_that_fig7_deviates(tmp_path):
    write(tmp_path / 'fig_7.csv', ['panel', 'm', 'n', 'trials', 'success_mean'],
          [['a', 10, n, 2, 1.0] for n in (10, 50, 90)])       # the --quick grid, 2 trials
    row = next(c for c in claims.check_7(claims.Results.folder(tmp_path, preview=True))
               if c.quote == ('Beyond this point, however, the performance', 'degrades.'))
    assert row.verdict == claims.UNSHOWN and '100 % (2 trials' in row.ours
    write(tmp_path / 'fig_7.csv', ['panel', 'm', 'n', 'trials', 'success_mean'],
          [['a', 10, n, 200, 1.0] for n in (10, 50, 90)])
    row = next(c for c in claims.check_7(claims.Results.folder(tmp_path))
               if c.quote == ('Beyond this point, however, the performance', 'degrades.'))
    assert row.verdict == claims.FAILS


def test_a_preview_shows_no_deviation_without_a_rate(tmp_path):
    write(tmp_path / 'fig_3.csv', ['time_s', 'in_goal_fraction'], [[0, 0.0], [20, 0.1]])
    assert claims.check_3(claims.Results.folder(tmp_path))[0].verdict == claims.FAILS
    assert claims.check_3(claims.Results.folder(tmp_path, preview=True))[0].verdict == \
        claims.UNSHOWN


def test_fig2_from_a_single_run_folder_and_from_neither(tmp_path, capsys):
    single = RESULTS / 'evolution_default4'
    assert (single / 'log.jsonl').exists() and not list(single.glob('run_*'))
    assert cli.main(['figure', '2', str(single), '--out', str(tmp_path / 'one.png')]) == 0
    header, *rows = (tmp_path / 'one.csv').read_text().splitlines()
    assert header.startswith('generation,runs') and len(rows) == 80
    assert all(r.split(',')[1] == '1' for r in rows)
    (tmp_path / 'empty').mkdir()
    assert cli.main(['figure', '2', str(tmp_path / 'empty')]) == 2
    err = capsys.readouterr().err.strip()
    assert 'no log.jsonl or run_*/log.jsonl' in err and '\n' not in err


ENGINE_HEADER = ['question', 'condition', 'variant', 'trials', 'success_mean',
                 'deliver_median_s']


def test_the_engine_study_is_checked_from_its_numbers(tmp_path):
    """Each Enki finding follows the cells: as shipped it holds, changed it deviates."""
    cells = [['model', 'table1', 'enki', 100, 1.0, 358],
             ['model', 'table1', 'fast', 100, 1.0, 401],
             ['model', 'printed+camera', 'enki', 100, 0.07, 'nan'],
             ['scaling', 'm=13', 'enki', 50, 1.0, 942],
             ['scaling', 'm=15', 'enki', 50, 0.0, 'nan'],
             ['noise', 'sheep/p=0.7', 'enki', 50, 0.90, 418],
             ['noise', 'goal/p=0.7', 'enki', 50, 0.99, 1000]]
    write(tmp_path / 'engines.csv', ENGINE_HEADER, cells)
    rows = claims.check_engines(claims.Results.folder(tmp_path))
    assert [r.verdict for r in rows] == [claims.HOLDS] * 4 and not any(r.paper for r in rows)
    assert 'Enki, m = 15: 0 % (50 trials' in rows[1].ours and 'engines.csv' in rows[1].ours
    changed = [['scaling', 'm=15', 'enki', 50, 0.6, 1300] if c[1] == 'm=15' else
               ['model', 'table1', 'enki', 100, 1.0, 450] if c[:3] == ['model', 'table1', 'enki']
               else ['noise', 'goal/p=0.7', 'enki', 50, 0.5, 'nan'] if c[1] == 'goal/p=0.7'
               else c for c in cells]
    write(tmp_path / 'engines.csv', ENGINE_HEADER, changed)
    rows = claims.check_engines(claims.Results.folder(tmp_path))
    assert [r.verdict for r in rows] == [claims.HOLDS, claims.FAILS, claims.FAILS, claims.FAILS]
    write(tmp_path / 'engines.csv', ENGINE_HEADER, [c for c in cells if c[1] != 'm=15'])
    rows = claims.check_engines(claims.Results.folder(tmp_path))
    assert rows[1].verdict == claims.MISSING


def test_the_shipped_engine_study_checks_name_their_numbers(tmp_path):
    out = tmp_path / 'out'
    assert cli.main(['report', '--from-results', str(RESULTS), '--out', str(out)]) == 0
    mine = unescape((out / 'report.html').read_text()).split(f'<h2>{OURS_HEADING}</h2>')[1]
    cells = {(r['question'], r['condition'], r['variant']): r for r in
             claims.read_csv(RESULTS / 'figures' / 'engines' / 'engines.csv')}
    enki = float(cells['model', 'table1', 'enki']['deliver_median_s'])
    fast = float(cells['model', 'table1', 'fast']['deliver_median_s'])
    row = re.search(r"Enki's flock arrives sooner than ours.*?</tr>", mine)[0]
    assert f'Enki {enki:g} s' in row and f'fast {fast:g} s' in row
    assert 'results/figures/engines/engines.csv' in row
