"""Animations of a trained run: an environment's ``rgb_array`` frames as a GIF or an MP4.

GIFs are written with Pillow (a dependency of matplotlib), so they need nothing extra; MP4s
go through matplotlib's ffmpeg writer, and where ffmpeg is missing the error says what to
install. The frames come from the experiments' replays (``greedy_film`` in
rvq.experiments.navigation and rvq.experiments.bar), filmed by :class:`FilmingTrace`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rvq.errors import ConfigError

FFMPEG_HINT = "writing MP4 needs ffmpeg, which matplotlib calls: install it (Debian: apt-get install ffmpeg) or use --gif"


class FilmingTrace(list):
    """A trace for ``run_episode`` / ``run_trial`` that grabs ``env.render()`` at every position.

    The runners append one entry after the reset and one after every step, so the frames are
    exactly the states of the episode, drawn by the environment itself.
    """

    def __init__(self, env: Any) -> None:
        super().__init__()
        self.env = env
        self.frames: list[np.ndarray] = []

    def append(self, item: Any) -> None:
        super().append(item)
        self.frames.append(np.asarray(self.env.render()))


def thin(frames: Sequence[np.ndarray], max_frames: int) -> list[np.ndarray]:
    """At most ``max_frames`` frames, evenly spaced, always keeping the first and the last."""
    return [frames[i] for i in kept(len(frames), max_frames)]


def kept(n: int, max_frames: int) -> list[int]:
    """The indices :func:`thin` keeps of ``n`` frames."""
    if max_frames < 2 or n <= max_frames:
        return list(range(n))
    return [int(i) for i in np.unique(np.linspace(0, n - 1, max_frames).round().astype(int))]


def with_step(frame: np.ndarray, step: int, total: int) -> np.ndarray:
    """The frame with "step N / TOTAL" in its top-left corner, dark on a light box, so that it reads on any field
    (not on a frame so small that the counter would cover a quarter of it).

    A FilmingTrace's frame i is the state after i steps (frame 0 the reset), so a frame's index is its step.
    """
    from PIL import Image, ImageDraw

    image = Image.fromarray(np.ascontiguousarray(frame[..., :3]).astype(np.uint8))
    draw = ImageDraw.Draw(image)
    text = f"step {step} / {total}"
    left, top, right, bottom = draw.textbbox((3, 2), text)
    if right > image.width / 2 or bottom > image.height / 4:
        return np.asarray(image)  # a thumbnail: the counter would hide what it counts
    draw.rectangle((left - 2, top - 1, right + 2, bottom + 1), fill=(255, 255, 255))
    draw.text((3, 2), text, fill=(0, 0, 0))
    return np.asarray(image)


REPORT_GIF = {"fps": 8, "scale": 1, "max_frames": 160}
"""The report's animations (write_gif's keywords): at most 20 s of the env's own frames; a few flat colours keep them small."""

MIN_FPS = 0.01
"""The slowest film, a frame every 100 s: a GIF's frame delay is a 16-bit count of centiseconds (655 s at most)."""
MAX_FPS = 1000.0
"""The fastest film a user may ask for (a GIF shows at most 50 frames a second whatever it asks)."""


def check_fps(fps: float) -> None:
    """Refuse a frame rate no film can have, before any frame is drawn."""
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not MIN_FPS <= fps <= MAX_FPS:
        raise ConfigError(f"--fps must lie in [{MIN_FPS:g}, {MAX_FPS:g}] frames per second (MIN_FPS, MAX_FPS), "
                          f"got {fps!r}: set --fps 10, say")


def write_gif(frames: Sequence[np.ndarray], path: Path, *, fps: float = 10, scale: int = 1,
              max_frames: int | None = None, hold_last_s: float = 1.0) -> Path:
    """Frames (H x W x 3 uint8) as a looping GIF; ``scale`` keeps every scale-th pixel, ``max_frames`` thins.

    Each frame carries its step (:func:`with_step`): frame i of ``frames`` is step i, also when thinned.
    """
    from PIL import Image

    check_fps(fps)
    if not frames:
        raise ConfigError("no frames to animate")
    total = len(frames) - 1
    chosen = kept(len(frames), max_frames) if max_frames else range(len(frames))
    images = [Image.fromarray(with_step(frames[i][::scale, ::scale], i, total)) for i in chosen]
    # one palette for the whole film, from a stack of frames spread over it (the last holds the
    # whole trail): the fields are a handful of flat colours, and a shared palette keeps them steady
    sample = thin(images, 8)
    mosaic = Image.new("RGB", (sample[0].width, sample[0].height * len(sample)))
    for i, im in enumerate(sample):
        mosaic.paste(im, (0, i * im.height))
    palette = mosaic.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    images = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    ms = max(20, round(1000 / fps))
    durations = [ms] * len(images)
    durations[-1] = max(ms, round(hold_last_s * 1000))
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=True)
    return path


def write_mp4(frames: Sequence[np.ndarray], path: Path, *, fps: float = 10) -> Path:
    """Frames as an H.264 MP4 through matplotlib's ffmpeg writer; a missing ffmpeg is a one-line error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    check_fps(fps)
    if not frames:
        raise ConfigError("no frames to animate")
    if not animation.writers.is_available("ffmpeg"):
        raise ConfigError(FFMPEG_HINT)
    frames = [with_step(f, i, len(frames) - 1) for i, f in enumerate(frames)]
    height, width = frames[0].shape[:2]
    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    image = ax.imshow(frames[0])
    writer = animation.FFMpegWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with writer.saving(fig, str(path), dpi=100):
            for frame in frames:
                image.set_data(frame)
                writer.grab_frame()
    finally:
        plt.close(fig)
    return path
