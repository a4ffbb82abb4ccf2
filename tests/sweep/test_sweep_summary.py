import math

import pytest

import sweep_toyjobs
from rvq.errors import CheckpointError, ConfigError
from rvq.stats import iqm, median_iqr
from rvq.sweep import load_results, plot_summary, run_sweep, summarise

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def finished_sweep(tmp_path, make_spec):
    curse = tmp_path / "curse"
    curse.touch()
    out = tmp_path / "out"
    # a = 2 is cursed only for this run's jobs, so its rows count failures.
    run_sweep(make_spec(tmp_path, seeds=4, curse_file=str(curse)), sweep_toyjobs.toy_job, out, backend="serial", progress=False)
    return out


def test_one_row_per_configuration_with_iqm_and_median_over_seeds(finished_sweep):
    rows = summarise(finished_sweep, "score")
    assert [(r["a"], r["b"]) for r in rows] == [(1, 10), (1, 20), (2, 10), (2, 20)]
    scores = [r["result"]["score"] for r in load_results(finished_sweep) if r["params"]["a"] == 1 and r["params"]["b"] == 20]
    row = rows[1]
    assert row["iqm"] == pytest.approx(iqm(scores))
    assert (row["median"], row["q25"], row["q75"]) == pytest.approx(median_iqr(scores))
    assert (row["runs"], row["failed"], row["metric"]) == (4, 0, "score")
    cursed = rows[2]
    assert (cursed["runs"], cursed["failed"]) == (0, 4) and math.isnan(cursed["iqm"])


def test_by_pools_the_other_parameters_with_the_seeds(finished_sweep):
    rows = summarise(finished_sweep, "score", by=["b"])
    assert [(r["b"], r["runs"], r["failed"]) for r in rows] == [(10, 4, 4), (20, 4, 4)]
    assert list(rows[0])[:2] == ["b", "metric"]


def test_unknown_metric_or_parameter_is_a_config_error(finished_sweep):
    with pytest.raises(ConfigError, match=r"metric 'reward' is not in the result of job \w+ \(it has: draw, score, seed\)"):
        summarise(finished_sweep, "reward")
    with pytest.raises(ConfigError, match="no configuration has parameter 'c'"):
        summarise(finished_sweep, "score", by=["c"])


def test_reading_a_folder_without_a_sweep_is_a_checkpoint_error(tmp_path):
    with pytest.raises(CheckpointError, match="sweep.json is missing"):
        load_results(tmp_path)


def test_a_corrupt_record_is_a_checkpoint_error_naming_it(finished_sweep):
    victim = sorted((finished_sweep / "jobs").glob("*.json"))[0]
    victim.write_text("{ not json")
    with pytest.raises(CheckpointError, match=victim.name):
        load_results(finished_sweep)


def test_heatmap_over_two_parameters_and_line_over_one(finished_sweep, tmp_path):
    heatmap = plot_summary(summarise(finished_sweep, "score"), "a", "b", "iqm", tmp_path / "plots" / "heat.png")
    line = plot_summary(summarise(finished_sweep, "score", by=["b"]), "b", None, "median", tmp_path / "line.png")
    assert heatmap.read_bytes()[:8] == PNG_MAGIC
    assert line.read_bytes()[:8] == PNG_MAGIC


def test_plot_refuses_rows_that_share_a_cell(finished_sweep, tmp_path):
    rows = summarise(finished_sweep, "score")
    with pytest.raises(ConfigError, match=r"several rows share b"):
        plot_summary(rows, "b", None, "iqm", tmp_path / "x.png")
    with pytest.raises(ConfigError, match="column 'c' is not in every row"):
        plot_summary(rows, "c", None, "iqm", tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()
