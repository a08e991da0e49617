"""The README's animation: embedded at the top, a real GIF of a whole trial, small."""
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
GIF = 'docs/media/table1.gif'


def test_readme_shows_a_small_gif_of_the_table1_trial():
    head = (ROOT / 'README.md').read_text().split('\n## ', 1)[0]    # before the first section
    assert f']({GIF})' in head
    path = ROOT / GIF
    assert path.stat().st_size < 2 * 1024 * 1024
    with Image.open(path) as im:
        assert im.format == 'GIF' and im.n_frames > 100
