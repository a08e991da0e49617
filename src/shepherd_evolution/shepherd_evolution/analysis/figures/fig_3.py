"""Fig. 3: snapshots of 10 shepherds gathering 20 sheep and moving them to the goal."""
from __future__ import annotations

from .snapshots import SnapshotOptions as Options

DESCRIPTION = 'Fig. 3: snapshot sequence of one trial with the Table 1 controller (m=10, n=20)'


def add_arguments(parser):
    from . import common, snapshots
    common.add_common_arguments(parser, trials=1, quick_trials=1, controller='table1')
    snapshots.add_snapshot_arguments(parser)


def run(opts: Options) -> int:
    from shepherd_sim import paper
    from . import snapshots
    return snapshots.run_figure(opts, '3', paper.N_SHEEP)
