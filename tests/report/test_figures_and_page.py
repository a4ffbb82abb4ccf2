"""The report's page stands alone; its animations, interval plots and figures are what they say."""

from __future__ import annotations

import base64
import json
import re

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
    got = final_intervals(_summary([1.0, 0.0, 1.0, 1.0], [1.2, None, 1.4, 1.3]))
    point, low, high = got["greedy success (mean over seeds)"]
    assert point == 0.75 and 0.0 <= low <= point <= high <= 1.0
    assert got["path length / optimum, median"][0] == pytest.approx(1.3)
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
