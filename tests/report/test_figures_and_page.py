"""The report's page stands alone; its animations, interval plots and figures are what they say."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rvq.report import animation
from rvq.report.document import data_uri, to_html, write_report
from rvq.report.intervals import final_intervals, interval_plot
from rvq.report.plots import learning_curves


def _png(path, colour=(200, 30, 30)):
    Image.new("RGB", (7, 5), colour).save(path)
    return path


def test_the_page_embeds_every_image_and_links_none(tmp_path):
    (tmp_path / "figures").mkdir()
    _png(tmp_path / "figures" / "a.png")
    animation.write_gif([np.zeros((4, 6, 3), np.uint8), np.full((4, 6, 3), 255, np.uint8)], tmp_path / "figures" / "b.gif")
    blocks = [("h1", "t"), ("img", "figures/a.png", "a figure"), ("img", "figures/b.gif", "a film")]
    _, page = write_report(tmp_path, blocks, "t")
    text = page.read_text()
    sources = re.findall(r'<img src="([^"]+)"', text)
    assert [s.split(",")[0] for s in sources] == ["data:image/png;base64", "data:image/gif;base64"]
    assert base64.b64decode(sources[0].split(",", 1)[1]) == (tmp_path / "figures" / "a.png").read_bytes()
    assert "figures/" not in text
    # the Markdown keeps its links to the files beside it
    assert "](figures/a.png)" in (tmp_path / "report.md").read_text()
    # without a root the page links, as before
    assert 'src="figures/a.png"' in to_html(blocks[:2], "t")


def test_data_uri_refuses_what_is_not_an_image(tmp_path):
    (tmp_path / "x.txt").write_text("hi")
    with pytest.raises(ValueError, match="not an image"):
        data_uri(tmp_path / "x.txt")


def test_a_gif_holds_the_frames_in_order_thinned_and_scaled(tmp_path):
    frames = []
    for i in range(25):  # a dark robot two pixels wide moving right on a white field
        frame = np.full((8, 50, 3), 255, np.uint8)
        frame[:, 2 * i:2 * i + 2] = (20, 60, 190)
        frames.append(frame)
    path = animation.write_gif(frames, tmp_path / "f.gif", fps=5, scale=2, max_frames=9)
    with Image.open(path) as gif:
        assert gif.size == (25, 4) and gif.n_frames == 9
        where = []
        for i in range(gif.n_frames):
            gif.seek(i)
            grey = np.asarray(gif.convert("L"))[0]
            where.append(int(np.argmin(grey)))
            assert gif.info["duration"] == (200 if i < 8 else 1000)  # the last frame is held
    assert where == [0, 3, 6, 9, 12, 15, 18, 21, 24]


def test_thin_keeps_first_and_last():
    assert animation.thin(list(range(100)), 5) == [0, 25, 50, 74, 99]
    assert animation.thin([1, 2], 5) == [1, 2]


def test_a_missing_ffmpeg_is_one_line_naming_it(monkeypatch, tmp_path):
    from matplotlib import animation as mpl_animation

    monkeypatch.setattr(mpl_animation.writers, "is_available", lambda name: False)
    with pytest.raises(animation.ConfigError, match="ffmpeg") as info:
        animation.write_mp4([np.zeros((4, 4, 3), np.uint8)], tmp_path / "x.mp4")
    assert "\n" not in str(info.value) and "apt-get install ffmpeg" in str(info.value)


def test_filming_trace_grabs_a_frame_per_position():
    class Env:
        n = 0

        def render(self):
            self.n += 1
            return np.full((2, 2, 3), self.n, np.uint8)

    trace = animation.FilmingTrace(Env())
    for p in [(0, 0), (1, 0), (2, 0)]:
        trace.append(p)
    assert list(trace) == [(0, 0), (1, 0), (2, 0)]
    assert [int(f[0, 0, 0]) for f in trace.frames] == [1, 2, 3]


def _summary(success, ratio):
    return {"final_per_seed": {"greedy_aided_success": [1.0] * len(success), "greedy_success": success,
                               "greedy_aided_path_ratio": [1.0] * len(ratio), "greedy_path_ratio": ratio}}


def test_interval_estimates_are_the_plain_greedy_policys(tmp_path):
    got = final_intervals(_summary([1.0, 0.0, 1.0, 1.0, 1.0], [1.2, None, 1.4, 1.3, 1.1]))
    point, low, high = got["greedy success (mean over seeds)"]
    assert point == 0.8 and 0.0 <= low <= point <= high <= 1.0
    # four seeds that got there: the estimate, and no interval under five
    point, low, high = got["path length / optimum, median"]
    assert point == pytest.approx(1.25) and np.isnan(low) and np.isnan(high)
    assert final_intervals(_summary([0.0, 0.0], [None, None]))["path length / optimum, IQM"] is None
    path = interval_plot([_summary([1.0, 0.0], [1.2, None]), _summary([0.0, 0.0], [None, None])], ["a", "b"],
                         tmp_path / "i.png")
    with Image.open(path) as image:
        assert image.size[0] > 600


def test_fig7_marks_beyond_the_run_do_not_stretch_its_axis(tmp_path, monkeypatch):
    from rvq.report import plots

    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "episodes.csv").write_text("seed,episode,steps\n" + "".join(f"0,{e},{100 - e}\n" for e in range(1, 41)))
    summary = {"agent": "rvq", "label": "short", "episode_unit": "trial", "seeds": 1, "checkpoints": [
        {"episode": 40, "greedy_aided_steps": {"median": 30.0, "q25": 30.0, "q75": 30.0},
         "greedy_steps": {"median": 35.0, "q25": 35.0, "q75": 35.0}}]}
    (folder / "summary.json").write_text(json.dumps(summary))
    axes = []
    original = plots._pyplot

    def spy():
        plt = original()
        real = plt.subplots

        def subplots(*a, **k):
            fig, ax = real(*a, **k)
            axes.append(ax)
            return fig, ax

        monkeypatch.setattr(plt, "subplots", subplots)
        return plt

    monkeypatch.setattr(plots, "_pyplot", spy)
    learning_curves([folder], tmp_path / "c.png", window=1, marks=plots.FIG7_MARKS)
    left, right = axes[0]
    assert left.get_xlim()[1] < 45  # 40 trials fill the axis; the mark at 475 is a note
    notes = [t.get_text() for t in left.texts]
    assert any("beyond this run's 40 trials" in n and "~10 after 450" in n for n in notes)
    assert right.get_xlim()[1] < 45
    assert [t.get_text() for t in left.texts if "paper: >500" in t.get_text()]  # trial 50 is beyond too
    assert left.get_xlabel() == "trial" and right.get_ylabel().startswith("greedy steps")
    # the right panel is the policy as learned (35), not the unstick aid's (30)
    assert list(right.lines[0].get_ydata()) == [35.0]
    assert [t.get_text() for t in left.get_legend().get_texts()] == ["short"]


def _inside(fig):
    """Every label, title and tick label inside the figure, every drawn point, bar and tick inside its axes."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    for ax in fig.axes:
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        # matplotlib draws the tick labels within the view only
        ticks = [t.label1 for axis, lo, hi in ((ax.xaxis, x0, x1), (ax.yaxis, y0, y1))
                 for t in axis.get_major_ticks() if lo <= t.get_loc() <= hi]
        texts = [ax.title, ax.xaxis.label, ax.yaxis.label, *ticks, *ax.texts]
        for text in texts:
            if text.get_visible() and text.get_text():
                box = text.get_window_extent(renderer)
                assert frame.x0 - 0.5 <= box.x0 and box.x1 <= frame.x1 + 0.5, text.get_text()
                assert frame.y0 - 0.5 <= box.y0 and box.y1 <= frame.y1 + 0.5, text.get_text()
        points = [line.get_xydata() for line in ax.lines if line.get_transform() == ax.transData]
        points += [np.concatenate(c.get_segments()) for c in ax.collections if hasattr(c, "get_segments")]
        points += [np.array([[p.get_x(), p.get_y()], [p.get_x() + p.get_width(), p.get_y() + p.get_height()]])
                   for p in ax.patches]
        for xy in points:
            xy = xy[np.isfinite(xy).all(axis=1)]
            span_x, span_y = x1 - x0, y1 - y0
            # a tick drawn on the frame is half cut: strictly inside, by a hair of the span
            assert (xy[:, 0] > x0 + 0.005 * span_x).all() and (xy[:, 0] < x1 - 0.005 * span_x).all(), ax.get_title()
            assert (xy[:, 1] >= y0).all() and (xy[:, 1] <= y1).all(), ax.get_title()


@pytest.fixture
def checked_figures(monkeypatch):
    """Every figure saved while the test runs is checked by _inside first; the names of those saved."""
    from matplotlib.figure import Figure

    saved, real = [], Figure.savefig

    def savefig(fig, path, *args, **kwargs):
        _inside(fig)
        saved.append(Path(path).name)
        return real(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def test_interval_plots_never_cut_a_lone_seed_or_a_label(tmp_path, checked_figures):
    # one team passed on a single seed (its tick the smallest ratio), another on five
    lone = _summary([1.0, 0.0], [1.121, None])
    five = _summary([1.0] * 5, [1.15, 1.18, 1.2, 1.21, 1.19])
    interval_plot([five, lone, _summary([0.0, 0.0], [None, None])], ["rvq master first", "srv master first", "q"],
                  tmp_path / "bar_intervals.png")
    assert checked_figures == ["bar_intervals.png"]


def _gym_run(folder, returns):
    """A gym run's folder as ``rvq plot`` and the suite read it: 2 seeds, 3 episodes, checkpoints at 2 and 3."""
    folder.mkdir(parents=True)
    rows = ["seed,episode,steps,return,success"]
    rows += [f"{s},{e},100,{r - 30 * e},"for s, r in enumerate(returns) for e in (1, 2, 3)]
    (folder / "episodes.csv").write_text("\n".join(rows) + "\n")
    spread = {"median": float(np.median(returns)), "q25": min(returns), "q75": max(returns)}
    summary = {"experiment": "gym", "env_id": "pointmass:PointMass-v0", "agent": "rvq", "seeds": len(returns),
               "episodes": 3, "steps": 300, "checkpoints": [{"episode": e, "env_steps": 100.0 * e, "greedy_return": spread}
                                                            for e in (2, 3)],
               "final_per_seed": {"greedy_return": returns}}
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def test_gym_curves_and_the_suites_final_returns_keep_every_label_and_point(tmp_path, checked_figures):
    from rvq.report import suite

    runs = [_gym_run(tmp_path / "a", [-84.4, -97.4]), _gym_run(tmp_path / "b", [-1234.5, -1234.5])]
    learning_curves(runs[:1], tmp_path / "learning_curves.png", window=10)
    suite.figures(tmp_path, {"pointmass:PointMass-v0": runs}, {"pointmass:PointMass-v0": None})
    assert checked_figures == ["learning_curves.png", "returns.png", "final_returns.png"]


def test_a_gif_counts_the_steps_of_its_frames_also_when_thinned(tmp_path):
    frames = [np.full((120, 240, 3), 255, np.uint8) for _ in range(41)]
    path = animation.write_gif(frames, tmp_path / "f.gif", max_frames=5)
    corners, rest = [], []
    with Image.open(path) as gif:
        for i in range(gif.n_frames):
            gif.seek(i)
            pixels = np.asarray(gif.convert("L"))
            corners.append(pixels[:16, :100].copy())
            rest.append(pixels[40:, :])
    # the field is untouched (white, to the shared palette's nearest); each corner holds its own step's text
    assert all((r >= 245).all() for r in rest)
    assert all(c.min() < 100 for c in corners)
    expected = [animation.with_step(frames[i], i, 40)[:16, :100] for i in (0, 10, 20, 30, 40)]
    for got, want in zip(corners, expected):
        assert (np.abs(got.astype(int) - want.mean(axis=2)) < 60).mean() > 0.97
    assert len({c.tobytes() for c in corners}) == 5
