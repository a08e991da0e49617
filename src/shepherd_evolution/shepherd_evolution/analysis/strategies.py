"""Which strategy an evolution found: Table 1's, its mirror image, or another one.

The world is mirror-symmetric, so Table 1's strategy has a twin with the other handedness:
swap v_l and v_r in every reading. The two readings that decide the strategy (Fig. 6: the
I = 0 and I = 1 parameters are the critical ones) are compared by the sign of their turn:

* Table 1: nothing seen (I = 0) -> forward arc to the right (v_l > v_r > 0); sheep seen
  (I = 1) -> turn to the left (v_l < v_r). The shepherds orbit the flock clockwise.
* mirror: the same with left and right exchanged (v_r > v_l > 0, then v_l > v_r).
* other: any other combination (e.g. backing or spinning when nothing is seen).

    python -m shepherd_evolution.analysis.strategies RUN_DIR [--out FILE.csv]

reads RUN_DIR/run_*/final.yaml and RUN_DIR/post_evaluation.csv and writes one row per run:
post-evaluated success and fitness, the strategy, and the distance (largest difference of
the eight wheel speeds) to Table 1 and to its mirror image.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path
import sys

import numpy as np

TABLE1 = 'table1'
MIRROR = 'mirror'
OTHER = 'other'
COLUMNS = ['run', 'success_mean', 'fitness_mean', 'strategy', 'distance_table1',
           'distance_mirror', 'vl0', 'vr0', 'vl1', 'vr1', 'vl2', 'vr2', 'vl3', 'vr3']


def mirror(values) -> np.ndarray:
    """Return the same controller with left and right exchanged in every reading."""
    v = np.asarray(values, float).reshape(-1, 2)
    return v[:, ::-1].reshape(-1)


def strategy(values) -> str:
    """Table 1's strategy, its mirror image, or other (by the turns of readings 0 and 1)."""
    v = np.asarray(values, float).reshape(-1, 2)
    arc, turn = np.sign(v[0, 0] - v[0, 1]), np.sign(v[1, 0] - v[1, 1])
    if min(v[0]) <= 0:                   # no forward arc when nothing is seen
        return OTHER
    if arc > 0 and turn < 0:
        return TABLE1
    if arc < 0 and turn > 0:
        return MIRROR
    return OTHER


def distance(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


def study(run_dir) -> list[dict]:
    """One row per run of a `shepherd evolve` directory (see the module docstring)."""
    from shepherd_controller.presets import load_controller
    from shepherd_sim.errors import ConfigError
    d = Path(run_dir)
    post_path = d / 'post_evaluation.csv'
    if not post_path.exists():
        raise ConfigError(f'{str(post_path)!r} is missing: the experiment is not finished')
    with open(post_path, newline='') as f:
        post = {int(r['run']): r for r in csv.DictReader(f)}
    table1 = load_controller('table1').values
    rows = []
    for run in sorted(post):
        values = load_controller(str(d / f'run_{run:02d}' / 'final.yaml')).values
        rows.append({'run': run, 'success_mean': float(post[run]['success_mean']),
                     'fitness_mean': float(post[run]['fitness_mean']),
                     'strategy': strategy(values),
                     'distance_table1': distance(values, table1),
                     'distance_mirror': distance(values, mirror(table1)),
                     **{c: float(x) for c, x in zip(COLUMNS[6:], values)}})
    return rows


def main(argv=None) -> int:
    from shepherd_sim.errors import ShepherdError
    p = argparse.ArgumentParser(prog='python -m shepherd_evolution.analysis.strategies',
                                description=__doc__.split('\n\n')[0])
    p.add_argument('run_dir', metavar='RUN_DIR')
    p.add_argument('--out', default=None, metavar='FILE.csv',
                   help='output CSV (default: RUN_DIR/strategies.csv)')
    p.add_argument('--success', type=float, default=0.9,
                   help='post-evaluation success counted as "found a shepherd" (0.9)')
    args = p.parse_args(argv)
    try:
        rows = study(args.run_dir)
    except ShepherdError as exc:
        print(f'strategies: {exc}', file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.run_dir) / 'strategies.csv'
    with open(out, 'w', newline='') as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: f'{v:.6g}' if isinstance(v, float) else v for k, v in r.items()})
    good = [r for r in rows if r['success_mean'] >= args.success]
    print(f'{len(good)} of {len(rows)} runs reach >= {100 * args.success:g} % success in '
          'post-evaluation')
    for name in (TABLE1, MIRROR, OTHER):
        n_all = sum(r['strategy'] == name for r in rows)
        n_good = sum(r['strategy'] == name for r in good)
        print(f'  {name:7s}: {n_all:2d} runs, {n_good:2d} of them >= {100 * args.success:g} %')
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
