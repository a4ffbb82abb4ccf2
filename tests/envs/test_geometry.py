import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rvq.envs.geometry import (
    Rect,
    closest_point_in_rect,
    path_length,
    segment_crosses_interior,
    segment_intersects_rect,
    segment_touches_box,
    shortest_path,
    shortest_path_to_region,
)

BOX = Rect(1.0, 1.0, 2.0, 2.0)
FIELD = Rect(0.0, 0.0, 900.0, 500.0)


@pytest.mark.parametrize(
    ("p", "q", "expected"),
    [
        ((0.0, 1.5), (3.0, 1.5), True),  # crossing straight through
        ((0.0, 0.0), (1.0, 1.0), True),  # ends exactly on a corner
        ((0.0, 2.0), (2.0, 0.0), True),  # passes through a corner
        ((0.0, 1.9), (1.9, 0.0), False),  # just misses that corner
        ((0.0, 1.0), (3.0, 1.0), True),  # parallel, along the bottom edge
        ((0.0, 0.99), (3.0, 0.99), False),  # parallel, just below it
        ((1.5, 0.0), (1.5, 3.0), True),  # vertical, crossing
        ((2.01, 0.0), (2.01, 3.0), False),  # vertical, beside it
        ((1.2, 1.2), (1.5, 1.8), True),  # fully inside
        ((3.0, 3.0), (4.0, 5.0), False),  # fully outside
        ((0.0, 1.5), (0.99, 1.5), False),  # pointing at it but stopping short
        ((1.5, 1.5), (1.5, 1.5), True),  # a point inside
        ((0.5, 1.5), (0.5, 1.5), False),  # a point outside
    ],
)
def test_segment_intersects_rect_cases(p, q, expected):
    assert segment_intersects_rect(p, q, BOX) is expected
    assert segment_intersects_rect(q, p, BOX) is expected
    assert segment_touches_box(*p, *q, BOX.x0, BOX.y0, BOX.x1, BOX.y1) is expected


def _orientation(a, b, c):
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (cross > 0) - (cross < 0)


def _on_segment(a, b, c):
    return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])


def _segments_meet(a, b, c, d):
    o1, o2, o3, o4 = _orientation(a, b, c), _orientation(a, b, d), _orientation(c, d, a), _orientation(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return any(
        o == 0 and _on_segment(s, t, u)
        for o, s, t, u in ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b))
    )


def _reference_touches(p, q, r):
    """Independent exact test on integers: an endpoint inside, or the segment meets an edge."""
    if r.contains(p) or r.contains(q):
        return True
    corners = r.corners()
    return any(_segments_meet(p, q, corners[i], corners[(i + 1) % 4]) for i in range(4))


coord = st.integers(-6, 6)


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord, coord, coord, st.integers(1, 5), st.integers(1, 5))
def test_segment_intersects_rect_matches_exact_reference(px, py, qx, qy, x0, y0, w, h):
    # Small integers hit the touching, collinear and corner cases often, and the reference
    # is exact on them, so any disagreement is a real bug.
    r = Rect(x0, y0, x0 + w, y0 + h)
    p, q = (float(px), float(py)), (float(qx), float(qy))
    assert segment_intersects_rect(p, q, r) == _reference_touches(p, q, r)


def test_crossing_the_interior_excludes_grazing():
    assert not segment_crosses_interior((0.0, 1.0), (3.0, 1.0), BOX)  # along an edge
    assert not segment_crosses_interior((0.0, 2.0), (2.0, 0.0), BOX)  # through a corner
    assert segment_crosses_interior((0.0, 1.5), (3.0, 1.5), BOX)


def test_closest_point_in_rect():
    assert closest_point_in_rect((0.0, 5.0), BOX) == (1.0, 2.0)
    assert closest_point_in_rect((1.5, 0.0), BOX) == (1.5, 1.0)
    assert closest_point_in_rect((1.2, 1.7), BOX) == (1.2, 1.7)


def test_shortest_path_round_one_box_by_hand():
    # Box from x 3..5, y -1..4 between (0, 0) and (8, 0): below costs sqrt(10) + 2 + sqrt(10),
    # above 5 + 2 + 5.
    field = Rect(-10.0, -2.0, 10.0, 10.0)
    length, points = shortest_path((0.0, 0.0), (8.0, 0.0), [Rect(3.0, -1.0, 5.0, 4.0)], field)
    assert length == pytest.approx(2.0 + 2.0 * math.sqrt(10.0))
    assert points == [(0.0, 0.0), (3.0, -1.0), (5.0, -1.0), (8.0, 0.0)]
    assert path_length(points) == pytest.approx(length)


def test_clearance_pushes_the_path_off_the_box():
    field = Rect(-10.0, -5.0, 10.0, 10.0)
    length, points = shortest_path((0.0, 0.0), (8.0, 0.0), [Rect(3.0, -1.0, 5.0, 4.0)], field, clearance=0.5)
    # Grown corners at (2.5, -1.5) and (5.5, -1.5).
    assert length == pytest.approx(3.0 + 2.0 * math.hypot(2.5, 1.5))
    assert points[1:3] == [(2.5, -1.5), (5.5, -1.5)]


def test_free_field_gives_the_straight_line():
    assert shortest_path((10.0, 10.0), (40.0, 50.0), [], FIELD) == (50.0, [(10.0, 10.0), (40.0, 50.0)])


def test_wall_across_the_field_is_unreachable():
    wall = [Rect(400.0, 0.0, 480.0, 500.0)]
    assert shortest_path((60.0, 250.0), (800.0, 250.0), wall, FIELD) == (math.inf, [])
    assert shortest_path_to_region((60.0, 250.0), Rect(800.0, 200.0, 870.0, 300.0), wall, FIELD) == (math.inf, [])


def test_no_path_through_the_seam_of_two_stacked_boxes():
    # The two boxes meet along y = 250 and together close the field: the seam is no gap.
    wall = [Rect(400.0, 0.0, 480.0, 250.0), Rect(400.0, 250.0, 480.0, 500.0)]
    assert shortest_path((60.0, 250.0), (800.0, 250.0), wall, FIELD)[0] == math.inf


def test_no_path_between_a_wall_and_the_field_border_it_stands_on():
    # The wall stands on y = 0; sliding along the border underneath it is not a way round.
    wall = [Rect(400.0, 0.0, 480.0, 400.0)]
    length, points = shortest_path((100.0, 0.0), (800.0, 0.0), wall, FIELD)
    assert length == pytest.approx(math.hypot(300.0, 400.0) + 80.0 + math.hypot(320.0, 400.0))
    assert points[1:3] == [(400.0, 400.0), (480.0, 400.0)]


def test_grazing_a_wall_side_is_still_allowed():
    wall = [Rect(400.0, 0.0, 480.0, 400.0)]
    assert shortest_path((400.0, 100.0), (400.0, 450.0), wall, FIELD)[0] == pytest.approx(350.0)


def test_path_to_a_region_ends_at_its_nearest_reachable_point():
    start, goal = (60.0, 250.0), Rect(800.0, 200.0, 870.0, 300.0)
    assert shortest_path_to_region(start, goal, [], FIELD) == (740.0, [start, (800.0, 250.0)])
    box = [Rect(400.0, 80.0, 480.0, 380.0)]
    length, points = shortest_path_to_region(start, goal, box, FIELD)
    expected = math.hypot(340.0, 130.0) + 80.0 + math.hypot(320.0, 80.0)
    assert length == pytest.approx(expected)
    assert points == [start, (400.0, 380.0), (480.0, 380.0), (800.0, 300.0)]
    assert length == pytest.approx(shortest_path(start, (800.0, 300.0), box, FIELD)[0])


def test_path_to_a_region_from_inside_it_is_empty():
    assert shortest_path_to_region((810.0, 250.0), Rect(800.0, 200.0, 870.0, 300.0), [], FIELD) == (
        0.0,
        [(810.0, 250.0)],
    )


@settings(max_examples=60, deadline=None)
@given(
    st.floats(100, 700), st.floats(50, 450), st.floats(20, 200), st.floats(20, 300),
    st.floats(0, 100), st.floats(0, 500), st.floats(800, 900), st.floats(0, 500),
)
def test_shortest_path_is_free_and_no_shorter_than_the_straight_line(bx, by, bw, bh, sx, sy, gx, gy):
    box = Rect(bx, by, min(bx + bw, 790.0), min(by + bh, 500.0))
    start, goal = (sx, sy), (gx, gy)
    if box.contains(start) or box.contains(goal):
        return
    length, points = shortest_path(start, goal, [box], FIELD)
    assert length >= math.dist(start, goal) - 1e-9
    assert length == pytest.approx(path_length(points))
    assert not any(segment_crosses_interior(a, b, box) for a, b in zip(points, points[1:]))
