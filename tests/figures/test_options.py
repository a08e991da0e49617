"""The figures get frozen, typed options parsed once at the command, never the Namespace."""
from __future__ import annotations

import argparse
import dataclasses

import pytest

from shepherd_evolution import cli
from shepherd_evolution.analysis.figures import fig_5, options
from shepherd_evolution.distributed.cluster import ClusterOptions
from shepherd_evolution.scenario_args import ScenarioOptions
from shepherd_sim.errors import ConfigError


def test_a_figure_runs_on_its_frozen_options(tmp_path, monkeypatch):
    got = []
    monkeypatch.setattr(fig_5, 'run', lambda opts: got.append(opts) or 0)
    assert cli.main(['figure', '5', '--out', str(tmp_path), '--levels', '0,0.5', '--sheep', '7',
                     '--set', 'duration=30', '--trials', '3', '--no-progress']) == 0
    opts = got[0]
    assert type(opts) is fig_5.Options and not isinstance(opts, argparse.Namespace)
    assert opts.levels == '0,0.5' and opts.trials == 3 and opts.progress is False
    assert opts.out == tmp_path and opts.default_trials == (100, 4)
    assert opts.scenario == ScenarioOptions(sheep=7, sets=('duration=30',))
    assert opts.cluster == ClusterOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.trials = 5


def test_a_module_without_options_gets_frozen_ones_from_its_parser():
    class Module:
        pass
    args = argparse.Namespace(figure='x', quick=False, out=None, cache=None, trials=None,
                              seed=2, jobs=None, engine='fast', no_progress=False,
                              width=3, _trials=(10, 2), _controller=None, _own=(1, 2))
    opts = options.options_for(Module, args)
    assert opts.width == 3 and opts.seed == 2 and opts.default_trials == (10, 2)
    assert opts._own == (1, 2) and opts.no_progress is False     # what the module may read
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.width = 4


def test_the_engine_is_checked_against_the_engines_of_the_simulator(monkeypatch):
    from shepherd_sim import engines
    assert options.check_engine('fast') == 'fast'
    with pytest.raises(ConfigError, match="--engine='bullet' is not allowed; choose one of: fast"):
        options.check_engine('bullet')
    monkeypatch.setattr(engines, 'ENGINES', engines.ENGINES + ('bullet',))
    assert options.check_engine('bullet') == 'bullet'    # a new engine needs no change here
    parser = argparse.ArgumentParser()
    options.add_engine_argument(parser)
    assert parser.parse_args(['--engine', 'bullet']).engine == 'bullet'
