"""The report's index.md: the paper's claims, then this project's, with data and commands."""
from __future__ import annotations

import datetime
from pathlib import Path
import subprocess

from . import claims
from .paths import root
from .report_block import machine, OURS_HEADING, PAPER_HEADING, summary_text

FILES = {'2': 'fig_2', 'dynamic_goal': 'fig_dynamic_goal', 'baselines': 'baselines'}


def git_describe() -> str:
    try:
        r = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=root(),
                           capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(['git', 'status', '--porcelain', '--untracked-files=no'],
                               cwd=root(), capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    if r.returncode:
        return 'unknown'
    return r.stdout.strip() + (' (with local changes)' if dirty.stdout.strip() else '')


def pictures(out: Path, name: str) -> list[str]:
    stem = FILES.get(name, f'fig_{name}')
    return sorted(p.name for p in Path(out).glob(f'{stem}*.png'))


def data_files(out: Path, name: str) -> list[str]:
    stem = FILES.get(name, f'fig_{name}')
    return sorted(p.name for p in Path(out).iterdir()
                  if p.name.startswith(stem) and p.suffix in ('.csv', '.gif', '.mp4', '.md'))


def _cell(text: str) -> str:
    return str(text).replace('|', '\\|').replace('\n', ' ')


def _rows(block, paper: bool) -> list[str]:
    rows = block.rows(paper)
    if not rows:
        return []
    if paper:
        lines = ['| The paper says (section) | We measured | Verdict |', '|---|---|---|']
        lines += [f'| "{_cell(" … ".join(c.quote))}" ({_cell(c.section)}) | {_cell(c.ours)} | '
                  f'{claims.MARKS.get(c.verdict, "")} {c.verdict} |' for c in rows]
    else:
        lines = ['| We claim | We measured | Verdict |', '|---|---|---|']
        lines += [f'| {_cell(c.statement)} | {_cell(c.ours)} | '
                  f'{claims.MARKS.get(c.verdict, "")} {c.verdict} |' for c in rows]
    return lines + ['']


def _block(block, paper: bool) -> list[str]:
    home = block.paper == paper
    if not home and not block.rows(paper):
        return []
    lines = [f'### {block.title}', '']
    if block.error:
        lines += [f'**failed:** {block.error}', '']
    if block.note:
        lines += [f'*{block.note}*', '']
    if home:
        lines += [f'![{p}]({p})' for p in block.pictures] + ['']
        files = ', '.join(f'[{f}]({f})' for f in block.data)
        time = '' if block.seconds is None else f' Time: {block.seconds:.0f} s.'
        if files or block.command:
            lines += [f'Data: {files or "none"}.{time}', '']
        if block.made:
            lines += [block.made, '']
        if block.command:
            lines += [f'```bash\n{block.command}\n```', '']
    return lines + _rows(block, paper)


def write_index(out, blocks, *, mode: str, total: float) -> Path:
    """Write out/index.md (and out/scenario.yaml, the default scenario) and return its path."""
    from shepherd_sim.config import ScenarioConfig
    out = Path(out)
    (out / 'scenario.yaml').write_text(ScenarioConfig().to_yaml())
    now = datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')
    lines = ['# Shepherding with robots that do not compute: reproduction report', '',
             f'- built {now} on a {machine()}, git {git_describe()}, in {total:.0f} s',
             f'- mode: {mode}',
             f'- claims: {summary_text(blocks)}',
             "- one page with every figure beside the paper's statements and the verdicts: "
             '[report.html](report.html)',
             '- default scenario and simulation model: [scenario.yaml](scenario.yaml) '
             '(docs/MODEL.md explains the model choices)',
             '- verdicts and thresholds: `shepherd_evolution/analysis/figures/claims.py`', '']
    for heading, paper in ((PAPER_HEADING, True), (OURS_HEADING, False)):
        lines += [f'## {heading}', '']
        for block in blocks:
            lines += _block(block, paper)
    commands = [b.command for b in blocks if b.command]
    lines += ['## Reproduce', '', 'Every figure above, in order:', '', '```bash',
              *commands, '```', '']
    index = out / 'index.md'
    index.write_text('\n'.join(lines))
    return index
