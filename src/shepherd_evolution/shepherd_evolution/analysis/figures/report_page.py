"""The report's one-page view, report.html: the paper's claims, then this project's.

Two sections with the headings of report_block: "The paper's claims" (each row quotes the
paper's sentence and names its section, beside our numbers, their source and a verdict) and
"This project's claims" (the baselines study and every other study of ours). A figure's
pictures and command stand in the section of its claims. The page links the pictures of the
report folder, so it opens from there in any browser.
"""
from __future__ import annotations

from html import escape
from pathlib import Path

from . import claims
from .report_block import OURS_HEADING, PAPER_HEADING, summary_text

CSS = """body{font-family:system-ui,sans-serif;max-width:1250px;margin:1em auto;color:#222}
section{display:flex;gap:1.5em;border-top:1px solid #ccc;padding:1em 0}
.pics{flex:1 1 50%}.pics img{max-width:100%;display:block;margin-bottom:.5em}
.claims{flex:1 1 50%}table{border-collapse:collapse;width:100%;font-size:.9em}
td,th{border-bottom:1px solid #eee;padding:.3em;text-align:left;vertical-align:top}
.pass{color:#1a7f37;font-weight:bold}.deviate{color:#cf222e;font-weight:bold}
.unshown{color:#9a6700}.missing{color:#777}q{font-style:italic}small{color:#555}
pre{white-space:pre-wrap;font-size:.8em;background:#f6f8fa;padding:.5em}
h1{font-size:1.4em}h2{font-size:1.25em;margin-top:1.5em}h3{margin-top:0;font-size:1.05em}"""
CLASSES = {claims.HOLDS: 'pass', claims.FAILS: 'deviate', claims.UNSHOWN: 'unshown',
           claims.MISSING: 'missing'}


def mark(verdict: str) -> str:
    return f'{claims.MARKS.get(verdict, "")} {verdict}'


def _verdict(c) -> str:
    return f'<td class="{CLASSES.get(c.verdict, "")}">{escape(mark(c.verdict))}</td>'


def _paper_row(c) -> str:
    quote = ' \u2026 '.join(f'<q class="quote">{escape(q)}</q>' for q in c.quote)
    return (f'<tr class="paper"><td>{quote}<br><small>paper, {escape(c.section or "")}'
            f'</small></td><td>{escape(c.ours)}</td>{_verdict(c)}</tr>')


def _our_row(c) -> str:
    return f'<tr class="ours"><td>{escape(c.statement)}</td><td>{escape(c.ours)}</td>' \
           f'{_verdict(c)}</tr>'


def _table(rows, paper: bool) -> str:
    if not rows:
        return ''
    head = ('<tr><th>The paper says</th><th>We measured</th><th></th></tr>' if paper else
            '<tr><th>We claim</th><th>We measured</th><th></th></tr>')
    return '<table>' + head + ''.join(_paper_row(c) if paper else _our_row(c)
                                      for c in rows) + '</table>'


def _section(block, paper: bool, pictures: bool) -> str:
    pics = ''.join(f'<img src="{escape(p)}" alt="{escape(p)}">' for p in block.pictures) \
        if pictures else ''
    note = ''
    if block.error:
        note = f'<p class="deviate">failed: {escape(block.error)}</p>'
    elif block.note:
        note = f'<p><em>{escape(block.note)}</em></p>'
    made = ''
    if pictures and (block.command or block.made):
        made = (f'<pre>{escape(block.command or "command: not recorded")}</pre>' +
                (f'<p><small>{escape(block.made)}</small></p>' if block.made else ''))
    elif not pictures:
        note += '<p><small>pictures and command: in the other section</small></p>'
    left = f'<div class="pics">{pics or "<p><em>no picture</em></p>"}</div>' if pictures \
        else ''
    return (f'<section id="{escape(block.name)}-{"paper" if paper else "ours"}">{left}'
            f'<div class="claims"><h3>{escape(block.title)}</h3>{note}'
            f'{_table(block.rows(paper), paper)}{made}</div></section>')


def sections(blocks, paper: bool) -> list[str]:
    """Return the HTML sections under one heading (a block's rows of that kind)."""
    out = []
    for b in blocks:
        home = b.paper == paper
        if home or b.rows(paper):
            out.append(_section(b, paper, pictures=home))
    return out


def write_page(out, blocks, *, mode: str) -> Path:
    """Write out/report.html from the report's blocks; return its path."""
    out = Path(out)
    counts = escape(summary_text(blocks))
    page = (f'<!doctype html><html lang="en"><head><meta charset="utf-8"><title>Shepherding '
            f'with robots that do not compute: reproduction</title><style>{CSS}</style></head>'
            f'<body><h1>Shepherding with robots that do not compute: our figures beside the '
            f'paper</h1><p><strong>{escape(mode)}.</strong></p><p>{counts}. Verdicts: '
            f'{escape(", ".join(mark(v) for v in claims.VERDICTS))} (claims.py explains them). '
            f'Details and data: <a href="index.md">index.md</a>.</p>'
            f'<h2>{escape(PAPER_HEADING)}</h2>{"".join(sections(blocks, True))}'
            f'<h2>{escape(OURS_HEADING)}</h2>{"".join(sections(blocks, False))}'
            '</body></html>\n')
    path = out / 'report.html'
    path.write_text(page, encoding='utf-8')
    return path
