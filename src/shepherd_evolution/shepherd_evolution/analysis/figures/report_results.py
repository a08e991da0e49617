"""`shepherd report --from-results DIR`: the report's blocks from shipped results, no simulation.

INPUTS names what a results folder holds for each figure of the paper and for the baselines
study; an input that is not there is named in its block ("not in results/: fig7b"). Every
other folder under DIR/figures/ (a study of this project: its CSVs and pictures) gets a block
of its own, checked by the figure module of the same name when it defines `check(res)`.
DIR/sources.yaml gives each input's command, machine and date.
Pictures and CSVs are copied into the report folder; Fig. 2 is redrawn from the run logs.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import shutil

from shepherd_sim.errors import ConfigError

from . import claims
from .report_block import Block

COPIED = ('.png', '.csv', '.md', '.gif', '.mp4')
SOURCES_FILE = 'sources.yaml'


@dataclass(frozen=True)
class Input:
    """One input of the report: a folder (or a CSV) of DIR and the CSV stem the checks read."""

    name: str                 # how the report names it: 'fig7b'
    figure: str               # the block it belongs to: '7'
    path: str                 # relative to DIR
    stem: str                 # the CSV the checks read: DIR/path/stem.csv

    def csv(self, results: Path) -> Path:
        return results / self.path / f'{self.stem}.csv'


EVOLUTIONS = ('evolution_30runs', 'evolution_default4', 'evolution_extended6',
              'evolution_paper4')
INPUTS = tuple([Input(e, '2', e, 'fig_2') for e in EVOLUTIONS] + [
    Input('fig3', '3', 'figures/fig3', 'fig_3'),
    Input('fig4', '4', 'figures/fig4', 'fig_4'),
    Input('fig5', '5', 'figures', 'fig_5'),
    Input('fig6', '6', 'figures/fig6', 'fig_6'),
    Input('fig7a', '7', 'figures/fig7a', 'fig_7'),
    Input('fig7b', '7', 'figures/fig7b', 'fig_7'),
    Input('fig8', '8', 'figures/fig8', 'fig_8'),
    Input('dynamic_goal', 'dynamic_goal', 'figures/dynamic_goal', 'fig_dynamic_goal'),
    Input('baselines', 'baselines', 'baselines', 'baselines_grid'),
])
FIGURES = tuple(dict.fromkeys(i.figure for i in INPUTS))


def provenance(results: Path) -> tuple[str, dict]:
    """(machine, name -> {command, date, note, title}) from DIR/sources.yaml; empty without."""
    path = results / SOURCES_FILE
    if not path.exists():
        return '', {}
    from shepherd_sim.config import load_yaml
    data = load_yaml(path, 'results sources file')
    inputs = data.get('inputs') or {}
    if not isinstance(inputs, dict):
        raise ConfigError(f'{path}: inputs must be a mapping of input names')
    return str(data.get('machine') or ''), inputs


def _made(machine: str, entry: dict, name: str) -> tuple[str | None, str]:
    if not entry:
        return None, f'{name}: command, machine and date not recorded in {SOURCES_FILE}'
    where = entry.get('machine') or machine or 'machine not recorded'
    note = f'; {entry["note"]}' if entry.get('note') else ''
    return entry.get('command'), f'{name}: {where}, {entry.get("date", "date not recorded")}' \
                                 f'{note}'


def _present(results: Path, item: Input) -> bool:
    if item.figure == '2':
        folder = results / item.path
        return (folder / 'log.jsonl').exists() or any(folder.glob('run_*/log.jsonl'))
    return item.csv(results).exists()


def _copy(src_folder: Path, dest: Path, stem: str | None = None, recursive=False) -> list[Path]:
    """Copy the pictures and data of a folder (only files named stem.* when given)."""
    pattern = '**/*' if recursive else '*'
    out = []
    for p in sorted(src_folder.glob(pattern)):
        if not p.is_file() or p.suffix not in COPIED:
            continue
        if stem is not None and p.stem != stem:
            continue
        if 'data' in p.relative_to(src_folder).parts:      # a sweep's cell cache
            continue
        target = dest / p.relative_to(src_folder)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, target)
        out.append(target)
    return out


def _evolution(results: Path, item: Input, dest: Path) -> list[Path]:
    """Fig. 2 of one evolution folder, redrawn from its logs (one run or many)."""
    from . import common, fig_2
    runs = fig_2.load_logs(results / item.path)
    rows = fig_2.dynamics(runs)
    dest.mkdir(parents=True, exist_ok=True)
    common.write_csv(dest / 'fig_2.csv', rows, fig_2.COLUMNS)
    fig_2.draw(rows, len(runs), dest / 'fig_2.png')
    return [dest / 'fig_2.csv', dest / 'fig_2.png']


def _titles():
    from ...commands.report import TITLES
    return TITLES


def blocks(results, out) -> list[Block]:
    """Copy the inputs of `results` into `out` and return the report's blocks."""
    results, out = Path(results), Path(out)
    if not results.is_dir():
        raise ConfigError(f'--from-results {str(results)!r} is not a folder')
    machine, sources = provenance(results)
    absent = f'not in {results.name}/'
    parts = {figure: _gather(results, out, figure, machine, sources) for figure in FIGURES}
    parts.update(_studies(results, out, machine, sources))
    files, missing, labels = {}, {}, {}
    for part in parts.values():      # a check may read another's CSV (Fig. 8, Fig. 5, Fig. 7)
        for stem, paths in part['files'].items():
            files.setdefault(stem, []).extend(paths)
        for stem, names in part['missing'].items():
            missing.setdefault(stem, []).extend(names)
        labels.update(part['labels'])
    res = claims.Results(files, base=out, missing=missing, absent=absent, labels=labels)
    found = []
    for name, part in parts.items():
        lacking = [n for names in part['missing'].values() for n in names]
        check = claims.checks_of(name)
        found.append(Block(
            name=name, title=part.get('title') or _titles().get(name, name),
            pictures=tuple(part['pictures']), data=tuple(part['data']),
            command='\n'.join(part['commands']) or None, made='; '.join(part['lines']),
            note=f'{absent}: {", ".join(lacking)}' if lacking else '',
            claims=tuple(check(res)) if check and (part['files'] or name in FIGURES) else ()))
    return found


def _part() -> dict:
    return {'files': {}, 'missing': {}, 'labels': {}, 'commands': [], 'lines': [],
            'pictures': [], 'data': []}


def _gather(results: Path, out: Path, figure: str, machine: str, sources: dict) -> dict:
    """Copy the inputs of one figure of the paper (or of the baselines); what they hold."""
    part = _part()
    for item in (i for i in INPUTS if i.figure == figure):
        if not _present(results, item):
            part['missing'].setdefault(item.stem, []).append(item.name)
            continue
        dest = out / item.name
        if figure == '2':
            copied = _evolution(results, item, dest)
        else:
            copied = _copy(results / item.path, dest,
                           stem=item.stem if item.path == 'figures' else None)
        csv = dest / f'{item.stem}.csv'
        part['files'].setdefault(item.stem, []).append(csv)
        part['labels'][csv] = (f'{results.name}/{item.path} (run logs)' if figure == '2' else
                               f'{results.name}/{item.path}/{item.stem}.csv')
        part['data'] += [str(p.relative_to(out)) for p in copied if p.suffix != '.png']
        part['pictures'] += [str(p.relative_to(out)) for p in copied if p.suffix == '.png']
        command, line = _made(machine, sources.get(item.name) or {}, item.name)
        part['commands'] += [command] if command else []
        part['lines'].append(line)
    return part


def _studies(results: Path, out: Path, machine: str, sources: dict) -> dict:
    """Copy every folder under results/figures/ that no input names; return their parts."""
    from . import figure_module, figure_names
    known = {Path(i.path).parts[1] for i in INPUTS if i.path.startswith('figures/')}
    folder = results / 'figures'
    found = {}
    if not folder.is_dir():
        return found
    modules = set(figure_names())
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and p.name not in known):
        copied = _copy(sub, out / sub.name, recursive=True)
        if not copied:
            continue
        entry = sources.get(sub.name) or {}
        command, line = _made(machine, entry, sub.name)
        part = _part()
        for p in copied:
            rel = str(p.relative_to(out))
            (part['pictures'] if p.suffix == '.png' else part['data']).append(rel)
            if p.suffix == '.csv':      # NAME/NAME.csv is the study's; others stay its own
                stem = p.stem if p.stem == sub.name else f'{sub.name}/{p.stem}'
                part['files'].setdefault(stem, []).append(p)
                part['labels'][p] = f'{results.name}/figures/{rel}'
        part['commands'] += [command] if command else []
        part['lines'].append(line)
        title = entry.get('title') or (figure_module(sub.name).DESCRIPTION
                                       if sub.name in modules else sub.name)
        part['title'] = f'{title} ({results.name}/figures/{sub.name})'
        found[sub.name] = part
    return found
