"""Fields for the single-robot navigation task: obstacles, a start point and a goal region.

A layout is a TOML file; rectangles are ``[x0, y0, x1, y1]`` and points ``[x, y]`` in the
paper's field units (y up)::

    name = "default"                 # optional, defaults to the file's stem
    description = "..."              # optional
    field = [0, 0, 900, 500]         # optional, the paper's 900 x 500 field
    start = [60, 250]
    goal = [800, 200, 870, 300]
    obstacles = [[400, 80, 480, 380]]   # optional, none by default

The built-in layouts live next to this module in ``layouts/`` (``default``, ``empty``,
``cluttered``); that folder also holds other environments' layouts, which is why the
built-in names are listed here rather than found by globbing.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field as dataclass_field
from pathlib import Path
from typing import Any

from rvq.config import load_toml
from rvq.envs.geometry import Point, Rect, shortest_path_to_region
from rvq.errors import ConfigError

PAPER_FIELD = Rect(0.0, 0.0, 900.0, 500.0)
BUILTIN_LAYOUTS = ("default", "empty", "cluttered")
_LAYOUT_DIR = Path(__file__).with_name("layouts")
_REQUIRED_KEYS = ("start", "goal")
_OPTIONAL_KEYS = ("name", "description", "field", "obstacles")

MAX_FIELD_STEPS = 1_000_000
"""The most steps (``step_length``, ``master_step``, ``slave_step``) across a field's diagonal."""
MAX_OBSTACLES = 128
"""The most obstacles a layout (navigation or bar) takes: checking a layout and finding its shortest path
grow with the cube of the obstacles, so a few thousand would seem to hang (tests/fuzz/fuzz_bounds.py holds the bound)."""


@dataclass(frozen=True, kw_only=True)
class NavigationLayout:
    """The static part of a navigation task. Frozen and hashable, so results can be cached."""

    name: str
    field: Rect = PAPER_FIELD
    obstacles: tuple[Rect, ...] = dataclass_field(default=())
    """The obstacles, at most MAX_OBSTACLES."""
    start: Point
    goal: Rect
    description: str = ""

    def __post_init__(self) -> None:
        # Accept lists for convenience but store tuples of floats, keeping the layout hashable.
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        check_obstacle_count(f"layout {self.name!r}", len(self.obstacles))
        object.__setattr__(self, "start", (float(self.start[0]), float(self.start[1])))

    def validate(self) -> NavigationLayout:
        """Raise :class:`ConfigError` naming the first problem; return ``self`` when sound."""
        where = f"layout {self.name!r}"
        rects = [("field", self.field), ("goal", self.goal)]
        rects += [(f"obstacle {i}", o) for i, o in enumerate(self.obstacles)]
        for label, r in rects:
            if not all(math.isfinite(v) for v in (r.x0, r.y0, r.x1, r.y1)):
                raise ConfigError(f"{where}: {label} {_fmt_rect(r)} has a non-finite coordinate")
        if not all(math.isfinite(v) for v in self.start):
            raise ConfigError(f"{where}: start {self.start} has a non-finite coordinate")
        check_start(self, self.start, what="start")
        if not _inside(self.goal, self.field):
            raise ConfigError(
                f"{where}: goal region {_fmt_rect(self.goal)} is not inside the field {_fmt_rect(self.field)}"
            )
        for i, o in enumerate(self.obstacles):
            # a wall outside the field would be drawn and searched around, yet no robot can reach it
            if not _inside(o, self.field):
                raise ConfigError(f"{where}: obstacle {i} {_fmt_rect(o)} is not inside the field {_fmt_rect(self.field)}")
            if _interiors_overlap(o, self.goal):
                raise ConfigError(
                    f"{where}: goal region {_fmt_rect(self.goal)} overlaps obstacle {i} {_fmt_rect(o)}"
                )
        for i, a in enumerate(self.obstacles):
            for j in range(i + 1, len(self.obstacles)):
                b = self.obstacles[j]
                # A zero-width seam between two obstacles is a wall to the robot (touching is a
                # bump) but the shortest-path search may slip through where two only meet at a corner.
                if _closed_overlap(a, b) and not _interiors_overlap(a, b):
                    raise ConfigError(
                        f"{where}: obstacles {i} and {j} touch without overlapping; overlap them or leave a gap"
                    )
        if math.isinf(self.shortest_path()[0]):
            raise ConfigError(f"{where}: the goal region cannot be reached from the start")
        return self

    def shortest_path(self, clearance: float = 0.0) -> tuple[float, list[Point]]:
        """Length and corner points of the shortest path from the start to the nearest goal point.

        With ``clearance`` 0 the path may graze obstacles, which a robot cannot (touching is
        a bump), so the length is a lower bound on any route the robot can drive.
        """
        length, points = _cached_shortest_path(self, float(clearance))
        return length, list(points)


@functools.lru_cache(maxsize=64)
def _cached_shortest_path(layout: NavigationLayout, clearance: float) -> tuple[float, list[Point]]:
    return shortest_path_to_region(layout.start, layout.goal, layout.obstacles, layout.field, clearance)


def check_start(layout: NavigationLayout, point: Point, what: str = "start") -> None:
    """Raise :class:`ConfigError` unless ``point`` is a legal place to put the robot."""
    where = f"layout {layout.name!r}"
    if not layout.field.contains(point):
        raise ConfigError(f"{where}: {what} {point} is outside the field {_fmt_rect(layout.field)}")
    for i, o in enumerate(layout.obstacles):
        # Touching counts: a robot on an obstacle's side would bump on every move.
        if o.contains(point):
            raise ConfigError(f"{where}: {what} {point} is inside obstacle {i} {_fmt_rect(o)}")
    if layout.goal.contains(point):
        raise ConfigError(
            f"{where}: {what} {point} is already inside the goal region {_fmt_rect(layout.goal)}"
        )


def load_layout(name_or_path: str | Path | NavigationLayout) -> NavigationLayout:
    """A validated layout from a built-in name, a path to a TOML file, or a layout itself."""
    if isinstance(name_or_path, NavigationLayout):
        return name_or_path.validate()
    if not isinstance(name_or_path, (str, Path)):
        raise ConfigError(
            f"layout must be a built-in name, a TOML path or a NavigationLayout, got {type(name_or_path).__name__}"
        )
    text = str(name_or_path)
    if text in BUILTIN_LAYOUTS:
        return _load_builtin(text)
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return layout_from_mapping(load_toml(path, "layout file"), source=str(path), default_name=path.stem).validate()
    raise ConfigError(
        f"unknown layout {text!r}; built-in layouts: {', '.join(BUILTIN_LAYOUTS)} (or a path to a .toml file)"
    )


@functools.cache
def _load_builtin(name: str) -> NavigationLayout:
    path = _LAYOUT_DIR / f"{name}.toml"
    return layout_from_mapping(load_toml(path), source=str(path), default_name=name).validate()


def layout_from_mapping(data: dict[str, Any], source: str, default_name: str) -> NavigationLayout:
    """Build (without validating) a layout from parsed TOML; ``source`` names the file in errors."""
    extra = sorted(set(data) - set(_REQUIRED_KEYS) - set(_OPTIONAL_KEYS))
    if extra:
        allowed = ", ".join(_REQUIRED_KEYS + _OPTIONAL_KEYS)
        raise ConfigError(f"{source}: unknown key {extra[0]!r}; allowed keys: {allowed}")
    for key in _REQUIRED_KEYS:
        if key not in data:
            raise ConfigError(f"{source}: missing key {key!r}")
    name = data.get("name", default_name)
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise ConfigError(f"{source}: {key} must be a string, got {value!r}")
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ConfigError(f"{source}: obstacles must be a list of [x0, y0, x1, y1], got {obstacles!r}")
    check_obstacle_count(source, len(obstacles))
    return NavigationLayout(
        name=name,
        description=description,
        field=_rect(source, "field", data["field"]) if "field" in data else PAPER_FIELD,
        obstacles=tuple(_rect(source, f"obstacles[{i}]", o) for i, o in enumerate(obstacles)),
        start=_numbers(source, "start", data["start"], 2),
        goal=_rect(source, "goal", data["goal"]),
    )


def check_step_scale(where: str, name: str, step: float, field: Rect) -> None:
    """Refuse a step no run on ``field`` could use: one that leaves the field from anywhere, or one so short
    that crossing the field takes more than MAX_FIELD_STEPS steps (its observations, float32 in [-1, 1],
    would no longer tell one step from the next)."""
    width, height = field.x1 - field.x0, field.y1 - field.y0
    diagonal = math.hypot(width, height)
    if not math.isfinite(diagonal):
        raise ConfigError(f"{where}: the field {_fmt_rect(field)} is too large for float64 arithmetic: "
                          "give a field of finite size (the paper's is 900 x 500)")
    if step > diagonal:
        raise ConfigError(f"{where}: {name} = {step:g} is longer than the field's diagonal ({diagonal:g}): "
                          f"set {name} below it (20 on the paper's 900 x 500 field)")
    if diagonal > step * MAX_FIELD_STEPS:
        raise ConfigError(f"{where}: the field's diagonal ({diagonal:g}) is more than {MAX_FIELD_STEPS} steps of "
                          f"{name} = {step:g} (MAX_FIELD_STEPS): set {name} larger or the field smaller")


def check_obstacle_count(where: str, count: int) -> None:
    """Refuse more than MAX_OBSTACLES obstacles before any geometry is done with them."""
    if count > MAX_OBSTACLES:
        raise ConfigError(f"{where}: {count} obstacles is more than {MAX_OBSTACLES} (MAX_OBSTACLES): "
                          "merge neighbouring obstacles into larger rectangles")


def _numbers(source: str, key: str, value: Any, count: int) -> tuple[float, ...]:
    ok = isinstance(value, list) and len(value) == count and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
    )
    if not ok:
        shape = "[x, y]" if count == 2 else "[x0, y0, x1, y1]"
        raise ConfigError(f"{source}: {key} must be {shape} numbers, got {value!r}")
    return tuple(float(v) for v in value)


def _rect(source: str, key: str, value: Any) -> Rect:
    x0, y0, x1, y1 = _numbers(source, key, value, 4)
    try:
        return Rect(x0, y0, x1, y1)
    except ValueError:
        raise ConfigError(f"{source}: {key} {value!r} is empty; it needs x0 < x1 and y0 < y1") from None


def _inside(inner: Rect, outer: Rect) -> bool:
    return outer.x0 <= inner.x0 and inner.x1 <= outer.x1 and outer.y0 <= inner.y0 and inner.y1 <= outer.y1


def _closed_overlap(a: Rect, b: Rect) -> bool:
    return a.x0 <= b.x1 and b.x0 <= a.x1 and a.y0 <= b.y1 and b.y0 <= a.y1


def _interiors_overlap(a: Rect, b: Rect) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _fmt_rect(r: Rect) -> str:
    return f"[{r.x0:g}, {r.y0:g}, {r.x1:g}, {r.y1:g}]"
