"""Every sweep file under examples/ loads with the experiments' own validation, so a renamed
config key or a typo in a pinned setting fails here rather than when someone runs the sweep."""

from pathlib import Path

import pytest

from rvq.config import load_toml
from rvq.experiments.jobs import validate
from rvq.sweep import SweepSpec

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml"))


def test_the_examples_folder_holds_sweep_files():
    assert len(EXAMPLES) >= 4


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_an_example_sweep_loads_and_every_configuration_validates(path):
    spec = SweepSpec.from_toml(path, validate=validate)
    assert spec.configurations
    assert len(spec.jobs()) == len(spec.configurations) * spec.seeds


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_an_example_sweep_keeps_its_dotted_keys_whole(path):
    # A bare dotted TOML key (rvq.grid = ...) would nest into a table and [grid]'s would fail to
    # load; [base]'s would load but a reader of the file could not tell it from a swept one.
    data = load_toml(path)
    for table in ("base", "grid"):
        for key, value in data.get(table, {}).items():
            assert not isinstance(value, dict), f"{path.name}: [{table}] {key} is a table; quote its dotted key"
