"""Which noise hurts more, sheep or goal readings, depends on the deadline: the measurement.

Table 1 at the paper's m = 10, n = 20 with false negatives p on the sheep readings only or on
the goal readings only (scenario keys sensor_noise, sensor_noise_on), plus the noise-free
reference. Every trial lasts the longest deadline and is traced; success at a shorter
deadline is read from its trace (the first T s of a longer trial are the trial of T s). Per
deadline also how the two noises fail:

* cage: a trial's cage has formed once the flock's RMS spread falls to CAGE_SPREAD_M;
  cage_fraction is the share of trials with a cage by the deadline;
* caged drift: from that time until the centroid enters the goal region (or the deadline),
  the net speed of the flock towards the goal; drift_ratio divides it by the noise-free one.
"""
from __future__ import annotations

from dataclasses import dataclass

DESCRIPTION = ('sheep-only against goal-only noise at several deadlines: success, cage '
               'formation and caged drift (traced trials)')
OUT = 'noise_deadline'
KINDS = ('sheep', 'goal')
KIND_COLOURS = {'sheep': 'tab:red', 'goal': 'tab:blue', 'none': 'black'}
LEVELS = (0.5, 0.6, 0.7, 0.8)
CAGE_SPREAD_M = 0.2      # noise-free Table 1 cages 20 sheep at 0.12-0.13 m RMS spread
COLUMNS = ['noise_on', 'p', 'deadline_s', 'trials', 'success_mean', 'success_std',
           'success_sem', 'cage_fraction', 'cage_time_median_s', 'caged_drift_cm_s',
           'caged_drift_sem', 'drift_ratio']


def add_arguments(parser):
    from .trace_run import add_trace_arguments
    add_trace_arguments(parser, trials=200, quick_trials=10, deadlines='750,1500,3000',
                        frame_seconds=5.0, out=OUT)
    parser.add_argument('--levels', default=','.join(map(str, LEVELS)), metavar='P,...',
                        help='noise levels p (default: 0.5,0.6,0.7,0.8)')
    parser.add_argument('--shepherds', type=int, default=10, help='m (default: 10)')
    parser.add_argument('--sheep', type=int, default=20, help='n (default: 20)')


@dataclass(frozen=True)
class DeadlineOptions:
    """The options of `shepherd figure noise_deadline`, parsed once."""

    run: object               # TraceRunOptions
    levels: tuple[float, ...]
    shepherds: int
    sheep: int

    @classmethod
    def from_args(cls, args) -> 'DeadlineOptions':
        from shepherd_sim.errors import ConfigError
        from .trace_run import number_list, TraceRunOptions
        run = TraceRunOptions.from_args(args)
        levels = number_list(args.levels, '--levels')
        bad = [p for p in levels if not 0 < p <= 1]
        if bad:
            raise ConfigError(f'--levels: {bad[0]:g} must lie within (0, 1]')
        for name, v in (('--shepherds', args.shepherds), ('--sheep', args.sheep)):
            if v < 1:
                raise ConfigError(f'{name}={v} must be >= 1')
        return cls(run, levels, args.shepherds, args.sheep)


def curves(opts: DeadlineOptions):
    """(noise_on, p) of every cell: the noise-free reference, then each kind and level."""
    return [('none', 0.0)] + [(on, p) for on in KINDS for p in opts.levels]


def cells(opts: DeadlineOptions, ctrl):
    from shepherd_sim.config import ScenarioConfig
    from ..sweep import Cell
    base = ScenarioConfig(n_shepherds=opts.shepherds, n_sheep=opts.sheep,
                          duration=opts.run.duration, sensor_states=ctrl.sensor_states)
    out = []
    for on, p in curves(opts):
        scn = base if on == 'none' else base.replace(sensor_noise=p, sensor_noise_on=on)
        out.append(Cell(key=f'{on}/p={p:.3f}', scenario=scn, controller=tuple(ctrl.values),
                        frame_every=opts.run.frame_every(scn), meta={'noise_on': on, 'p': p}))
    return out


def cell_rows(opts: DeadlineOptions, cell, res) -> list[dict]:
    """One row per deadline of a traced cell (drift_ratio filled in by `measure`)."""
    import math
    import numpy as np
    from .. import traces as tr
    scn = cell.scenario
    times = tr.frame_times(scn, cell.frame_every, res.frames.shape[1])
    rows = []
    for d in opts.run.deadlines:
        success = [tr.success_at(t, times, d, scn.n_sheep) for t in res.frames]
        cage = [tr.first_time(t[:, tr.SPREAD], times, CAGE_SPREAD_M, d) for t in res.frames]
        drift = [tr.trial_summary(t, times, c, scn.goal_region_radius, until=d).drift
                 for t, c in zip(res.frames, cage) if not math.isnan(c)]
        caged = [c for c in cage if not math.isnan(c)]
        mean, sem = tr.mean_sem(success)
        dmean, dsem = tr.mean_sem(drift)
        rows.append({**cell.meta, 'deadline_s': d, 'trials': res.trials, 'success_mean': mean,
                     'success_std': float(np.std(success)), 'success_sem': sem,
                     'cage_fraction': len(caged) / res.trials,
                     'cage_time_median_s': float(np.median(caged)) if caged else math.nan,
                     'caged_drift_cm_s': 100 * dmean, 'caged_drift_sem': 100 * dsem})
    return rows


def measure(opts: DeadlineOptions):
    """Rows of the CSV (one per noise kind, level and deadline); simulates what is not cached."""
    import math
    ctrl = opts.run.load_controller()
    todo = cells(opts, ctrl)
    res = opts.run.sweep('noise_deadline').run(todo)
    rows = [r for c in todo for r in cell_rows(opts, c, res[c.key])]
    ref = {r['deadline_s']: r['caged_drift_cm_s'] for r in rows if r['noise_on'] == 'none'}
    for r in rows:
        base = ref[r['deadline_s']]
        r['drift_ratio'] = r['caged_drift_cm_s'] / base if base and not math.isnan(base) \
            else math.nan
    return rows, ctrl


def run(args) -> int:
    import time
    from . import common
    t0 = time.perf_counter()
    opts = DeadlineOptions.from_args(args)
    rows, ctrl = measure(opts)
    out = opts.run.out
    common.write_csv(out / 'noise_deadline.csv', rows, COLUMNS)
    plot(opts, rows, ctrl, out / 'noise_deadline.png')
    for r in rows:
        print(f'{r["noise_on"]:>5s} p={r["p"]:.2f} {r["deadline_s"]:6g} s: success '
              f'{100 * r["success_mean"]:5.1f} %, cage in {100 * r["cage_fraction"]:5.1f} % '
              f'of the trials, caged drift {r["caged_drift_cm_s"]:.3f} cm/s '
              f'({r["drift_ratio"]:.2f} of noise-free)')
    common.done(out / 'noise_deadline.png', t0)
    return 0


def plot(opts: DeadlineOptions, rows, ctrl, path) -> None:
    import numpy as np
    from . import style
    plt = style.pyplot()
    D = len(opts.run.deadlines)
    fig, axes = plt.subplots(2, max(D, 2), figsize=(2.6 * max(D, 2), 5.0), squeeze=False)
    last = opts.run.deadlines[-1]
    for on in KINDS:
        c = KIND_COLOURS[on]
        for k, d in enumerate(opts.run.deadlines):
            pts = [r for r in rows if r['noise_on'] == on and r['deadline_s'] == d]
            axes[0, k].errorbar([r['p'] for r in pts], [100 * r['success_mean'] for r in pts],
                                yerr=[100 * r['success_sem'] for r in pts], color=c,
                                marker='o', ms=3, capsize=2, label=f'noise on {on} readings')
            axes[0, k].set_title(f'deadline {d:g} s')
            axes[0, k].set_ylim(-3, 103)
            axes[0, k].set_xlabel('noise level p')
        pts = [r for r in rows if r['noise_on'] == on and r['deadline_s'] == last]
        axes[1, 0].plot([r['p'] for r in pts], [100 * r['cage_fraction'] for r in pts],
                        color=c, marker='o', ms=3)
        axes[1, 1].plot([r['p'] for r in pts], [r['drift_ratio'] for r in pts], color=c,
                        marker='o', ms=3)
    p = np.linspace(min(opts.levels), max(opts.levels), 20)
    axes[1, 1].plot(p, 1 - p, color='0.5', ls=':', label='1 - p')
    axes[0, 0].set_ylabel('success (%)')
    axes[1, 0].set_ylabel(f'trials with a cage by {last:g} s (%)')
    axes[1, 0].set_ylim(-3, 103)
    axes[1, 1].set_ylabel(f'caged drift / noise-free, by {last:g} s')
    axes[1, 1].set_ylim(bottom=0)
    for ax in axes[1, :2]:
        ax.set_xlabel('noise level p')
    for ax in axes[1, 2:]:
        ax.axis('off')
    h, lab = axes[0, 0].get_legend_handles_labels()
    h2, lab2 = axes[1, 1].get_legend_handles_labels()
    fig.legend(h + h2, lab + lab2, loc='upper center', bbox_to_anchor=(0.5, 0.0), ncol=3)
    fig.suptitle(f'{ctrl.name or "controller"}, m = {opts.shepherds}, n = {opts.sheep}, '
                 f'{opts.run.trials} trials per point, success +- s.e.m.')
    fig.tight_layout()
    style.save(fig, path)
