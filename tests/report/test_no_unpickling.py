"""Plotting a baseline folder reads its CSV and JSON only: its SB3 model files are pickles, which run code when loaded."""

import contextlib
import io
import pickle
from pathlib import Path

import pytest

from rvq.cli.main import main


class Trap:
    """Unpickling this touches a marker file: what a hostile model file in someone else's folder could do instead."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


@pytest.mark.parametrize("task", ["navigation", "bar"])
def test_plot_never_loads_a_baseline_model(fake_baseline, tmp_path, monkeypatch, task):
    from rvq.baselines import sb3

    folder = fake_baseline(tmp_path / "sac", task=task)
    marker = tmp_path / "the model ran"
    for seed in (0, 1):
        (folder / "agents" / f"seed_{seed:03d}.zip").write_bytes(pickle.dumps(Trap(marker)))

    def loads_the_model(path: Path, seed: int = 0):
        pickle.loads((path / "agents" / f"seed_{seed:03d}.zip").read_bytes())
        raise AssertionError("the model was loaded")

    # as if Stable-Baselines3 were installed: its loader would unpickle the file
    monkeypatch.setattr(sb3, "require_sb3", lambda: (None, None))
    monkeypatch.setattr(sb3, "greedy_trace", loads_the_model)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["plot", str(folder), "--out", str(tmp_path / "figs")])
    assert code == 0, err.getvalue()
    assert not marker.exists()
    figure = "greedy_paths.png" if task == "navigation" else "bar_traces.png"
    assert (tmp_path / "figs" / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "figs" / "learning_curves.png").is_file()


def test_the_trap_does_go_off(tmp_path):
    marker = tmp_path / "the model ran"
    pickle.loads(pickle.dumps(Trap(marker)))
    assert marker.exists()
