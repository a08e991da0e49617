"""Every path the figures use comes from here."""
from __future__ import annotations

import os
from pathlib import Path


def root() -> Path:
    """Return the repository root: SHEPHERD_ROOT (scripts/env.sh), else the working directory."""
    return Path(os.environ.get('SHEPHERD_ROOT', os.getcwd()))


def figures_dir() -> Path:
    """Return the default output folder of figures: <root>/figures/out."""
    return root() / 'figures' / 'out'


def data_dir(out: Path) -> Path:
    """Return the folder of cached simulation data behind the figures in `out` (created)."""
    d = Path(out) / 'data'
    d.mkdir(parents=True, exist_ok=True)
    return d
