"""The report's one-page view, report.html: each figure beside the paper's statements.

One section per figure: our picture(s) on the left; on the right the paper's statements
(figures/claims.py) with our numbers and a mark, pass or deviate (or not measured), and the
command that made the figure. A summary at the top counts the marks. The page links the
PNGs of the report folder, so it opens from there in any browser.
"""
from __future__ import annotations

from html import escape
from pathlib import Path

from . import claims
from .report_index import pictures, QUICK_NOTE

CSS = """body{font-family:system-ui,sans-serif;max-width:1250px;margin:1em auto;color:#222}
section{display:flex;gap:1.5em;border-top:1px solid #ccc;padding:1em 0}
.pics{flex:1 1 55%}.pics img{max-width:100%;display:block;margin-bottom:.5em}
.claims{flex:1 1 45%}table{border-collapse:collapse;width:100%;font-size:.9em}
td,th{border-bottom:1px solid #eee;padding:.3em;text-align:left;vertical-align:top}
.pass{color:#1a7f37;font-weight:bold}.deviate{color:#cf222e;font-weight:bold}
.missing{color:#777}pre{white-space:pre-wrap;font-size:.8em;background:#f6f8fa;padding:.5em}
h2{margin-top:0;font-size:1.1em}"""
CLASSES = {claims.HOLDS: 'pass', claims.FAILS: 'deviate', claims.MISSING: 'missing'}


def mark(verdict: str) -> str:
    return f'{claims.MARKS.get(verdict, "")} {verdict}'


def write_page(out, steps, *, quick: bool, titles: dict) -> Path:
    """Write out/report.html from the report's steps and the figures' CSVs; return it."""
    out = Path(out)
    sections, tally = [], dict.fromkeys(CLASSES, 0)
    for step in steps:
        name = step['name']
        check = claims.CHECKS.get(name)
        rows = check(out) if check and step['command'] and not step['error'] else []
        for _, _, verdict in rows:
            tally[verdict] = tally.get(verdict, 0) + 1
        pics = ''.join(f'<img src="{escape(p)}" alt="{escape(p)}">'
                       for p in pictures(out, name)) if step['command'] else ''
        note = step['error'] and f'<p class="deviate">failed: {escape(step["error"])}</p>' \
            or (step['note'] and f'<p><em>{escape(step["note"])}</em></p>') or ''
        table = ''
        if rows:
            table = '<table><tr><th>Paper</th><th>Ours</th><th></th></tr>' + ''.join(
                f'<tr><td>{escape(a)}</td><td>{escape(b)}</td>'
                f'<td class="{CLASSES.get(c, "")}">{escape(mark(c))}</td></tr>'
                for a, b, c in rows) + '</table>'
        cmd = f'<pre>{escape(step["command"])}</pre>' if step['command'] else ''
        sections.append(f'<section><div class="pics">{pics or "<p><em>no figure</em></p>"}'
                        f'</div><div class="claims"><h2>{escape(titles.get(name, name))}</h2>'
                        f'{note}{table}{cmd}</div></section>')
    summary = ', '.join(f'<span class="{CLASSES[v]}">{tally[v]} {escape(mark(v))}</span>'
                        for v in CLASSES)
    mode = QUICK_NOTE if quick else 'paper scale'
    page = (f'<!doctype html><html lang="en"><head><meta charset="utf-8"><title>Shepherding '
            f'with robots that do not compute: reproduction</title><style>{CSS}</style></head>'
            f'<body><h1>Shepherding with robots that do not compute: our figures beside the '
            f'paper</h1><p>{escape(mode)}. Statements: {summary}. Details and data: '
            f'<a href="index.md">index.md</a>.</p>{"".join(sections)}</body></html>\n')
    path = out / 'report.html'
    path.write_text(page, encoding='utf-8')
    return path
