"""`shepherd figure NAME ...`: draw one figure of the paper (see figures/)."""
from __future__ import annotations

from ..analysis.figures import figure_module, figure_names


def add_arguments(parser):
    sub = parser.add_subparsers(dest='figure', metavar='NAME', title='figures', required=True)
    for name in figure_names():
        mod = figure_module(name)
        p = sub.add_parser(name, help=mod.DESCRIPTION, description=mod.DESCRIPTION)
        mod.add_arguments(p)


def run(args) -> int:
    from ..analysis.figures.common import cluster_summary
    from ..analysis.figures.options import options_for
    module = figure_module(args.figure)
    opts = options_for(module, args)          # below here only the frozen options travel
    status = module.run(opts)
    cluster_summary(opts)
    return status
