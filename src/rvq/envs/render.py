"""A small numpy raster canvas for drawing the robot fields, and a matplotlib viewer.

The environments draw every frame with :class:`Canvas` (pure numpy, no window, a few
milliseconds per frame), so ``render_mode="rgb_array"`` never touches matplotlib. Only
``render_mode="human"`` goes through :func:`show_human`, which imports matplotlib lazily.

Field coordinates have the y axis pointing up; image row 0 is the top of the picture.
Pixel ``(row, col)`` covers the field square whose centre is at pixel coordinates
``(col + 0.5, row + 0.5)``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np

from rvq.envs.geometry import Point, Rect

Color = Sequence[int]

# Samples along a line are at most this many pixels apart, so no pixel is skipped.
_SAMPLE_SPACING_PX = 0.5


class Canvas:
    """An RGB image of ``field``, ``width_px`` wide, the height following the aspect ratio."""

    def __init__(self, field: Rect, width_px: int = 720, background: Color = (255, 255, 255)) -> None:
        if width_px < 1:
            raise ValueError(f"width_px must be at least 1, got {width_px}")
        self.field = field
        self.scale = width_px / (field.x1 - field.x0)
        self.width = int(width_px)
        self.height = max(1, round((field.y1 - field.y0) * self.scale))
        self._pixels = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._pixels[:] = _rgb(background)

    # --- coordinate conversion ---------------------------------------------------------

    def _to_px(self, p: Point) -> tuple[float, float]:
        """Continuous pixel coordinates ``(col, row)`` of a field point."""
        return (p[0] - self.field.x0) * self.scale, (self.field.y1 - p[1]) * self.scale

    def _pixel_span(self, lo_px: float, hi_px: float, size: int) -> tuple[int, int]:
        """Inclusive index range of pixels whose centres lie in ``[lo_px, hi_px]``, clipped.

        A shape thinner than a pixel still gets the one pixel it overlaps most, so small
        obstacles do not vanish at low resolutions.
        """
        first = math.ceil(lo_px - 0.5)
        last = math.floor(hi_px - 0.5)
        if last < first:
            first = last = math.floor(0.5 * (lo_px + hi_px))
        return max(first, 0), min(last, size - 1)

    # --- drawing -----------------------------------------------------------------------

    def rect(self, r: Rect, color: Color, fill: bool = True, width: int = 1) -> None:
        """An axis-aligned rectangle; an outline is drawn ``width`` pixels thick, inside ``r``."""
        # The bottom-left field corner is the bottom-left pixel corner, i.e. the largest row.
        left, bottom = self._to_px((r.x0, r.y0))
        right, top = self._to_px((r.x1, r.y1))
        c0, c1 = self._pixel_span(left, right, self.width)
        r0, r1 = self._pixel_span(top, bottom, self.height)
        if c0 > c1 or r0 > r1:
            return
        rgb = _rgb(color)
        if fill:
            self._pixels[r0 : r1 + 1, c0 : c1 + 1] = rgb
            return
        w = max(1, int(width))
        self._pixels[r0 : min(r0 + w, r1 + 1), c0 : c1 + 1] = rgb
        self._pixels[max(r1 - w + 1, r0) : r1 + 1, c0 : c1 + 1] = rgb
        self._pixels[r0 : r1 + 1, c0 : min(c0 + w, c1 + 1)] = rgb
        self._pixels[r0 : r1 + 1, max(c1 - w + 1, c0) : c1 + 1] = rgb

    def line(self, p: Point, q: Point, color: Color, width: int = 1) -> None:
        self.polyline([p, q], color, width)

    def polyline(self, points: Sequence[Point], color: Color, width: int = 1) -> None:
        """Connected segments through ``points``, all drawn in one vectorised pass.

        Each segment is sampled every half pixel and a ``width``-pixel round brush is
        stamped at every sample; a trail of hundreds of segments costs one numpy pass.
        """
        if len(points) == 0:
            return
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        px = np.empty_like(pts)
        px[:, 0] = (pts[:, 0] - self.field.x0) * self.scale
        px[:, 1] = (self.field.y1 - pts[:, 1]) * self.scale
        if len(px) == 1:
            samples = px
        else:
            starts, deltas = px[:-1], np.diff(px, axis=0)
            lengths = np.hypot(deltas[:, 0], deltas[:, 1])
            counts = np.ceil(lengths / _SAMPLE_SPACING_PX).astype(np.int64) + 1
            segment = np.repeat(np.arange(len(starts)), counts)
            # Position of each sample within its own segment, 0 .. counts-1.
            offsets = np.arange(segment.size) - np.repeat(np.cumsum(counts) - counts, counts)
            t = offsets / np.maximum(counts - 1, 1)[segment]
            samples = starts[segment] + t[:, None] * deltas[segment]
        self._stamp(samples, _brush(max(1, int(width))), _rgb(color))

    def disc(self, centre: Point, radius: float, color: Color) -> None:
        """A filled disc; ``radius`` is in field units (at least one pixel is painted)."""
        cx, cy = self._to_px(centre)
        r = radius * self.scale
        c0, c1 = max(math.floor(cx - r), 0), min(math.ceil(cx + r), self.width - 1)
        r0, r1 = max(math.floor(cy - r), 0), min(math.ceil(cy + r), self.height - 1)
        if c0 > c1 or r0 > r1:
            return
        cols = np.arange(c0, c1 + 1) + 0.5 - cx
        rows = np.arange(r0, r1 + 1) + 0.5 - cy
        inside = rows[:, None] ** 2 + cols[None, :] ** 2 <= r * r
        if not inside.any():
            inside[np.argmin(np.abs(rows)), np.argmin(np.abs(cols))] = True
        self._pixels[r0 : r1 + 1, c0 : c1 + 1][inside] = _rgb(color)

    def _stamp(self, samples_px: np.ndarray, brush: np.ndarray, rgb: np.ndarray) -> None:
        cols = np.floor(samples_px[:, 0, None] + brush[None, :, 0]).astype(np.int64).ravel()
        rows = np.floor(samples_px[:, 1, None] + brush[None, :, 1]).astype(np.int64).ravel()
        keep = (cols >= 0) & (cols < self.width) & (rows >= 0) & (rows < self.height)
        self._pixels[rows[keep], cols[keep]] = rgb

    def copy(self) -> Canvas:
        """An independent canvas with the same picture: draw a static background once, copy per frame."""
        twin = object.__new__(Canvas)
        twin.__dict__.update(self.__dict__)
        twin._pixels = self._pixels.copy()
        return twin

    def to_array(self) -> np.ndarray:
        """The image as ``uint8`` of shape ``(height, width, 3)``; a copy the caller may keep."""
        return self._pixels.copy()


def _rgb(color: Color) -> np.ndarray:
    rgb = np.asarray(color, dtype=np.int64).reshape(-1)
    if rgb.shape != (3,) or rgb.min() < 0 or rgb.max() > 255:
        raise ValueError(f"a colour is three integers in 0..255, got {color!r}")
    return rgb.astype(np.uint8)


_BRUSHES: dict[int, np.ndarray] = {}


def _brush(width: int) -> np.ndarray:
    """Offsets (pixels, from a sample point) covered by a round brush ``width`` pixels across."""
    if width not in _BRUSHES:
        k = np.arange(width) - 0.5 * (width - 1)
        dx, dy = np.meshgrid(k, k)
        round_ = dx**2 + dy**2 <= (0.5 * width) ** 2
        _BRUSHES[width] = np.stack([dx[round_], dy[round_]], axis=1)
    return _BRUSHES[width]


# --- human viewer ------------------------------------------------------------------------


def show_human(frame: np.ndarray, state: dict) -> None:
    """Show ``frame`` in a matplotlib window, reusing the figure kept in ``state``.

    ``state`` is a dict the caller owns (one per environment); it starts empty and this
    function stores the figure and image in it. A window the user closed is reopened.
    """
    import matplotlib.pyplot as plt

    figure = state.get("figure")
    image = state.get("image")
    if figure is None or not plt.fignum_exists(figure.number):
        height, width = frame.shape[:2]
        figure = plt.figure(figsize=(width / 100, height / 100), dpi=100)
        axes = figure.add_axes((0.0, 0.0, 1.0, 1.0))
        axes.set_axis_off()
        image = axes.imshow(frame, interpolation="nearest")
        state["figure"], state["image"] = figure, image
        with warnings.catch_warnings():
            # Under a non-interactive backend (Agg: tests, servers) there is no window to
            # show; drawing still works, so the "cannot be shown" warning is noise.
            warnings.filterwarnings("ignore", message=".*non-interactive.*")
            figure.show()
    elif image.get_array().shape != frame.shape:
        image.remove()
        image = state["image"] = figure.axes[0].imshow(frame, interpolation="nearest")
    image.set_data(frame)
    figure.canvas.draw_idle()
    # Let the GUI process its events briefly so the window repaints without blocking.
    figure.canvas.start_event_loop(0.001)


def close_human(state: dict) -> None:
    """Close the window :func:`show_human` opened for ``state``, if any."""
    figure = state.pop("figure", None)
    state.pop("image", None)
    if figure is not None:
        import matplotlib.pyplot as plt

        plt.close(figure)
