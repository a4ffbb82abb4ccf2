"""Plane geometry shared by the robot environments: rectangles, segments, shortest paths.

All coordinates are in the paper's field units (the field is 900 x 500). Functions take
plain floats and tuples so they are cheap inside a step; nothing here draws randomness.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rvq.rule import rule

Point = tuple[float, float]


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``[x0, x1] x [y0, y1]`` (obstacle, goal region or field)."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        if not (self.x0 < self.x1 and self.y0 < self.y1):
            raise ValueError(f"rectangle needs x0 < x1 and y0 < y1, got {self}")

    @property
    def centre(self) -> Point:
        return (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))

    def contains(self, p: Point, margin: float = 0.0) -> bool:
        """True when ``p`` lies inside the rectangle grown by ``margin`` on every side."""
        return (self.x0 - margin <= p[0] <= self.x1 + margin) and (self.y0 - margin <= p[1] <= self.y1 + margin)

    def grown(self, margin: float) -> Rect:
        return Rect(self.x0 - margin, self.y0 - margin, self.x1 + margin, self.y1 + margin)

    def corners(self) -> list[Point]:
        return [(self.x0, self.y0), (self.x1, self.y0), (self.x1, self.y1), (self.x0, self.y1)]


def segment_intersects_rect(p: Point, q: Point, r: Rect) -> bool:
    """True when the closed segment ``pq`` touches the closed rectangle ``r``."""
    return segment_touches_box(p[0], p[1], q[0], q[1], r.x0, r.y0, r.x1, r.y1)


@rule(reach="called")
def segment_touches_box(
    px: float, py: float, qx: float, qy: float, x0: float, y0: float, x1: float, y1: float
) -> bool:
    """:func:`segment_intersects_rect` over plain floats, for the environments' step.

    Liang-Barsky clipping: the segment is parametrised as ``p + t (q - p)``, ``t`` in [0, 1],
    and each slab of the rectangle narrows the interval of ``t``; it meets the rectangle
    when the interval stays non-empty. Kept free of objects and numpy so a compiled
    engine can mirror it line for line.
    """
    # Most obstacles are nowhere near a short move: reject on bounding boxes first.
    if max(px, qx) < x0 or min(px, qx) > x1 or max(py, qy) < y0 or min(py, qy) > y1:
        return False
    t0, t1 = 0.0, 1.0
    dx, dy = qx - px, qy - py
    if dx == 0.0:
        if px < x0 or px > x1:
            return False
    else:
        ta, tb = (x0 - px) / dx, (x1 - px) / dx
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    if dy == 0.0:
        return y0 <= py <= y1
    ta, tb = (y0 - py) / dy, (y1 - py) / dy
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta) <= min(t1, tb)


@rule(reach="called")
def segment_touches_any(px: float, py: float, qx: float, qy: float, obstacles) -> bool:
    """Whether the segment touches any of the ``obstacles`` rows ``(x0, y0, x1, y1)``.

    ``obstacles`` is a float64 ``(n, 4)`` array (compiled code) or, faster in plain
    Python, a sequence of tuples of floats.
    """
    for x0, y0, x1, y1 in obstacles:
        if segment_touches_box(px, py, qx, qy, x0, y0, x1, y1):
            return True
    return False


def plain_rects(world):
    """``world``, a NamedTuple with ``field``, ``goal`` (``(x0, y0, x1, y1)``) and ``obstacles`` (rows of those),
    with all three as tuples of Python floats: what plain Python iterates fastest."""
    def floats(values):
        return tuple(float(v) for v in values)

    return world._replace(field=floats(world.field), goal=floats(world.goal),
                          obstacles=tuple(floats(row) for row in world.obstacles))


def segment_crosses_interior(p: Point, q: Point, r: Rect, eps: float = 1e-9) -> bool:
    """True when the segment passes through the open interior of ``r`` (grazing a side is allowed).

    Used for visibility: a shortest path may run along an obstacle's edge or through its
    corner, but not through it.
    """
    return segment_intersects_rect(p, q, Rect(r.x0 + eps, r.y0 + eps, r.x1 - eps, r.y1 - eps))


def segment_in_field(p: Point, q: Point, field: Rect) -> bool:
    """True when both ends lie inside the (convex) field, hence the whole segment does."""
    return field.contains(p) and field.contains(q)


def path_length(points: Sequence[Point]) -> float:
    return sum(math.dist(a, b) for a, b in zip(points[:-1], points[1:]))


def closest_point_in_rect(p: Point, r: Rect) -> Point:
    """The point of the closed rectangle ``r`` nearest to ``p`` (``p`` itself when inside)."""
    return (min(max(p[0], r.x0), r.x1), min(max(p[1], r.y0), r.y1))


def _visibility_graph(
    start: Point, obstacles: Sequence[Rect], field: Rect, clearance: float
) -> tuple[list[Point], Callable[[Point, Point], bool]]:
    """Nodes (``start`` first, then the usable grown corners) and a visibility test.

    Corners outside the field or inside another grown obstacle can never be on a path,
    so they are dropped; since the field is convex, a segment between two nodes inside
    it stays inside it.
    """
    grown = [o.grown(clearance) for o in obstacles]
    nodes: list[Point] = [start]
    for o in grown:
        nodes.extend(c for c in o.corners() if field.contains(c) and not any(
            segment_crosses_interior(c, c, g) for g in grown))

    def visible(a: Point, b: Point) -> bool:
        return not any(segment_crosses_interior(a, b, g) for g in grown) and not runs_through_crack(
            a, b, grown, field)

    return nodes, visible


def runs_through_crack(p: Point, q: Point, obstacles: Sequence[Rect], field: Rect) -> bool:
    """True when the axis-parallel segment ``pq`` runs between two touching walls.

    Grazing an obstacle's side is allowed, so a segment lying exactly on the line where
    two obstacles meet edge to edge, or where an obstacle sits flush against the field's
    border, crosses no interior; yet there is no room between them. Such a segment is
    blocked when, over some stretch of positive length, something closes it on both sides.
    """
    if p[1] == q[1] and p[0] != q[0]:
        line, lo, hi = p[1], min(p[0], q[0]), max(p[0], q[0])
        below = [(o.x0, o.x1) for o in obstacles if o.y1 == line]
        above = [(o.x0, o.x1) for o in obstacles if o.y0 == line]
        border_lo, border_hi = field.y0, field.y1
    elif p[0] == q[0] and p[1] != q[1]:
        line, lo, hi = p[0], min(p[1], q[1]), max(p[1], q[1])
        below = [(o.y0, o.y1) for o in obstacles if o.x1 == line]
        above = [(o.y0, o.y1) for o in obstacles if o.x0 == line]
        border_lo, border_hi = field.x0, field.x1
    else:
        return False
    # Outside the field is a wall as solid as any obstacle.
    if line == border_lo:
        below.append((lo, hi))
    if line == border_hi:
        above.append((lo, hi))
    return any(
        max(lo, a0, b0) < min(hi, a1, b1) for a0, a1 in below for b0, b1 in above
    )


def _dijkstra(
    nodes: Sequence[Point], visible: Callable[[Point, Point], bool], target: int | None = None
) -> tuple[list[float], list[int]]:
    """Distances and predecessors from ``nodes[0]`` over the complete visibility graph.

    Stops early once ``target`` is settled; edges are tested for visibility lazily,
    only when they would improve a distance, because that test dominates the cost.
    """
    n = len(nodes)
    dist = [math.inf] * n
    prev = [-1] * n
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, i = heapq.heappop(heap)
        if d > dist[i]:
            continue
        if i == target:
            break
        for j in range(n):
            if j == i:
                continue
            nd = d + math.dist(nodes[i], nodes[j])
            if nd < dist[j] and visible(nodes[i], nodes[j]):
                dist[j] = nd
                prev[j] = i
                heapq.heappush(heap, (nd, j))
    return dist, prev


def _trace(prev: Sequence[int], end: int) -> list[int]:
    path = [end]
    while path[-1] != 0:
        path.append(prev[path[-1]])
    return path[::-1]


def shortest_path(
    start: Point,
    goal: Point,
    obstacles: Sequence[Rect],
    field: Rect,
    clearance: float = 0.0,
) -> tuple[float, list[Point]]:
    """Geometric shortest path from ``start`` to ``goal`` around rectangular obstacles.

    A visibility graph over the corners of the obstacles grown by ``clearance`` (corners
    outside the field are dropped), searched with Dijkstra. Returns ``(length, points)``;
    ``(inf, [])`` when the goal cannot be reached.

    Obstacles meeting edge to edge, or flush with the field's border, seal the seam
    between them (:func:`runs_through_crack`). Two obstacles meeting only at a corner are
    not sealed: a path may slip diagonally through that point.
    """
    corners, visible = _visibility_graph(start, obstacles, field, clearance)
    nodes = [start, goal, *corners[1:]]
    dist, prev = _dijkstra(nodes, visible, target=1)
    if math.isinf(dist[1]):
        return math.inf, []
    return dist[1], [nodes[i] for i in _trace(prev, 1)]


def shortest_path_to_region(
    start: Point,
    region: Rect,
    obstacles: Sequence[Rect],
    field: Rect,
    clearance: float = 0.0,
) -> tuple[float, list[Point]]:
    """Shortest path from ``start`` to the nearest reachable point of the rectangle ``region``.

    The last leg of a shortest path to a convex region runs from the path's last corner
    straight to the region point nearest that corner (were it any other point, sliding it
    towards the nearest one would shorten the path). So it suffices to try, for every
    node reached, the leg to its own nearest region point, when that leg is free.
    ``(0, [start])`` when ``start`` is already in the region; ``(inf, [])`` when the
    region cannot be reached.
    """
    if region.contains(start):
        return 0.0, [start]
    nodes, visible = _visibility_graph(start, obstacles, field, clearance)
    dist, prev = _dijkstra(nodes, visible)
    best_length, best_node, best_end = math.inf, -1, start
    for i, node in enumerate(nodes):
        if math.isinf(dist[i]):
            continue
        end = closest_point_in_rect(node, region)
        length = dist[i] + math.dist(node, end)
        if length < best_length and field.contains(end) and visible(node, end):
            best_length, best_node, best_end = length, i, end
    if best_node < 0:
        return math.inf, []
    return best_length, [*(nodes[i] for i in _trace(prev, best_node)), best_end]
