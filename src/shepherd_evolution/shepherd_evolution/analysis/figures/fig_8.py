"""Fig. 8: snapshots of 10 shepherds with the extended (6-state) controller and 100 sheep."""
from __future__ import annotations

from .snapshots import SnapshotOptions as Options

DESCRIPTION = 'Fig. 8: snapshot sequence of one trial with the extended controller (m=10, n=100)'
SHEEP = 100       # Fig. 8 caption: 100 sheep


def add_arguments(parser):
    from . import common, snapshots
    common.add_common_arguments(parser, trials=1, quick_trials=1, controller='extended')
    snapshots.add_snapshot_arguments(parser)


def run(opts: Options) -> int:
    from . import snapshots
    return snapshots.run_figure(opts, '8', SHEEP)
