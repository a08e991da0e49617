"""The cross-engine study: fast, pymunk and Enki on what only the paper's simulator settles.

Questions (docs/FIDELITY.md, "The paper's simulator"):
* `model`: does Enki need our three modelling choices? Table 1 in the default model and in the
  paper-literal one (FIDELITY.md's `printed` sheep; its thin ray as a ray in our code, and as
  Enki's camera, which has a field of view, in the `printed+camera` variant);
* `scaling`: does Table 1 collapse at m >= 15 in Enki, as in our engines?
* `noise`: sheep-only against goal-only false negatives: which does Enki tolerate better?
* `more` (optional): the evolved and extended presets, p = 0.6, n = 50 and n = 100.

Every cell runs 1500 s trials on the sweep's shared trial seeds and keeps each trial's time to
deliver 90 % of the sheep. A cell's run is an engine `variant`: fast and pymunk as the default
model has them (non-solid goal), fast with a solid goal, and Enki with the paper's blue cylinder
(solid) and its camera unless the variant says otherwise.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from shepherd_sim.config import ScenarioConfig

from .fidelity import CAMERA, PRINTED

QUESTIONS = ('model', 'scaling', 'noise', 'more')
REQUIRED = ('model', 'scaling', 'noise')
DELIVER_FRACTION = 0.9
COLUMNS = ['question', 'condition', 'variant', 'engine', 'sensing', 'goal_solid', 'model',
           'controller', 'm', 'n', 'duration_s', 'trials', 'success_mean', 'success_std',
           'fitness_mean', 'deliver_median_s', 'delivered']


@dataclass(frozen=True)
class Variant:
    """How one engine runs a cell."""

    name: str
    engine: str
    sensing: str          # 'camera' (Enki only), 'geometry' (our line-of-sight code)
    goal_solid: bool

    def world(self) -> dict:
        out = {'goal_solid': self.goal_solid}
        if self.engine == 'enki':
            out['enki_sensing'] = self.sensing
        return out


FAST = Variant('fast', 'fast', 'geometry', False)
FAST_SOLID = Variant('fast_solid', 'fast', 'geometry', True)
PYMUNK = Variant('pymunk', 'pymunk', 'geometry', False)
ENKI = Variant('enki', 'enki', 'camera', True)
ENKI_GEOMETRY = Variant('enki_geometry', 'enki', 'geometry', True)
ENKI_OPEN_GOAL = Variant('enki_open_goal', 'enki', 'camera', False)
VARIANTS = (FAST, FAST_SOLID, PYMUNK, ENKI, ENKI_GEOMETRY, ENKI_OPEN_GOAL)
OURS = {FAST: 100, FAST_SOLID: 100, PYMUNK: 100}

MODELS = {'default': {}, 'printed': PRINTED, 'printed+camera': {**PRINTED, **CAMERA}}


@dataclass(frozen=True)
class StudyCell:
    """One condition of one question, run by one engine variant with `trials` trials."""

    question: str
    condition: str
    variant: Variant
    trials: int
    model: str = 'default'
    controller: str = 'table1'
    m: int = 10
    n: int = 20
    noise: float = 0.0
    noise_on: str = 'all'
    duration: float = 1500.0

    @property
    def key(self) -> str:
        return f'{self.question}/{self.condition}/{self.variant.name}'

    def scenario(self, sensor_states: int) -> ScenarioConfig:
        scn = ScenarioConfig(n_shepherds=self.m, n_sheep=self.n, duration=self.duration,
                             sensor_states=sensor_states, sensor_noise=self.noise,
                             sensor_noise_on=self.noise_on)
        return scn.replace(**MODELS[self.model], **self.variant.world())


def _cells(question, condition, enki: dict, ours: dict | None = None, **kw) -> list[StudyCell]:
    runs = {**(OURS if ours is None else ours), **enki}
    return [StudyCell(question, condition, v, t, **kw) for v, t in runs.items()]


def study_cells() -> list[StudyCell]:
    """Every cell of the study, required questions first, in the order they should run."""
    cells = _cells('model', 'table1', {ENKI: 100, ENKI_GEOMETRY: 50, ENKI_OPEN_GOAL: 50})
    cells += _cells('model', 'printed+camera', {ENKI: 100}, model='printed+camera')
    cells += _cells('model', 'printed', {ENKI_GEOMETRY: 50}, model='printed')
    for m in (13, 15, 20):
        cells += _cells('scaling', f'm={m}', {ENKI: 50}, m=m)
    for on in ('sheep', 'goal'):
        cells += _cells('noise', f'{on}/p=0.7', {ENKI: 50}, noise=0.7, noise_on=on)
    cells += _cells('more', 'evolved', {ENKI: 50}, controller='evolved')
    cells += _cells('more', 'extended', {ENKI: 50}, controller='extended')
    for on in ('sheep', 'goal', 'all'):
        cells += _cells('more', f'{on}/p=0.6', {ENKI: 50}, noise=0.6, noise_on=on)
    for n in (50, 100):
        cells += _cells('more', f'n={n}', {ENKI: 50}, n=n)
    return cells


def row(cell: StudyCell, res) -> dict:
    """Return the CSV row of a finished cell (res: sweep.CellResult)."""
    times = np.asarray(res.deliver_s, float)
    # Median over every trial, an undelivered one counting as later than any (nan if the
    # median trial did not deliver).
    median = float(np.median(np.where(np.isnan(times), np.inf, times)))
    if not math.isfinite(median):
        median = math.nan
    done = times[~np.isnan(times)]
    summary = res.row()
    return {'question': cell.question, 'condition': cell.condition, 'variant': cell.variant.name,
            'engine': cell.variant.engine,
            'sensing': cell.variant.sensing, 'goal_solid': int(cell.variant.goal_solid),
            'model': cell.model, 'controller': cell.controller, 'm': cell.m, 'n': cell.n,
            'duration_s': cell.duration, **{k: summary[k] for k in COLUMNS if k in summary},
            'deliver_median_s': median, 'delivered': len(done) / len(times)}


def machine_summary() -> str:
    """Cores, CPU model and vector instruction set of this machine, in one phrase."""
    import os
    model, flags = 'unknown CPU', set()
    try:
        for line in open('/proc/cpuinfo'):
            key, _, value = line.partition(':')
            if key.strip() == 'model name' and model == 'unknown CPU':
                model = value.strip()
            elif key.strip() == 'flags' and not flags:
                flags = set(value.split())
    except OSError:
        pass
    isa = 'AVX-512' if 'avx512f' in flags else 'AVX2, no AVX-512' if 'avx2' in flags else \
        'no AVX2'
    return f'{os.cpu_count()} cores, {model}, {isa}'


def markdown(rows: list[dict], command: str, when: str, versions: dict) -> str:
    """Tables of the study by question, with the machine, date, command and engine versions."""
    out = [f'Machine: {machine_summary()}. Date: {when}. Command: `{command}`.', '',
           'Engines: ' + '; '.join(f'{k} `{v}`' for k, v in versions.items()) + '.', '']
    for q in dict.fromkeys(r['question'] for r in rows):
        out += [f'**{q}**', '',
                '| condition | engine variant | sensing | solid goal | trials | success % '
                '(mean +- sd) | median time to 90 % (s) | trials delivering 90 % |',
                '|---|---|---|---|---|---|---|---|']
        for r in (r for r in rows if r['question'] == q):
            t = r['deliver_median_s']
            out.append(f"| {r['condition']} | {r['variant']} | {r['sensing']} | "
                       f"{'yes' if r['goal_solid'] else 'no'} | {r['trials']} | "
                       f"{100 * r['success_mean']:.1f} +- {100 * r['success_std']:.1f} | "
                       f"{'-' if t != t else f'{t:.0f}'} | {100 * r['delivered']:.0f} % |")
        out.append('')
    return '\n'.join(out)
