import math
import subprocess
import sys

import numpy as np
import pytest

from rvq.envs.geometry import Rect
from rvq.envs.render import Canvas, close_human, show_human

FIELD = Rect(0.0, 0.0, 900.0, 500.0)
WHITE, RED = (255, 255, 255), (255, 0, 0)


def _painted(canvas: Canvas, color=RED) -> np.ndarray:
    return np.all(canvas.to_array() == color, axis=-1)


def test_canvas_size_follows_the_field_aspect_ratio():
    frame = Canvas(FIELD).to_array()
    assert frame.shape == (400, 720, 3) and frame.dtype == np.uint8
    assert np.all(frame == 255)
    assert Canvas(FIELD, width_px=90, background=(1, 2, 3)).to_array()[0, 0].tolist() == [1, 2, 3]


def test_y_axis_points_up():
    canvas = Canvas(FIELD)
    canvas.rect(Rect(0.0, 0.0, 900.0, 100.0), RED)  # the bottom strip of the field
    painted = _painted(canvas)
    assert painted[-1].all() and not painted[0].any()
    assert painted.sum() == 720 * 80  # 100 field units at 0.8 px per unit


def test_filled_rect_covers_exactly_its_pixels():
    canvas = Canvas(FIELD)
    canvas.rect(Rect(400.0, 200.0, 500.0, 300.0), RED)
    rows, cols = np.nonzero(_painted(canvas))
    # x 400..500 -> columns 320..399; y 300..200 -> rows 160..239.
    assert (cols.min(), cols.max(), rows.min(), rows.max()) == (320, 399, 160, 239)
    assert rows.size == 80 * 80


def test_outline_leaves_the_inside_alone():
    canvas = Canvas(FIELD)
    canvas.rect(FIELD, RED, fill=False, width=2)
    painted = _painted(canvas)
    assert painted[[0, 1, -2, -1]].all() and painted[:, [0, 1, -2, -1]].all()
    assert not painted[2:-2, 2:-2].any()


def test_a_tiny_rect_still_shows():
    canvas = Canvas(FIELD, width_px=90)
    canvas.rect(Rect(100.0, 100.0, 100.5, 100.5), RED)
    assert _painted(canvas).sum() == 1


def test_diagonal_line_has_no_gaps():
    canvas = Canvas(FIELD)
    canvas.line((0.0, 0.0), (900.0, 500.0), RED)
    painted = _painted(canvas)
    assert painted.any(axis=0).all() and painted.any(axis=1).all()
    assert painted[-1, 0] and painted[0, -1]  # from the bottom-left to the top-right corner


def test_thicker_lines_paint_proportionally_more():
    counts = []
    for width in (1, 3):
        canvas = Canvas(FIELD)
        canvas.line((100.0, 250.0), (800.0, 250.0), RED, width=width)
        counts.append(_painted(canvas).sum())
    assert counts[0] == pytest.approx(560, abs=2)
    assert counts[1] == pytest.approx(3 * counts[0], rel=0.02)


def test_polyline_joins_its_points():
    canvas = Canvas(FIELD)
    canvas.polyline([(100.0, 100.0), (100.0, 400.0), (800.0, 400.0)], RED)
    painted = _painted(canvas)
    assert painted[80:321, 80].all()  # the vertical leg, rows of y 400..100
    assert painted[80, 80:641].all()  # the horizontal leg
    assert painted.sum() == pytest.approx(241 + 561 - 1, abs=3)


def test_disc_area_matches_its_radius():
    canvas = Canvas(FIELD)
    canvas.disc((450.0, 250.0), 50.0, RED)  # 40 px radius
    painted = _painted(canvas)
    assert painted.sum() == pytest.approx(math.pi * 40.0**2, rel=0.02)
    assert painted[200, 360]
    tiny = Canvas(FIELD)
    tiny.disc((450.0, 250.0), 0.01, RED)
    assert _painted(tiny).sum() == 1


def test_drawing_off_the_canvas_is_clipped():
    canvas = Canvas(FIELD)
    canvas.line((-1000.0, -1000.0), (2000.0, 2000.0), RED, width=4)
    canvas.disc((2000.0, 2000.0), 10.0, RED)
    canvas.rect(Rect(-100.0, -100.0, -50.0, -50.0), RED)
    assert _painted(canvas).any()


def test_to_array_and_copy_are_independent():
    canvas = Canvas(FIELD)
    frame = canvas.to_array()
    frame[:] = 0
    twin = canvas.copy()
    twin.disc((450.0, 250.0), 50.0, RED)
    assert np.all(canvas.to_array() == 255)
    assert _painted(twin).any()


def test_a_bad_colour_is_refused():
    with pytest.raises(ValueError, match="colour"):
        Canvas(FIELD).rect(FIELD, (300, 0, 0))


def test_show_human_reuses_its_figure():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    state: dict = {}
    frame = Canvas(FIELD, width_px=90).to_array()
    show_human(frame, state)
    figure = state["figure"]
    show_human(np.zeros_like(frame), state)
    assert state["figure"] is figure
    assert np.all(np.asarray(state["image"].get_array()) == 0)
    close_human(state)
    assert state == {} and not plt.fignum_exists(figure.number)


def test_rgb_array_rendering_never_imports_matplotlib():
    code = (
        "import sys, gymnasium as gym, numpy as np\n"
        "env = gym.make('rvq:rvq/Navigation-v0', render_mode='rgb_array')\n"
        "env.reset(seed=0); env.step(np.zeros(1, np.float32)); env.render(); env.close()\n"
        "print('matplotlib' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
