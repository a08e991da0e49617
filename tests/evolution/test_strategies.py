"""Classifying evolved controllers: Table 1's strategy, its mirror image, or another."""
import numpy as np
from shepherd_controller.policy import ControllerParams
from shepherd_controller.presets import load_controller, write_controller
from shepherd_evolution.analysis import strategies


def test_table1_its_mirror_and_the_shipped_evolved_controller():
    table1 = load_controller('table1').values
    assert strategies.strategy(table1) == strategies.TABLE1
    assert strategies.strategy(strategies.mirror(table1)) == strategies.MIRROR
    assert np.array_equal(strategies.mirror(strategies.mirror(table1)), table1)
    # docs/FIDELITY.md: the default-model evolution found the mirror image
    assert strategies.strategy(load_controller('evolved').values) == strategies.MIRROR
    assert strategies.strategy([0.9, 0.5, 0.9, 0.1, 0, 0, 1, 1]) == strategies.OTHER
    assert strategies.strategy([-0.5, -0.7, 0.0, 1.0, 0, 0, 1, 1]) == strategies.OTHER  # backing


def test_the_study_reads_finals_and_post_evaluation(tmp_path, capsys):
    table1 = load_controller('table1').values
    finals = [table1, tuple(strategies.mirror(table1)), (0.5,) * 8]
    for run, values in enumerate(finals):
        (tmp_path / f'run_{run:02d}').mkdir()
        write_controller(ControllerParams(values=tuple(float(v) for v in values)),
                         tmp_path / f'run_{run:02d}' / 'final.yaml')
    (tmp_path / 'post_evaluation.csv').write_text(
        'run,fitness_mean,fitness_std,success_mean,success_std,selected\n'
        '0,2e13,1e13,1.0,0,1\n1,3e13,1e13,0.95,0.1,0\n2,4e18,1e18,0.0,0,0\n')
    assert strategies.main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert '2 of 3 runs reach >= 90 % success' in out
    rows = (tmp_path / 'strategies.csv').read_text().splitlines()
    mirrored = f'{strategies.distance(table1, finals[1]):.6g}'
    assert rows[1].split(',')[3:6] == ['table1', '0', mirrored]
    assert rows[2].split(',')[3] == 'mirror' and rows[3].split(',')[3] == 'other'
