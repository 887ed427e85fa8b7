"""Rasterization is exact under the documented pixel-centre, even-odd, half-open rule."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.annotations import Shape, ShapeKind, polygon_mask, shape_mask
from ivos_bench.errors import IvosError

H, W = 16, 24


def reference_exact(points: list[tuple[Fraction, Fraction]], h: int, w: int) -> np.ndarray:
    """Per-pixel even-odd test in exact rational arithmetic: edge (x0,y0)-(x1,y1) crosses
    the centre's row iff (y0 <= py) != (y1 <= py); the centre is inside iff an odd number
    of crossings lie strictly to its right."""
    out = np.zeros((h, w), dtype=bool)
    n = len(points)
    for r in range(h):
        py = Fraction(2 * r + 1, 2)
        # the crossings of this row's centre line (they do not depend on the column)
        xs = [x0 + (py - y0) * (x1 - x0) / (y1 - y0)
              for (x0, y0), (x1, y1) in ((points[i], points[(i + 1) % n]) for i in range(n))
              if (y0 <= py) != (y1 <= py)]
        for c in range(w):
            px = Fraction(2 * c + 1, 2)
            out[r, c] = sum(px < x for x in xs) % 2 == 1
    return out


def reference_float(points: list[tuple[float, float]], h: int, w: int) -> np.ndarray:
    """The same rule in float64 with the documented crossing formula."""
    out = np.zeros((h, w), dtype=bool)
    n = len(points)
    for r in range(h):
        py = r + 0.5
        for c in range(w):
            px = c + 0.5
            inside = False
            for i in range(n):
                (x0, y0), (x1, y1) = points[i], points[(i + 1) % n]
                if (y0 <= py) != (y1 <= py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0):
                    inside = not inside
            out[r, c] = inside
    return out


# quarter-pixel grid coordinates, reaching off the image; half-integers are pixel centres
quarter = st.integers(-24, 4 * (W + 6)).map(lambda k: Fraction(k, 4))
centre = st.integers(-3, W + 3).map(lambda k: Fraction(2 * k + 1, 2))
coord = st.one_of(quarter, centre)
exact_polygons = st.lists(st.tuples(coord, coord), min_size=3, max_size=10)


@settings(max_examples=120, deadline=None)
@given(exact_polygons)
def test_polygon_matches_exact_reference(points):
    arr = np.array([[float(x), float(y)] for x, y in points])
    np.testing.assert_array_equal(polygon_mask(arr, H, W), reference_exact(points, H, W))


floats = st.floats(-10, W + 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=120, deadline=None)
@given(st.lists(st.tuples(floats, floats), min_size=3, max_size=12))
def test_polygon_matches_float_reference_on_arbitrary_coordinates(points):
    np.testing.assert_array_equal(polygon_mask(np.array(points), H, W),
                                  reference_float(points, H, W))


def test_tie_rule_left_and_top_in_right_and_bottom_out():
    # a square whose sides pass exactly through pixel centres 0.5 and 2.5
    sq = np.array([[0.5, 0.5], [2.5, 0.5], [2.5, 2.5], [0.5, 2.5]])
    m = polygon_mask(sq, 4, 4)
    assert m[:2, :2].all() and m.sum() == 4
    # the same square walked the other way round gives the same pixels
    np.testing.assert_array_equal(polygon_mask(sq[::-1], 4, 4), m)


def test_self_intersecting_bowtie_uses_even_odd():
    # a pentagram: its centre pentagon is covered twice, so even-odd leaves it empty
    ang = np.pi / 2 + np.arange(5) * 4 * np.pi / 5
    star = np.stack([20 + 18 * np.cos(ang), 20 - 18 * np.sin(ang)], axis=1)
    m = polygon_mask(star, 40, 40)
    assert not m[20, 20] and m.sum() > 100


def test_fewer_than_three_vertices_is_empty_and_nan_is_an_error():
    assert not polygon_mask(np.array([[1.0, 1.0], [5.0, 5.0]]), 8, 8).any()
    with pytest.raises(IvosError):
        polygon_mask(np.array([[0.0, 0.0], [np.nan, 3.0], [4.0, 4.0]]), 8, 8)


@settings(max_examples=80, deadline=None)
@given(st.floats(0, 10, allow_nan=False), st.floats(0, 5, allow_nan=False),
       st.integers(1, 12), st.integers(1, 8))
def test_rect_of_width_w_covers_exactly_w_columns(x, y, w, h):
    m = shape_mask(Shape(ShapeKind.RECT, params={"x": x, "y": y, "width": w, "height": h}),
                   H, W)
    assert m.any(axis=0).sum() == w and m.any(axis=1).sum() == h and m.sum() == w * h


@settings(max_examples=80, deadline=None)
@given(quarter, quarter, st.integers(0, 60).map(lambda k: Fraction(k, 4)),
       st.integers(0, 40).map(lambda k: Fraction(k, 4)))
def test_rect_equals_polygon_of_its_corners(x, y, w, h):
    rect = shape_mask(Shape(ShapeKind.RECT, params={"x": float(x), "y": float(y),
                                                    "width": float(w), "height": float(h)}), H, W)
    corners = np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]], dtype=np.float64)
    np.testing.assert_array_equal(rect, polygon_mask(corners, H, W))


@settings(max_examples=80, deadline=None)
@given(st.floats(-3, W + 3), st.floats(-3, H + 3), st.floats(0.3, 12), st.floats(0.3, 12),
       st.floats(-math.pi, math.pi))
def test_rotated_ellipse_agrees_with_focal_definition(cx, cy, a, b, theta):
    # independent reference: p is inside iff |p - f1| + |p - f2| < 2 * major semi-axis
    m = shape_mask(Shape(ShapeKind.ELLIPSE, params={"cx": cx, "cy": cy, "rx": a, "ry": b,
                                                    "theta": theta}), H, W)
    major, minor = max(a, b), min(a, b)
    fc = math.sqrt(major**2 - minor**2)
    ux, uy = (math.cos(theta), math.sin(theta)) if a >= b else (-math.sin(theta), math.cos(theta))
    f1, f2 = (cx + fc * ux, cy + fc * uy), (cx - fc * ux, cy - fc * uy)
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    s = np.hypot(xx - f1[0], yy - f1[1]) + np.hypot(xx - f2[0], yy - f2[1])
    assert m[s < 2 * major - 1e-7].all()
    assert not m[s > 2 * major + 1e-7].any()


def test_circle_boundary_is_outside_and_extreme_shapes_match_their_parametric_form():
    circle = shape_mask(Shape(ShapeKind.CIRCLE, params={"cx": 5.5, "cy": 5.5, "r": 2.0}), 12, 12)
    assert circle[5, 5] and not circle[5, 7] and not circle[3, 5]  # (7.5,5.5) is on the circle
    assert circle.sum() == 9  # centres with (dx, dy) in {-1, 0, 1}^2 (distance <= sqrt 2 < 2)
    three = np.array([[8.0, 5.0], [5.0, 8.0], [2.0, 5.0]])
    np.testing.assert_array_equal(
        shape_mask(Shape(ShapeKind.EXTREME_CIRCLE, three), 12, 12),
        shape_mask(Shape(ShapeKind.CIRCLE, params={"cx": 5.0, "cy": 5.0, "r": 3.0}), 12, 12))
    four = np.array([[3.0, 6.0], [7.5, 2.0], [10.0, 4.0], [6.0, 9.25]])
    np.testing.assert_array_equal(
        shape_mask(Shape(ShapeKind.EXTREME_RECT, four), 12, 12),
        shape_mask(Shape(ShapeKind.RECT, params={"x": 3.0, "y": 2.0, "width": 7.0,
                                                 "height": 7.25}), 12, 12))


@pytest.mark.parametrize("kind", [ShapeKind.POINT, ShapeKind.LINE, ShapeKind.POLYLINE])
def test_shapes_without_area_are_refused(kind):
    with pytest.raises(IvosError, match="no area"):
        shape_mask(Shape(kind, np.array([[1.0, 1.0], [4.0, 4.0], [1.0, 4.0]]),
                         {"cx": 1.0, "cy": 1.0}), 8, 8)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_many_vertex_polygons_match_the_rule(seed):
    # hundreds of vertices, spiky and self-intersecting, reaching off a 60x80 image
    rng = np.random.default_rng(seed)
    pts = np.round(rng.uniform(-10, 90, (300, 2)) * 4) / 4
    h, w = 60, 80
    expect = np.zeros((h, w), dtype=bool)
    n = len(pts)
    for r in range(h):
        py = r + 0.5
        xs = [x0 + (py - y0) * (x1 - x0) / (y1 - y0)
              for (x0, y0), (x1, y1) in ((pts[i], pts[(i + 1) % n]) for i in range(n))
              if (y0 <= py) != (y1 <= py)]
        for c in range(w):
            expect[r, c] = sum((c + 0.5) < x for x in xs) % 2 == 1
    np.testing.assert_array_equal(polygon_mask(pts, h, w), expect)
