"""The paper's claims and this project's, checked against the CSVs of the figures.

Each `check_<figure>(res)` returns `Claim`s. A claim of the paper carries its quote (the
fragments of the sentence as they stand in the paper's text) and the paper's section; a claim
of this project has neither. Every row names the numbers it compares and the files they come
from (`Results.where`).

Verdicts: 'pass' (our numbers meet the statement), 'deviate' (they contradict it, and the
trial counts show it: the 95 % interval of a success rate lies beyond the threshold),
'not shown at this trial count' (they miss it, but the interval still holds the statement)
and 'not measured' (the files lack the points needed). A success rate is a mean over trials
of a fraction in 0..1, so its variance is at most p (1 - p) per trial and the Wilson score
interval over the trials bounds it. The thresholds are loose on purpose: they tell a
qualitative match from a mismatch.
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
import math
from pathlib import Path

from .common import read_csv

HOLDS, FAILS, UNSHOWN, MISSING = 'pass', 'deviate', 'not shown at this trial count', \
    'not measured'
VERDICTS = (HOLDS, FAILS, UNSHOWN, MISSING)
MARKS = {HOLDS: '\u2713', FAILS: '\u2717', UNSHOWN: '?', MISSING: '\u2013'}
Z = 1.96                  # two-sided 95 % normal quantile of the intervals
MIN_TRIALS = 20           # fewer trials than this decide no check without a success rate


@dataclass(frozen=True)
class Claim:
    """One checked statement: whose it is, our numbers beside it and the verdict."""

    statement: str                       # the claim in a sentence (ours, or the paper's gist)
    ours: str                            # the numbers compared, and where they come from
    verdict: str
    quote: tuple[str, ...] = ()          # the paper's words, fragments in order
    section: str | None = None           # the paper's section of the quote

    @property
    def paper(self) -> bool:
        return bool(self.quote)


def paper_claim(quote, section, ours, verdict) -> Claim:
    quote = (quote,) if isinstance(quote, str) else tuple(quote)
    return Claim(' \u2026 '.join(quote), ours, verdict, quote, section)


def our_claim(statement, ours, verdict) -> Claim:
    return Claim(statement, ours, verdict)


class Results:
    """The CSVs the checks read, by stem ('fig_7'), each from one or more files."""

    def __init__(self, files: dict[str, list[Path]], *, base: Path | None = None,
                 missing: dict[str, list[str]] | None = None, absent: str = 'not run',
                 labels: dict[Path, str] | None = None, preview: bool = False):
        self.files = {k: [Path(p) for p in v] for k, v in files.items() if v}
        self.preview = preview            # a low-trial preview: no deviation without rates
        self.base = base
        self.labels = labels or {}        # path -> how a row names it
        self.missing = missing or {}      # stem -> names of the inputs that are not there
        self.absent = absent              # how a missing input is named: 'not in results/'

    @classmethod
    def folder(cls, out, preview: bool = False) -> 'Results':
        """Read the CSVs in one report folder, as a simulated report writes them."""
        out = Path(out)
        return cls({p.stem: [p] for p in sorted(out.glob('*.csv'))}, base=out,
                   absent='not built in this report', preview=preview)

    def decided(self, ok, trials: int | None) -> str:
        """Judge a check without a success rate; a preview never shows a deviation."""
        verdict = decided(ok, trials)
        return UNSHOWN if verdict == FAILS and self.preview else verdict

    def tables(self, stem) -> list[tuple[Path, list[dict]]]:
        return [(p, read_csv(p)) for p in self.files.get(stem, [])]

    def rows(self, stem) -> list[dict] | None:
        tables = self.tables(stem)
        return [r for _, rows in tables for r in rows] if tables else None

    def name(self, path: Path) -> str:
        if Path(path) in self.labels:
            return self.labels[Path(path)]
        if self.base is not None:
            try:
                return str(Path(path).relative_to(self.base.parent))
            except ValueError:
                pass
        return Path(path).name

    def where(self, stem) -> str:
        return ', '.join(self.name(p) for p in self.files.get(stem, [])) or self.lacking(stem)

    def where_rows(self, stem, keep) -> str:
        """Name the files of `stem` that hold a row for which keep(row) is true."""
        names = [self.name(p) for p, rows in self.tables(stem) if any(keep(r) for r in rows)]
        return ', '.join(names) or self.lacking(stem)

    def lacking(self, stem, what: str | None = None) -> str:
        names = self.missing.get(stem) or [what or stem]
        return f'{self.absent}: {", ".join(names)}'


@dataclass(frozen=True)
class Rate:
    """A success rate (mean over trials of a fraction in 0..1) and its trial count."""

    value: float
    trials: int

    @property
    def interval(self) -> tuple[float, float]:
        """Return the 95 % Wilson score interval of the rate over its trials."""
        n, p = self.trials, min(1.0, max(0.0, self.value))
        if n < 1:
            return 0.0, 1.0
        denom = 1 + Z * Z / n
        centre = (p + Z * Z / (2 * n)) / denom
        half = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / denom
        return max(0.0, centre - half), min(1.0, centre + half)

    def __str__(self) -> str:
        lo, hi = self.interval
        return f'{pct(self.value)} ({self.trials} trials, 95 % {pct(lo)}..{pct(hi)})'


def mean_rate(rates) -> Rate | None:
    """Return the mean of several rates, over all their trials (None: no rate)."""
    rates = [r for r in rates if r is not None]
    if not rates:
        return None
    return Rate(sum(r.value for r in rates) / len(rates), sum(r.trials for r in rates))


def at_least(rate: Rate | None, threshold: float) -> str:
    if rate is None:
        return MISSING
    if rate.value >= threshold - 1e-12:
        return HOLDS
    return FAILS if rate.interval[1] < threshold else UNSHOWN


def at_most(rate: Rate | None, threshold: float) -> str:
    if rate is None:
        return MISSING
    if rate.value <= threshold + 1e-12:
        return HOLDS
    return FAILS if rate.interval[0] > threshold else UNSHOWN


def above(a: Rate | None, b: Rate | None, margin: float = 0.0) -> str:
    """Check the claim a > b + margin: held, refuted by the intervals, or undecided."""
    if a is None or b is None:
        return MISSING
    if a.value > b.value + margin:
        return HOLDS
    return FAILS if a.interval[1] <= b.interval[0] + margin else UNSHOWN


def not_above(a: Rate | None, b: Rate | None, margin: float = 0.0) -> str:
    """Check the claim a <= b + margin: held, refuted by the intervals, or undecided."""
    if a is None or b is None:
        return MISSING
    if a.value <= b.value + margin:
        return HOLDS
    return FAILS if a.interval[0] > b.interval[1] + margin else UNSHOWN


def every(*verdicts) -> str:
    """Join the verdicts of a claim's parts: missing, then refuted, then undecided first."""
    for v in (MISSING, FAILS, UNSHOWN):
        if v in verdicts:
            return v
    return HOLDS


def decided(ok, trials: int | None) -> str:
    """Verdict of a check without a success rate: deviates only with MIN_TRIALS trials."""
    if ok is None:
        return MISSING
    if ok:
        return HOLDS
    return FAILS if trials is None or trials >= MIN_TRIALS else UNSHOWN


def pct(x) -> str:
    return 'n/a' if x is None or (isinstance(x, float) and math.isnan(x)) else f'{100 * x:.0f} %'


def _mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs) if xs else None


def _when(t) -> str:
    return 'never reached' if math.isnan(t) else f'reached at {t:g} s'


def _rate(row) -> Rate:
    return Rate(float(row['success_mean']), int(float(row.get('trials') or 0)))


# --- Fig. 2 -------------------------------------------------------------------------------

def _generation(rows, g):
    return next((float(r['best_median']) for r in rows if int(r['generation']) == g), None)


def check_2(res):
    tables = res.tables('fig_2')
    if not tables:
        return []
    long = [(p, rows) for p, rows in tables if rows and int(rows[-1]['generation']) >= 20]
    quote_rapid = ('During the first approximately 20 generations, the fitness values of the',
                   'best individuals improve rapidly.')
    quote_plateau = ('The fitness values continue to improve thereafter, but seem to approach '
                     'a stable plateau.')
    if not long:
        gens = ', '.join(f'{res.name(p)}: {rows[-1]["generation"] if rows else 0}'
                         for p, rows in tables)
        text = f'needs a run of >= 20 generations; generations in {gens}'
        return [paper_claim(quote_rapid, 'Results', text, MISSING),
                paper_claim(quote_plateau, 'Results', text, MISSING)]
    path, rows = max(long, key=lambda t: (int(t[1][0]['runs']), len(t[1])))
    runs = int(rows[0]['runs'])
    first, g20, last = _generation(rows, 1), _generation(rows, 20), float(
        rows[-1]['best_median'])
    glast = int(rows[-1]['generation'])
    who = f'{res.name(path)}, {"median of " if runs > 1 else ""}{runs} run{"s" * (runs > 1)}'
    out = [paper_claim(quote_rapid, 'Results',
                       f'best fitness {first:.2g} at generation 1 vs {g20:.2g} at generation '
                       f'20 ({who}; rapid: two decades or more)',
                       res.decided(None if None in (first, g20) else g20 <= first / 100, None))]
    if glast >= 40:
        out.append(paper_claim(
            quote_plateau, 'Results',
            f'best fitness {g20:.2g} at generation 20 vs {last:.2g} at generation {glast} '
            f'({who}; plateau: lower, by less than a decade)',
            res.decided(last <= g20 and last >= g20 / 10, None)))
    else:
        out.append(paper_claim(quote_plateau, 'Results',
                               f'needs >= 40 generations; {res.name(path)} has {glast}',
                               MISSING))
    return out


# --- Figs. 3 and 8 ------------------------------------------------------------------------

def _delivery(res, stem):
    rows = res.rows(stem)
    if not rows:
        return None
    from .snapshots import time_to_fraction
    return float(rows[-1]['in_goal_fraction']), time_to_fraction(rows)


def check_3(res):
    got = _delivery(res, 'fig_3')
    if got is None:
        return []
    final, t90 = got
    return [paper_claim('This results in the gradual movement of the agents (i.e., shepherds '
                        'and sheep) towards the goal.', 'Behavioral Analysis',
                        f'{pct(final)} of the sheep in the goal region at the end of the trial '
                        f'vs the 90 % of a success; 90 % {_when(t90)} ({res.where("fig_3")}, '
                        'one trial, as the figure)', res.decided(final >= 0.9, None))]


def _deliver_median(res, controller, m, n):
    """(median time to deliver 90 %, trials) of one baselines grid cell, or None."""
    for r in res.rows('baselines_grid') or []:
        if (r['controller'], int(r['m']), int(r['n'])) == (controller, m, n) and \
                int(r['trials']) > 0:
            return float(r['deliver_median_s']), int(r['trials'])
    return None


def _ratio_claim(res, controller, t100, t20, source100):
    if t100 is None or t20 is None or math.isnan(t100[0]) or math.isnan(t20[0]):
        return None, 'n/a'
    ratio = t100[0] / t20[0]
    text = (f'{controller}, m = 10: 90 % delivered at {t100[0]:g} s with 100 sheep '
            f'({source100}, {t100[1]} trial{"s" * (t100[1] > 1)}) vs {t20[0]:g} s with 20 '
            f'sheep ({res.where("baselines_grid")}, median of {t20[1]} trials): ratio '
            f'{ratio:.2f} (about twice: 1.5 to 2.5)')
    return 1.5 <= ratio <= 2.5, text


def check_8(res):
    got = _delivery(res, 'fig_8')
    out = []
    if got is not None:
        final, t90 = got
        out.append(paper_claim(
            'Figure 8: Sequence of snapshots showing how a group of 10 shepherds gather and '
            'move a group of 100 sheep towards the goal using the extended controller.',
            'caption of Figure 8',
            f'{pct(final)} of the 100 sheep in the goal region at the end vs the 90 % of a '
            f'success; 90 % {_when(t90)} ({res.where("fig_8")}, one trial, as the figure)',
            res.decided(final >= 0.9, None)))
    quote = 'The process of herding 100 sheep takes about twice the time than herding 20 sheep.'
    t20 = _deliver_median(res, 'extended', 10, 20)
    t100 = _deliver_median(res, 'extended', 10, 100)
    source100 = res.where('baselines_grid') + ', median'
    if t100 is None and got is not None:
        t100, source100 = (got[1], 1), res.where('fig_8')
    if t20 is None or t100 is None:
        if got is None and t20 is None:
            return out
        out.append(paper_claim(quote, 'Scalability Analysis',
                               'needs the extended controller at m = 10 with 20 and with 100 '
                               'sheep: ' + res.lacking('baselines_grid'), MISSING))
        return out
    ok, text = _ratio_claim(res, 'extended', t100, t20, source100)
    out.append(paper_claim(quote, 'Scalability Analysis', text,
                           res.decided(ok, min(t100[1], t20[1]))))
    return out


# --- Fig. 4 -------------------------------------------------------------------------------

def check_4(res):
    rows = res.rows('fig_4')
    if not rows:
        return []
    where = res.where('fig_4')
    names = [k for k in rows[0] if k != 'time_s']
    avg = {k: _mean(float(r[k]) for r in rows) for k in names}
    order = sorted(names, key=lambda k: -avg[k])
    k = max(1, len(rows) // 10)
    early = _mean(float(r['sheep']) for r in rows[:k])
    late = _mean(float(r['sheep']) for r in rows[k:])
    goal_early = _mean(float(r['goal']) for r in rows[:k])
    goal_peak = max(float(r['goal']) for r in rows)
    rest = ', '.join(f'{n} {avg[n]:.2f}' for n in order[2:])
    listing = (f'{order[0]} {avg[order[0]]:.2f} vs {order[1]} {avg[order[1]]:.2f}, the next'
               + (f' (then {rest})' if rest else ''))
    section = 'Behavioral Analysis'
    return [
        paper_claim('Shepherds most often detect nothing, followed by other shepherds.', section,
                    f'time-averaged shepherds per reading, the most: {listing} ({where})',
                    res.decided(order[:2] == ['nothing', 'shepherd'], None)),
        paper_claim('The detection of sheep seems to be relevant only in the initial '
                    'stages\u2014prior to the caging being completed.', section,
                    f'shepherds seeing sheep: {early:.2f} in the first 10 % of the trial vs '
                    f'{late:.2f} after ({where}; relevant only early: more than twice)',
                    res.decided(early > 2 * late, None)),
        paper_claim('The goal becomes more frequently observed as the agents approach it, '
                    'until the agents are caging it as well.', section,
                    f'shepherds seeing the goal: {goal_early:.2f} in the first 10 % vs a peak '
                    f'of {goal_peak:.2f} ({where}; more often: 1.5 times or more)',
                    res.decided(goal_peak > 1.5 * goal_early, None)),
    ]


# --- Fig. 5 -------------------------------------------------------------------------------

def _curve(rows, on):
    return {float(r['p']): _rate(r) for r in rows if r['noise_on'] == on}


def _level(curve, p):
    return next((r for q, r in curve.items() if abs(q - p) < 1e-9), None)


def check_5(res):
    rows = res.rows('fig_5')
    if not rows:
        return []
    where = res.where('fig_5')
    section = 'Noise Analysis'
    curves = {on: _curve(rows, on) for on in ('all', 'sheep', 'shepherd', 'goal')}
    a = curves['all']
    s0, s3, s5 = _level(a, 0.0), _level(a, 0.3), _level(a, 0.5)
    quote = ('The success rate decreases rapidly if the sensor is subjected to noise levels of '
             'more than $p = 0.3$ on *all* readings (black curve).')
    if None in (s0, s3, s5):
        out = [paper_claim(quote, section, f'needs p = 0, 0.3 and 0.5 on all readings ({where})',
                           MISSING)]
    else:
        out = [paper_claim(quote, section,
                           f'all readings: {s3} at p = 0.3 vs {s5} at p = 0.5, {pct(s0.value)} '
                           f'without noise ({where}; held to 0.3: within 15 points of p = 0; '
                           'fallen by 0.5: 25 points or more below)',
                           every(at_least(s3, s0.value - 0.15), at_most(s5, s0.value - 0.25)))]
    sh, go = curves['sheep'], curves['goal']
    levels = sorted(p for p in set(sh) & set(go) if p > 0)
    ms, mg = mean_rate(sh[p] for p in levels), mean_rate(go[p] for p in levels)
    deadlines = _deadline_means(res)
    by_deadline = ('; by deadline: ' + _deadline_text(deadlines, res.where('noise_deadline'))
                   if deadlines else '')
    out.append(paper_claim(
        'For example, if the shepherds cannot reliably detect the sheep (red curve) the '
        'performance is better than if they cannot reliably detect the goal (blue curve).',
        section, f'mean success over p > 0: noise on sheep {ms} vs noise on the goal {mg} '
                 f'({where}; better: 5 points or more){by_deadline}', above(ms, mg, 0.05)))
    sp = curves['shepherd']
    p5 = _level(sp, 0.5)
    out.append(paper_claim(
        'even at a noise level of $p = 0.5$, they succeed in solving the task cooperatively '
        'without any significant degradation in performance.', section,
        'needs p = 0 and 0.5 on shepherd readings' if p5 is None or s0 is None else
        f'noise on shepherd readings: {p5} at p = 0.5 vs {pct(s0.value)} without noise '
        f'({where}; no significant loss: within 10 points)',
        MISSING if p5 is None or s0 is None else at_least(p5, s0.value - 0.1)))
    return out


# --- Fig. 6 -------------------------------------------------------------------------------

def check_6(res, base_values=None):
    rows = res.rows('fig_6')
    if not rows:
        return []
    from shepherd_sim import paper
    where = res.where('fig_6')
    section = 'Sensitivity Analysis'
    base_values = base_values or paper.TABLE1
    cols = {}
    for r in rows:
        if r['param'] != 'unchanged':
            cols.setdefault(r['param'], {})[float(r['value'])] = _rate(r)
    base = next((_rate(r) for r in rows if r['param'] == 'unchanged'), None)
    means = {k: mean_rate(v.values()) for k, v in cols.items()}
    out = []
    if {'vl0', 'vr0'} <= set(means) and len(means) > 2:
        others = mean_rate(v for k, v in means.items() if k not in ('vl0', 'vr0'))
        zero = max(means['vl0'], means['vr0'], key=lambda r: r.value)
        out.append(paper_claim(
            'The controller is sensitive to the parameters associated with the sensor reading '
            'for nothing ($v_{\\ell,0}$ and $v_{r,0}$).', section,
            f'mean success over the sweep: vl0 {pct(means["vl0"].value)}, vr0 '
            f'{pct(means["vr0"].value)} vs the other parameters {others} ({where})',
            above(others, zero)))

    def split(param, other_value, below=True):
        c = cols.get(param, {})
        ok = [s for v, s in c.items() if (v < other_value if below else v > other_value)]
        bad = [s for v, s in c.items() if (v >= other_value if below else v <= other_value)]
        return mean_rate(ok), mean_rate(bad)
    if 'vl1' in cols and 'vr1' in cols:
        ok1, bad1 = split('vl1', base_values[3])
        ok2, bad2 = split('vr1', base_values[2], below=False)
        ok, bad = mean_rate((ok1, ok2)), mean_rate((bad1, bad2))
        verdict = MISSING if ok is None or base is None else every(
            at_least(ok, 0.75 * base.value), above(ok, bad) if bad else HOLDS)
        out.append(paper_claim(
            'the shepherd\u2019s motion when it detects a sheep ($I = 1$) is not highly '
            'critical, as long as $v_{\\ell,1} < v_{r,1}$ (i.e., the robot turns left).',
            section, f'mean success with vl1 < vr1 {ok} vs with vl1 >= vr1 {bad} ({where}; '
                     f'not critical: 75 % of the unchanged {pct(base and base.value)} or more)',
            verdict))
    if 'vl3' in cols:
        out.append(paper_claim(
            'When the shepherd detects the goal ($I = 3$), surprisingly, the velocity of the '
            'left wheel, $v_{\\ell,3}$, is not critical.', section,
            f'mean success over the vl3 sweep {means["vl3"]} vs unchanged '
            f'{pct(base and base.value)} ({where}; not critical: within 25 points)',
            MISSING if base is None else at_least(means['vl3'], base.value - 0.25)))
    if 'vl2' in cols:
        ok, bad = split('vl2', base_values[5] + 1e-9)
        out.append(paper_claim(
            'When the shepherd detects another shepherd, there is some leeway in sensitivity as '
            'long as $v_{\\ell,2} \\leq v_{r,2}$', section,
            f'mean success with vl2 <= vr2 {ok} vs with vl2 > vr2 {bad} ({where})',
            above(ok, bad)))
    return out


# --- Fig. 7 -------------------------------------------------------------------------------

def _panel(rows, panel):
    return {(int(r['m']), int(r['n'])): _rate(r) for r in rows if r['panel'] == panel}


def check_7(res):
    rows = res.rows('fig_7')
    if not rows:
        return []
    where = res.where('fig_7')
    where_a = res.where_rows('fig_7', lambda r: r['panel'] == 'a')
    section = 'Scalability Analysis'
    a, b = _panel(rows, 'a'), _panel(rows, 'b')
    up, beyond = ('The performance of the shepherd\u2019s controller scales well up to 70 sheep '
                  'and 10 shepherds (which is the number of shepherds that was used during '
                  'optimization).'), ('Beyond this point, however, the performance', 'degrades.')
    out = []
    upto = mean_rate(s for (m, n), s in a.items() if m == 10 and n <= 70)
    past = mean_rate(s for (m, n), s in a.items() if m == 10 and n > 70)
    if upto is None or past is None:
        text = 'needs m = 10 with n <= 70 and n > 70 in panel (a) ' + (
            f'({where_a})' if a else f'({res.lacking("fig_7", "panel (a)")})')
        out += [paper_claim(up, section, text, MISSING),
                paper_claim(beyond, section, text, MISSING)]
    else:
        out += [paper_claim(up, section, f'Table 1, m = 10: mean success for n <= 70 {upto} '
                                         f'vs the 90 % of scaling well ({where_a})',
                            at_least(upto, 0.9)),
                paper_claim(beyond, section, f'Table 1, m = 10: mean success for n > 70 {past} '
                                             f'vs {pct(upto.value)} for n <= 70 ({where_a}; '
                                             'degrades: 5 points or more lower)',
                            above(upto, past, 0.05))]
    quote_b = ('The performance of the extended controller scales far better with the number '
               'of sheep and shepherds.')
    both = sorted(set(a) & set(b))
    if both:
        ma, mb = mean_rate(a[k] for k in both), mean_rate(b[k] for k in both)
        out.append(paper_claim(quote_b, section,
                               f'mean success over the {len(both)} cells of both panels: '
                               f'extended (6-state) {mb} vs Table 1 (4-state) {ma} ({where})',
                               above(mb, ma)))
    else:
        missing = 'panel (b)' if a else 'panel (a)'
        out.append(paper_claim(quote_b, section, res.lacking('fig_7', missing), MISSING))
    out.append(_occlusion(res))
    many = mean_rate(s for (m, n), s in a.items() if m >= 15)
    if many is not None:
        out.append(our_claim('Table 1 fails with 15 or more shepherds, at every flock size '
                             '(Fig. 7a).',
                             f'Table 1, m >= 15: mean success {many} vs the 10 % of a failure '
                             f'({where_a})', at_most(many, 0.1)))
    return out


# --- The m >= 15 collapse (scaling_mechanism.csv) and the noise order (noise_deadline.csv) --

SEE_THROUGH = 'goal seen through robots'      # the label of that diagnostic's rows


def _mechanism(res):
    """{(series, m): row} of scaling_mechanism.csv at n = 20: 'table1', 'see_through', ..."""
    out = {}
    for r in res.rows('scaling_mechanism') or []:
        if int(r['n_sheep']) != 20:
            continue
        name = r['controller']
        if SEE_THROUGH in name:
            key = 'see_through'
        else:
            key = 'table1' if ',' not in name else name.split(', ', 1)[1]
        out[key, int(r['n_shepherds'])] = r
    return out


def _success_at(row, deadline):
    return Rate(float(row[f'success_{deadline:g}s_mean']), int(row['trials']))


def _occlusion(res):
    quote = ('We hypothesize that the reason for the drop in performance could be that the '
             'sight of the goal is occluded for most of the time.')
    rows = _mechanism(res)
    t10, t15, see = rows.get(('table1', 10)), rows.get(('table1', 15)), \
        rows.get(('see_through', 15))
    if t10 is None or t15 is None:
        return paper_claim(quote, 'Scalability Analysis',
                           'needs the traced Table 1 at m = 10 and 15 with 20 sheep: ' +
                           res.lacking('scaling_mechanism'), MISSING)
    where = res.where('scaling_mechanism')
    seen10, seen15 = float(t10['goal_visibility']), float(t15['goal_visibility'])
    text = (f'a shepherd pointing at the goal sees it {pct(seen15)} of the time at m = 15 vs '
            f'{pct(seen10)} at m = 10 ({where}; occluded most of the time: below 50 %)')
    if see is not None:
        text += (f'; a goal sensor that sees through robots: {_success_at(see, 1500)} at '
                 f'm = 15 vs Table 1 {pct(float(t15["success_1500s_mean"]))}')
    return paper_claim(quote, 'Scalability Analysis', text,
                       res.decided(seen15 < 0.5, int(t15['trials'])))


def check_scaling_mechanism(res):
    rows = _mechanism(res)
    ms = sorted(m for k, m in rows if k == 'table1')
    if not ms or 10 not in ms or 15 not in ms:
        return []
    where = res.where('scaling_mechanism')
    t10, t15 = rows['table1', 10], rows['table1', 15]
    ring = (float(t10['ring_radius_m']), float(t15['ring_radius_m']))
    drift = (float(t10['drift_cm_s']), float(t15['drift_cm_s']))
    trials = min(int(t10['trials']), int(t15['trials']))
    out = [our_claim('With 15 shepherds the ring around the flock widens and its drift towards '
                     'the goal stops; the goal is not hidden (Table 1, n = 20).',
                     f'ring radius {ring[1]:.2f} m at m = 15 vs {ring[0]:.2f} m at m = 10; '
                     f'drift {drift[1]:.2f} vs {drift[0]:.2f} cm/s ({where}; widens: larger; '
                     'stops: below a quarter)',
                     res.decided(ring[1] > ring[0] and drift[1] < drift[0] / 4, trials))]
    late = [d for d in (1500, 3000) if f'success_{d:g}s_mean' in t10]
    if len(late) == 2:
        gains = [(m, _success_at(rows['table1', m], 1500), _success_at(rows['table1', m], 3000))
                 for m in ms if 10 < m < 15]
        if gains:
            m, s15, s30 = max(gains, key=lambda g: g[2].value - g[1].value)
            out.append(our_claim('The collapse is sharp because success is counted at 1500 s: '
                                 'the cage still drifts in, more slowly (Table 1, n = 20).',
                                 f'm = {m}: success {s15} at 1500 s vs {s30} at 3000 s '
                                 f'({where}; 20 points or more later)', above(s30, s15, 0.2)))
    return out


def _deadline_means(res):
    """{deadline: {noise_on: Rate over p > 0}} of noise_deadline.csv."""
    by = {}
    for r in res.rows('noise_deadline') or []:
        if r['noise_on'] in ('sheep', 'goal') and float(r['p']) > 0:
            by.setdefault(float(r['deadline_s']), {}).setdefault(r['noise_on'], []).append(
                _rate(r))
    return {d: {on: mean_rate(v) for on, v in kinds.items()} for d, kinds in sorted(by.items())
            if {'sheep', 'goal'} <= set(kinds)}


def _deadline_text(means, where) -> str:
    return '; '.join(f'{d:g} s: sheep {pct(m["sheep"].value)} vs goal {pct(m["goal"].value)}'
                     for d, m in means.items()) + f' (mean over p > 0, {where})'


def check_noise_deadline(res):
    means = _deadline_means(res)
    if len(means) < 2:
        return []
    first, last = means[min(means)], means[max(means)]
    return [our_claim('Which noise hurts more, on the sheep or on the goal readings, depends on '
                      "the deadline: the paper's order at short trials, the reverse at long ones.",
                      _deadline_text(means, res.where('noise_deadline')),
                      every(above(first['sheep'], first['goal']),
                            above(last['goal'], last['sheep'])))]


# --- Dynamic goal -------------------------------------------------------------------------

def check_dynamic_goal(res):
    rows = res.rows('fig_dynamic_goal')
    if not rows:
        return []
    s = {r['motion']: _rate(r) for r in rows}
    moving = {k: v for k, v in s.items() if k != 'static'}
    listing = ', '.join(f'{k} {v}' for k, v in moving.items())
    static = f' vs static {pct(s["static"].value)}' if 'static' in s else ''
    worst = min(moving.values(), key=lambda r: r.value) if moving else None
    return [paper_claim('The controller still performs successfully (see the supplementary '
                        'materials for videos).', 'Scalability Analysis',
                        f'mean success with a moving goal: {listing}{static} '
                        f'({res.where("fig_dynamic_goal")}; successful: 70 % or more)',
                        at_least(worst, 0.7))]


# --- Baselines (this project's study, issue 21) ------------------------------------------

def _grid(res):
    rows = res.rows('baselines_grid')
    if rows is None:
        return None
    return {(r['controller'], int(r['m']), int(r['n'])): _rate(r)
            for r in rows if int(r['trials']) > 0}


def _best(grid, names, m, n):
    vals = [grid[k, m, n] for k in names if (k, m, n) in grid]
    return max(vals, key=lambda r: r.value) if vals else None


def check_baselines(res):
    """Check what computation buys, at the paper's m = 10, n = 20 and with one shepherd."""
    from ..baselines import DOGS
    grid = _grid(res)
    if grid is None:
        return []
    where = res.where('baselines_grid')
    tables = sorted({k for k, _, _ in grid if k not in DOGS})     # table1, extended or a file
    table, dog = _best(grid, tables, 10, 20), _best(grid, DOGS, 10, 20)
    table1, dog1 = _best(grid, tables, 1, 10), _best(grid, DOGS, 1, 10)
    out = [
        paper_claim('Our findings show that the shepherding problem does not fundamentally '
                    'require arithmetic computation or memory to be solved.', 'Abstract',
                    f'best computation-free controller at m = 10, n = 20: {table} vs the 90 % '
                    f'of a success ({where})', at_least(table, 0.9)),
        our_claim("Computing shepherds (Strömbom's dog) do not beat the computation-free ones at "
                  'm = 10, n = 20.',
                  f'best Strömbom dog {dog} vs best table {table} ({where}; not beaten: the dog '
                  'not 5 points or more above)',
                  not_above(dog, table, 0.05)),
        our_claim('A single shepherd herds nothing, computing or not (m = 1, n = 10; '
                  'docs/BASELINES.md).',
                  f'best Strömbom dog {dog1} vs best table {table1} ({where}; nothing: 10 % '
                  'or less)', every(at_most(dog1, 0.1), at_most(table1, 0.1))),
    ]
    t20, t100 = _deliver_median(res, 'table1', 10, 20), _deliver_median(res, 'table1', 10, 100)
    if t20 and t100:
        ok, text = _ratio_claim(res, 'table1', t100, t20, where + ', median')
        out.append(our_claim("Table 1 (not the extended controller) shows the paper's 'about "
                             "twice the time' for 100 sheep against 20.", text,
                             res.decided(ok, min(t20[1], t100[1]))))
    return out


# --- The cross-engine study (this project's, issue 24) -------------------------------------

def _engine_cells(res):
    """{(question, condition, variant): row} of engines.csv (None without the study)."""
    rows = res.rows('engines')
    if rows is None:
        return None
    return {(r['question'], r['condition'], r['variant']): r for r in rows}


def _cell_rate(cells, key):
    row = cells.get(key)
    return _rate(row) if row is not None and int(row['trials']) > 0 else None


def _cell_median(cells, key):
    """(median time to 90 %, trials) of a cell; nan if the median trial did not deliver."""
    row = cells.get(key)
    return None if row is None else (float(row['deliver_median_s']), int(row['trials']))


def check_engines(res):
    """Check what Enki, the paper's simulator, says about our modelling choices and findings."""
    cells = _engine_cells(res)
    if cells is None:
        return []
    where = res.where('engines')
    rate = functools.partial(_cell_rate, cells)
    t1, literal = rate(('model', 'table1', 'enki')), rate(('model', 'printed+camera', 'enki'))
    m13, m15 = rate(('scaling', 'm=13', 'enki')), rate(('scaling', 'm=15', 'enki'))
    sheep, goal = rate(('noise', 'sheep/p=0.7', 'enki')), rate(('noise', 'goal/p=0.7', 'enki'))
    out = [
        our_claim("In Enki, the paper's simulator, our default model herds and the paper-literal "
                  'one does not (Table 1, m = 10, n = 20), as in our engines.',
                  f'Enki, default model {t1} vs literal model with a camera {literal} '
                  f'({where}; herds: 90 % or more; does not: 20 % or less)',
                  every(at_least(t1, 0.9), at_most(literal, 0.2))),
        our_claim('In Enki too, Table 1 collapses between 13 and 15 shepherds (n = 20).',
                  f'Enki, m = 15: {m15} vs m = 13: {m13} ({where}; collapses: 10 % or less at '
                  'm = 15 after 50 % or more at m = 13)',
                  every(at_most(m15, 0.1), at_least(m13, 0.5))),
        our_claim('At 1500 s Enki tolerates goal-only false negatives better than sheep-only '
                  "ones (p = 0.7): the reverse of the paper's order, as the deadline decides it.",
                  f'Enki, goal-only noise {goal} vs sheep-only noise {sheep} ({where}; better: '
                  'above)', above(goal, sheep)),
    ]
    enki, fast = (_cell_median(cells, ('model', 'table1', v)) for v in ('enki', 'fast'))
    if enki is not None and fast is not None:
        ok = None if math.isnan(enki[0]) or math.isnan(fast[0]) else enki[0] < fast[0]
        out.append(our_claim("Enki's flock arrives sooner than ours (Table 1, m = 10, n = 20).",
                             f'median time to deliver 90 % of the sheep: Enki {enki[0]:g} s '
                             f'({enki[1]} trials) vs fast {fast[0]:g} s ({fast[1]} trials) '
                             f'({where}; sooner: less)', res.decided(ok, min(enki[1], fast[1]))))
    return out


CHECKS = {'2': check_2, '3': check_3, '4': check_4, '5': check_5, '6': check_6, '7': check_7,
          '8': check_8, 'dynamic_goal': check_dynamic_goal, 'baselines': check_baselines,
          'scaling_mechanism': check_scaling_mechanism, 'noise_deadline': check_noise_deadline,
          'engines': check_engines}


def checks_of(name: str):
    """Return the check of a figure: here, or its module's own `check(res)` (or None)."""
    if name in CHECKS:
        return CHECKS[name]
    from . import figure_module, figure_names
    if name in figure_names():
        return getattr(figure_module(name), 'check', None)
    return None
