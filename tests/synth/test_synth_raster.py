"""Exactness of the synth rasterizer and mask tracer against the project's polygon_mask."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ivos_bench.annotations import Shape, ShapeKind
from ivos_bench.annotations.raster import polygon_mask, shape_mask
from ivos_bench.synth.raster import fill_polygons, mask_polygon, trace_mask

masks = st.integers(1, 18).flatmap(lambda h: st.integers(1, 18).flatmap(
    lambda w: arrays(np.bool_, (h, w))))


@settings(max_examples=300, deadline=None)
@given(masks)
def test_traced_polygon_rasterizes_to_exactly_the_mask(mask: np.ndarray) -> None:
    h, w = mask.shape
    poly = mask_polygon(mask)
    if not mask.any():
        assert poly is None
        return
    assert poly is not None
    # the project's own pixel-centre rule (what loaders use) and the renderer's agree
    np.testing.assert_array_equal(polygon_mask(poly, h, w), mask)
    np.testing.assert_array_equal(fill_polygons([poly], h, w), mask)
    np.testing.assert_array_equal(shape_mask(Shape(ShapeKind.POLYGON, poly), h, w), mask)


@settings(max_examples=200, deadline=None)
@given(masks)
def test_each_traced_component_is_one_8_connected_piece(mask: np.ndarray) -> None:
    import cv2

    h, w = mask.shape
    parts = trace_mask(mask)
    n, _ = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    assert len(parts) == n - 1
    union = np.zeros_like(mask)
    for p in parts:
        m = polygon_mask(p, h, w)
        assert not (union & m).any()  # components do not overlap
        union |= m
    np.testing.assert_array_equal(union, mask)


def test_hole_is_bridged_into_one_polygon_that_leaves_the_hole_out() -> None:
    mask = np.zeros((12, 12), bool)
    mask[2:10, 2:10] = True
    mask[4:7, 5:8] = False
    poly = mask_polygon(mask)
    assert poly is not None
    np.testing.assert_array_equal(polygon_mask(poly, 12, 12), mask)
    # vertices lie on pixel corners except the bridge's off-lattice detour points
    on_lattice = np.all(poly == np.round(poly), axis=1)
    assert on_lattice.sum() >= len(poly) - 2


def _proper_crossing(p: np.ndarray) -> bool:
    a, b = p, np.roll(p, -1, axis=0)

    def orient(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.sign((v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1])
                       - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0]))

    for i in range(len(p)):
        d1, d2 = orient(a[i], b[i], a), orient(a[i], b[i], b)
        d3, d4 = orient(a, b, a[i]), orient(a, b, b[i])
        if np.any((d1 * d2 < 0) & (d3 * d4 < 0)):
            return True
    return False


@settings(max_examples=150, deadline=None)
@given(masks)
def test_bridges_never_cross_an_edge(mask: np.ndarray) -> None:
    """The joined polygon may touch itself (bridges, pinch points) but never crosses
    itself: VIA validators call a crossing polygon an error."""
    poly = mask_polygon(mask)
    if poly is not None:
        assert not _proper_crossing(poly)
