"""One module per figure of the paper: `fig_<name>.py`.

Each module defines `DESCRIPTION` (one line), `add_arguments(parser)`, `Options` (a frozen
dataclass of its options, options.py: the command parses the Namespace into it once) and
`run(opts) -> int`, and imports heavy packages inside `run` only. A module may define
`check(res)`: the claims the report checks against its CSVs (claims.py). Expensive
simulation data is cached under the output directory (`paths.py`) so plots can be redrawn
for free.
"""
from __future__ import annotations

import importlib
import pkgutil

FIGURE_PREFIX = 'fig_'


def figure_names() -> list[str]:
    """Names of the figure modules present, e.g. ['2', '3', ...]."""
    names = [m.name[len(FIGURE_PREFIX):] for m in pkgutil.iter_modules(__path__)
             if m.name.startswith(FIGURE_PREFIX)]
    return sorted(names, key=lambda n: (not n.isdigit(), int(n) if n.isdigit() else 0, n))


def figure_module(name: str):
    return importlib.import_module(f'{__name__}.{FIGURE_PREFIX}{name}')
