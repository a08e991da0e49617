"""One block of the report: a figure or a study, its pictures, data, command and claims."""
from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import platform

from . import claims

PAPER_FIGURES = ('2', '3', '4', '5', '6', '7', '8', 'dynamic_goal')
PAPER_HEADING = "The paper's claims"
OURS_HEADING = "This project's claims"
QUICK_NOTE = ('Low-trial preview (--quick): few trials per point and coarse grids, not the '
              "paper's scale; a check that these trial counts cannot decide reads "
              f'"{claims.UNSHOWN}"')
FULL_NOTE = "Built by simulation at the paper's scale"


@dataclass(frozen=True)
class Block:
    """A figure or study of the report, with everything its section shows."""

    name: str                                  # '7', 'baselines', 'scaling_mechanism'
    title: str
    pictures: tuple[str, ...] = ()             # paths relative to the report folder
    data: tuple[str, ...] = ()
    command: str | None = None                 # the command that made the numbers
    made: str = ''                             # machine and date of the numbers
    note: str = ''                             # why it is missing or partial
    error: str | None = None
    claims: tuple[claims.Claim, ...] = field(default_factory=tuple)
    seconds: float | None = None

    @property
    def paper(self) -> bool:
        """Tell whether this is a figure of the paper, shown under "The paper's claims"."""
        return self.name in PAPER_FIGURES

    def rows(self, paper: bool) -> list[claims.Claim]:
        return [c for c in self.claims if c.paper == paper]


def machine() -> str:
    """Name this machine: cores, CPU model and vector instruction set."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            key, _, value = line.partition(':')
            if key.strip() == 'model name':
                model = value.strip()
            elif key.strip() == 'flags':
                flags = set(value.split())
    except OSError:
        pass
    isa = next((name for flag, name in (('avx512f', 'AVX-512'), ('avx2', 'AVX2'),
                                        ('sse4_2', 'SSE4.2')) if flag in flags), None)
    return f'{os.cpu_count()}-core {model}' + (f' ({isa})' if isa else '')


def tally(blocks, paper: bool) -> dict[str, int]:
    counts = dict.fromkeys(claims.VERDICTS, 0)
    for b in blocks:
        for c in b.rows(paper):
            counts[c.verdict] = counts.get(c.verdict, 0) + 1
    return counts


def summary_text(blocks) -> str:
    """E.g. "The paper's claims: 14 pass, 3 deviate, ...; This project's claims: ..."."""
    parts = []
    for heading, paper in ((PAPER_HEADING, True), (OURS_HEADING, False)):
        counts = tally(blocks, paper)
        shown = [f'{n} {v}' for v, n in counts.items()
                 if n or v in (claims.HOLDS, claims.FAILS)]
        parts.append(f'{heading}: ' + ', '.join(shown))
    return '; '.join(parts)
