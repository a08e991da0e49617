"""The README's sim_node parameter table is the one generated from the config classes."""
from pathlib import Path

from shepherd_sim import param_docs, ros_params

README = Path(__file__).resolve().parents[1] / 'README.md'


def test_readme_parameter_table_matches_the_code():
    text = README.read_text()
    start, end = param_docs.section(text)
    assert text[start:end].strip() == param_docs.markdown_table(), \
        'README.md is out of date: run scripts/readme-params'


def test_the_readme_lists_every_parameter_with_its_default_as_yaml():
    import yaml
    start, end = param_docs.section(README.read_text())
    rows = [line.split('|') for line in README.read_text()[start:end].strip().splitlines()[2:]]
    defaults = ros_params.values_of()
    assert [r[1].strip(' `') for r in rows] == list(defaults)
    for r in rows:     # what a params file with this default would hold
        assert yaml.safe_load(r[2].strip(' `')) == defaults[r[1].strip(' `')], r
