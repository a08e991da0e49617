"""Legends sit clear of the data: no drawn line passes through a legend's box."""
from __future__ import annotations

import numpy as np
import pytest

from shepherd_evolution import cli
from shepherd_evolution.analysis.figures import style

TINY = ['--quick', '--trials', '1', '--duration', '20', '--no-progress']


def legends(fig):
    return list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]


def crossings(fig) -> list[str]:
    """Name the lines with a drawn point inside a legend's box (display coordinates)."""
    fig.canvas.draw()
    boxes = [leg.get_window_extent() for leg in legends(fig)]
    assert boxes, 'the figure has no legend'
    hits = []
    for ax in fig.axes:
        for line in ax.lines:
            xy = np.asarray(line.get_xydata(), float)
            xy = xy[np.isfinite(xy).all(axis=1)]
            if len(xy) > 1:       # points along every segment, not only the vertices
                t = np.linspace(0, 1, 25)[:, None, None]
                xy = (xy[:-1] * (1 - t) + xy[1:] * t).reshape(-1, 2)
            pts = ax.transData.transform(xy)
            for box in boxes:
                if any(box.contains(x, y) for x, y in pts):
                    hits.append(line.get_label())
    return hits


@pytest.fixture
def drawn(monkeypatch):
    figs = []
    monkeypatch.setattr(style, 'save', lambda fig, path: figs.append(fig))
    return figs


# Fig. 4 over 300 s: the I = 0 curve climbs to the top right, where a legend used to sit
@pytest.mark.parametrize('name, extra', [('4', ['--duration', '300']),
                                         ('5', ['--levels', '0,0.5,1'])])
def test_figure_legends_leave_the_curves_free(tmp_path, drawn, name, extra):
    assert cli.main(['figure', name, '--out', str(tmp_path), *TINY, *extra]) == 0
    assert crossings(drawn[0]) == []


def test_robustness_legend_leaves_the_curves_free(tmp_path, drawn):
    from shepherd_evolution.analysis.figures.fig_baselines import draw_robustness
    rows = [{'controller': c, 'perturbation': part, 'value': v, 'success_mean': s}
            for c, part, pts in (
                ('table1', 'false_negative', ((0.0, 1.0), (0.5, 0.9), (1.0, 0.0))),
                ('strombom', 'sigma_cm', ((0.0, 0.02), (10.0, 0.0), (20.0, 0.0))),
                ('strombom', 'sensing_range_m', ((float('inf'), 0.05), (0.5, 0.0))))
            for v, s in pts]
    draw_robustness(tmp_path / 'r.png', rows, ['table1', 'strombom'], 10, 20, 4)
    assert crossings(drawn[0]) == []


@pytest.mark.parametrize('runs', [1, 3])
def test_fig2_legend_leaves_the_curves_free(tmp_path, drawn, runs):
    from shepherd_evolution.analysis.figures import fig_2
    logs = {f'run_{k}': [{'generation': g, 'best': 10.0 ** (18 - g + k)} for g in (1, 2, 3)]
            for k in range(runs)}
    fig_2.draw(fig_2.dynamics(logs), runs, tmp_path / 'f.png')
    assert crossings(drawn[0]) == []


def test_the_check_sees_a_legend_on_a_line(drawn):
    plt = style.pyplot()
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0.95, 0.95], label='top line')
    ax.set_ylim(0, 1)
    ax.legend(loc='upper right')
    assert crossings(fig) == ['top line']
