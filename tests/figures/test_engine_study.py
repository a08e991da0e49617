"""`shepherd figure engines` on a small grid: columns, cache, and the in-process trials."""
import csv
import subprocess
import sys

import numpy as np
import pytest

from shepherd_sim.engines.enki_library import find_enki
from shepherd_sim.errors import ConfigError

try:
    find_enki()
except ConfigError:
    pytest.skip('Enki is not installed (apt-get install python3-enki2 libenki-dev)',
                allow_module_level=True)


def figure(out, *extra):
    return subprocess.run([sys.executable, '-m', 'shepherd_evolution.cli', 'figure', 'engines',
                           '--out', str(out), '--trials', '2', '--duration', '8',
                           '--questions', 'model', '--no-progress', *extra],
                          capture_output=True, text=True, timeout=600)


def test_a_small_study_writes_every_column_and_matches_in_process_trials(tmp_path):
    from shepherd_evolution.analysis.engine_study import COLUMNS, study_cells
    from shepherd_controller.presets import load_controller
    from shepherd_sim.seeding import trial_seeds
    from shepherd_sim.world import World
    done = figure(tmp_path)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / 'engines.csv') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == COLUMNS
    variants = {r['variant'] for r in rows}
    assert {'fast', 'pymunk', 'enki', 'enki_geometry', 'enki_open_goal'} <= variants
    assert all(r['trials'] == '2' and r['duration_s'] == '8' for r in rows)
    assert (tmp_path / 'engines.png').stat().st_size > 0
    assert 'Machine: ' in (tmp_path / 'engines.md').read_text()
    # the Enki cell's mean fitness is the mean of the in-process trials
    cell = next(c for c in study_cells() if c.key == 'model/table1/enki')
    ctrl = load_controller('table1')
    scn = cell.scenario(ctrl.sensor_states).replace(duration=8.0)
    table = np.asarray(ctrl.values, float).reshape(-1, 2)
    fits = [World(scn, int(s), 'enki').run(table).fitness for s in trial_seeds(1, 2)]
    row = next(r for r in rows if r['variant'] == 'enki' and r['condition'] == 'table1')
    assert float(row['fitness_mean']) == pytest.approx(np.mean(fits), rel=1e-5)
    # a second run reads every cell from the cache and writes the same table
    first = (tmp_path / 'engines.csv').read_text()
    again = figure(tmp_path, '--engines', 'fast')
    assert again.returncode == 0, again.stderr
    assert (tmp_path / 'engines.csv').read_text() == first
    # another question adds its rows; the model rows stay, read from the cache
    more = figure(tmp_path, '--engines', 'fast', '--questions', 'scaling')
    assert more.returncode == 0, more.stderr
    with open(tmp_path / 'engines.csv') as f:
        again_rows = list(csv.DictReader(f))
    assert [r for r in again_rows if r['question'] == 'model'] == rows
    assert {r['condition'] for r in again_rows if r['question'] == 'scaling'} == \
        {'m=13', 'm=15', 'm=20'}


def test_bad_study_options_are_one_line(tmp_path):
    for args in (['--engines', 'bullet'], ['--questions', 'colour'], ['--trials', '0']):
        done = figure(tmp_path, *args)
        assert done.returncode != 0
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr
