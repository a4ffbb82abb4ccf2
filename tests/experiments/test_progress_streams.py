"""The progress bar counts episodes (or trials) across seeds; checkpoint metrics stream as they happen."""

import csv
import io
import sys

import pytest

from rvq import progress
from rvq.errors import ConfigError
from rvq.experiments import bar, navigation
from rvq.experiments.navigation import NavigationConfig
from rvq.runs import bar as bar_engine
from rvq.runs import monitor as monitor_module
from rvq.runs.monitor import RunMonitor, TensorBoardStream, metric_streams
from rvq.runs.pool import map_seeds

NAV = NavigationConfig(agent="q4", seeds=1, episodes=10, eval_every=3, eval_epsilon_episodes=1)
BAR = bar.BarConfig(agent="q", seeds=1, trials=6, eval_every=2, eval_epsilon_episodes=1,
                    env=bar.BarEnvConfig(max_cycles=40))


class Spy:
    """A stream that notes, at each row, how many trials the monitor had counted."""

    def __init__(self):
        self.monitor, self.rows, self.closed = None, [], False

    def write(self, seed, row):
        self.rows.append((seed, row["episode"], self.monitor.bar.done))

    def close(self):
        self.closed = True


def read_csv(path):
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_one_seed_counts_its_episodes_while_it_runs(capsys):
    navigation.run(NAV, workers=1, engine="reference", progress=True)
    err = capsys.readouterr().err
    # off a terminal the bar prints a line per tenth: every episode of the one seed shows
    assert "navigation q4 [" in err and "1/10 episodes" in err and "5/10 episodes" in err and "10/10 episodes" in err
    assert err.count(" episodes/s, ") == 10


def test_a_checkpoint_streams_when_it_is_evaluated_not_when_the_seed_ends():
    spy = Spy()
    spy.monitor = RunMonitor([0], BAR.trials, label="bar", unit="trials", progress=False, streams=[spy])
    (run,) = map_seeds(bar_engine.train_seed, [0], BAR, None, workers=1, monitor=spy.monitor)
    # the row of trial k arrives after k - 1 trials were counted, before the seed's 6 were
    assert spy.rows == [(0, 2, 1), (0, 4, 3), (0, 6, 5)]
    assert [c["episode"] for c in run.checkpoints] == [2, 4, 6] and spy.closed and spy.monitor.bar.done == 6


@pytest.mark.parametrize("engine,workers", [("reference", 1), ("reference", 2), ("fast", 2)])
def test_the_live_csv_holds_each_checkpoint_once_as_checkpoints_csv_does(tmp_path, engine, workers, capsys):
    if engine == "fast":
        pytest.importorskip("numba", reason="the fast engine needs numba (pip install -e '.[fast]')")
    cfg = NavigationConfig(agent="q4", seeds=2, episodes=6, eval_every=2, eval_epsilon_episodes=1)
    out = tmp_path / "run"
    navigation.run(cfg, out, workers=workers, engine=engine, progress=True, stream_metrics=True)
    live = read_csv(out / "checkpoints_live.csv")
    assert read_csv(tmp_path / "run.live" / "checkpoints_live.csv") == live  # the announced path, after the run
    final = read_csv(out / "checkpoints.csv")
    key = lambda r: (int(r["seed"]), int(r["episode"]))  # noqa: E731
    assert sorted(map(key, live)) == sorted(map(key, final)) == [(s, e) for s in (0, 1) for e in (2, 4, 6)]
    by_key = {key(r): r for r in final}
    for row in live:
        assert float(row["greedy_success"]) == float(by_key[key(row)]["greedy_success"])
    assert "12/12 episodes" in capsys.readouterr().err


def test_bar_runs_count_trials(capsys):
    bar.run(BAR, workers=1, engine="reference", progress=True)
    assert "3/6 trials" in capsys.readouterr().err


def test_tensorboard_scalars_per_seed_at_each_checkpoint(tmp_path):
    pytest.importorskip("tensorboard", reason="the tensorboard extra is not installed (pip install -e '.[tensorboard]')")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    navigation.run(NAV, tmp_path / "run", workers=1, engine="reference", progress=False, stream_metrics=True)
    events = EventAccumulator(str(tmp_path / "run.live" / "tensorboard" / "seed_000"))
    events.Reload()
    success = events.Scalars("greedy_success")
    final = read_csv(tmp_path / "run" / "checkpoints.csv")
    assert [s.step for s in success] == [int(r["episode"]) for r in final] == [3, 6, 9, 10]
    assert [s.value for s in success] == [float(r["greedy_success"]) for r in final]


def test_without_tensorboard_the_csv_streams_and_a_note_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setattr(monitor_module, "tensorboard_available", lambda: False)
    notes = []
    streams = metric_streams(tmp_path, note=notes.append)
    assert [type(s).__name__ for s in streams] == ["CsvStream"]
    assert notes and "pip install -e '.[tensorboard]'" in notes[0]
    for s in streams:
        s.close()


def test_insisting_on_tensorboard_without_it_is_a_one_line_error(tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "tensorboard" or m.startswith("tensorboard.")] + ["tensorboard"]:
        monkeypatch.setitem(sys.modules, name, None)  # every import of it fails, as if not installed
    with pytest.raises(ConfigError, match=r"TensorBoard scalars need the tensorboard extra: pip install -e"):
        TensorBoardStream(tmp_path)


def chatty_seed(units, seed):
    """A seed that tells far more than a pipe holds, then returns at once."""
    for _ in range(units):
        monitor_module.episode_done(seed)
    return seed


def test_workers_that_told_more_than_a_pipe_holds_still_shut_down():
    # a worker exits only after its queue reached the pipe: the pool must read while it stops
    # them (with a shutdown that does not read, this call never returns)
    units = 40_000
    monitor = RunMonitor([0, 1], units, label="chatty", progress=False, streams=[Spy()])
    assert map_seeds(chatty_seed, [0, 1], units, workers=2, monitor=monitor) == [0, 1]
    assert monitor.bar.done == 2 * units


class Watcher:
    """A stream beside the CSV that, at each row, reads the announced live file and looks for the staged folder."""

    def __init__(self, live, out):
        self.live, self.out, self.seen = live, out, []

    def write(self, seed, row):
        self.seen.append((self.live.is_dir() and not self.live.is_symlink(), self.out.exists()))

    def close(self):
        pass


def test_streams_go_to_a_sibling_that_holds_while_training_and_links_to_the_run_after(tmp_path, monkeypatch, capsys):
    out, live = tmp_path / "run", tmp_path / "run.live"
    watcher, made = Watcher(live, out), []
    real = monitor_module.metric_streams

    def spied(folder, **kwargs):
        made.append(folder)
        return [*real(folder, **kwargs), watcher]

    monkeypatch.setattr(monitor_module, "metric_streams", spied)
    navigation.run(NAV, out, workers=1, engine="reference", progress=False, stream_metrics=True)
    assert made == [live]
    # at every evaluation: a real folder beside a run that is not in place yet
    assert watcher.seen == [(True, False)] * 4
    err = capsys.readouterr().err
    assert f"streaming each evaluation to {live / 'checkpoints_live.csv'}" in err
    assert "once the run is complete, run.live links to its folder" in err
    assert live.is_symlink() and live.resolve() == out.resolve()
    assert [int(r["episode"]) for r in read_csv(live / "checkpoints_live.csv")] == [3, 6, 9, 10]
    assert not any(p.name.startswith(".run.") for p in tmp_path.iterdir())


def test_a_rerun_replaces_the_link_and_a_run_without_streams_drops_it(tmp_path):
    out = tmp_path / "run"
    navigation.run(NAV, out, workers=1, engine="reference", progress=False, stream_metrics=True)
    navigation.run(NAV, out, workers=1, engine="reference", progress=False, stream_metrics=True, overwrite=True)
    assert (tmp_path / "run.live").is_symlink() and len(read_csv(tmp_path / "run.live" / "checkpoints_live.csv")) == 4
    navigation.run(NAV, out, workers=1, engine="reference", progress=False, overwrite=True)
    assert not (tmp_path / "run.live").exists() and not (tmp_path / "run.live").is_symlink()


def test_a_live_folder_of_someone_elses_files_is_refused(tmp_path):
    (tmp_path / "run.live").mkdir()
    (tmp_path / "run.live" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="run.live holds files that no rvq run streams"):
        navigation.run(NAV, tmp_path / "run", workers=1, engine="reference", progress=False, stream_metrics=True)
    assert (tmp_path / "run.live" / "notes.txt").read_text() == "mine"


class Clock:
    def __init__(self, now=100.0):
        self.now = now

    def __call__(self):
        return self.now


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_bar_shows_the_rate_over_the_run_so_far_and_its_clock_moves_between_lumps(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    screen = Terminal()
    bar = progress.ProgressBar(40, label="navigation rvq", unit="episodes", stream=screen)
    clock.now += 3.0
    bar.tick()  # nothing counted yet (a compiled seed still running): the clock alone
    assert screen.getvalue().split("\r")[-1].strip().endswith("0/40 episodes  0:03 elapsed")
    clock.now += 1.0
    bar.advance(10)  # one seed's 10 episodes at once, after 4 s
    assert "10/40 episodes  2.5 episodes/s, 0:04 elapsed, 0:12 left" in screen.getvalue().split("\r")[-1]
    clock.now += 196.0
    bar.advance(30)
    assert "40/40 episodes  0.2 episodes/s, 3:20 elapsed, 0:00 left" in screen.getvalue().split("\r")[-1]
    logs = io.StringIO()  # off a terminal: a line per tenth, with the rate
    quiet = progress.ProgressBar(1000, label="bar q", unit="trials", stream=logs)
    clock.now += 2.0
    quiet.advance(500)
    assert logs.getvalue() == "bar q [############............] 500/1000 trials  250 trials/s, 0:02 elapsed, 0:02 left\n"
