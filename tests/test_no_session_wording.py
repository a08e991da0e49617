"""The project's text dates its figures by machine and date, never by a work "session".

The one technical use is the recorder's id in shepherd_msgs/RecorderProgress (`session`),
which the progress reports of recorders and the live view, the sim node's gate and their
tests carry as a field.
"""
from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
WORD = re.compile(r'\bsessions?\b', re.IGNORECASE)
TEXT = ('.md', '.py', '.yaml', '.yml', '.msg', '.txt', '.sh', '.cfg', '.xml', '.toml', '')
PLACES = ('README.md', 'docs', 'results', 'src', 'tests', 'benchmarks', 'scripts', 'rosdep')
FIELD_FILES = {'src/shepherd_msgs/msg/RecorderProgress.msg',
               'src/shepherd_sim/shepherd_sim/recorder_gate.py',
               'src/shepherd_sim/shepherd_sim/sim_node.py',
               'src/shepherd_evolution/shepherd_evolution/recording/progress.py',
               'tests/sim/test_recorder_gate.py'}
FIELD_ROW = re.compile(r'^\| `session` \|')       # README's table of RecorderProgress


def project_files():
    for place in PLACES:
        path = ROOT / place
        for p in ([path] if path.is_file() else sorted(path.rglob('*'))):
            rel = p.relative_to(ROOT).as_posix()
            if p.is_file() and p.suffix in TEXT and '__pycache__' not in rel and \
                    p != Path(__file__).resolve() and p.stat().st_size < 2_000_000:
                yield rel, p


def test_no_work_session_wording():
    found, scanned = [], 0
    for rel, path in project_files():
        scanned += 1
        if rel in FIELD_FILES:
            continue
        try:
            lines = path.read_text().splitlines()
        except UnicodeDecodeError:
            continue
        found += [f'{rel}:{k}: {line.strip()[:100]}' for k, line in enumerate(lines, 1)
                  if WORD.search(line) and not FIELD_ROW.match(line)]
    assert scanned > 100 and 'README.md' in dict(project_files())
    assert not found, 'say the machine and the date instead:\n' + '\n'.join(found)
