"""polygon_facts (all polygons of a file at once) gives exactly the per-polygon answers:
distinct vertices, collinearity, repeats, the first meeting edge pair, the extent."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ivos_bench.annotations.polygon_facts import facts_of, polygon_facts

# small integer grids make touching, crossing, collinear and repeated vertices common;
# the scales and offsets put the same shapes off the integer grid
vertex = st.tuples(st.integers(0, 6), st.integers(0, 6))
polygon = st.lists(vertex, min_size=0, max_size=14)


def _array(pts: list[tuple[int, int]], scale: float, shift: float) -> np.ndarray:
    return np.array(pts, dtype=np.float64).reshape(-1, 2) * scale + shift


@settings(max_examples=300, deadline=None)
@given(st.lists(polygon, min_size=1, max_size=8), st.sampled_from([1.0, 0.1, 3.7, 1e-3]),
       st.sampled_from([0.0, -2.25, 1e-3, 1e6]))
def test_batched_facts_equal_the_per_polygon_facts(polys: list[list[tuple[int, int]]],
                                                   scale: float, shift: float) -> None:
    arrays = [_array(p, scale, shift) for p in polys]
    assert polygon_facts(arrays) == [facts_of(a) for a in arrays]


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=4,
                max_size=40), st.integers(1, 5))
def test_long_and_short_edges_together(pts: list[tuple[float, float]], copies: int) -> None:
    """Long edges among short ones take the per-polygon sweep; the answers stay the same."""
    a = np.array(pts, dtype=np.float64)
    many = [a, a[:4] * 1e-6, *([a[::-1]] * copies)]
    assert polygon_facts(many) == [facts_of(p) for p in many]


def test_non_finite_and_other_dtypes_are_answered_one_by_one() -> None:
    square = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], np.float64)
    bow = np.array([[0, 0], [4, 4], [4, 0], [0, 4]], np.float64)
    odd = [square, np.array([[0, 0], [np.nan, 1], [2, 2], [0, 3]]), square.astype(np.float32),
           bow, np.zeros((0, 2))]
    got = polygon_facts(odd)
    assert repr(got) == repr([facts_of(p) for p in odd])  # repr: nan == nan
    assert got[0].meet is None and got[3].meet is not None and got[3].meet[0] == "cross"
    assert got[4].distinct == 0


# outlines traced from masks: axis-aligned steps (0 repeats a vertex, a step back makes a
# spike or a retraced edge); the closing edge may be diagonal
step = st.tuples(st.booleans(), st.integers(-3, 3))
extreme = st.sampled_from([-1e308, -1e300, -1.0, -5e-324, 0.0, 5e-324, 1.0, 2.0, 1e300, 1e308])


def _walk(steps: list[tuple[bool, int]]) -> np.ndarray:
    d = np.array([(s, 0) if along_x else (0, s) for along_x, s in steps], np.float64)
    return np.cumsum(d.reshape(-1, 2), axis=0)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.lists(step, min_size=3, max_size=60), min_size=1, max_size=6),
       st.sampled_from([1.0, 0.1, -3.7, 1e-3]), st.sampled_from([0.0, 1e3, -2.25]),
       st.booleans())
def test_traced_staircases(walks: list[list[tuple[bool, int]]], scale: float, shift: float,
                           swap: bool) -> None:
    """Monotone chains are long here; touching, crossing and retraced steps are common."""
    arrays = [_walk(w) * scale + shift for w in walks]
    if swap:
        arrays = [np.ascontiguousarray(a[::-1, ::-1]) for a in arrays]
    assert polygon_facts(arrays) == [facts_of(a) for a in arrays]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.lists(vertex, min_size=15, max_size=80), min_size=1, max_size=4),
       st.lists(st.lists(step, min_size=3, max_size=40), min_size=0, max_size=3))
def test_zig_zags_among_staircases(polys: list[list[tuple[int, int]]],
                                   walks: list[list[tuple[bool, int]]]) -> None:
    """Many short chains (a polygon then takes the grid) next to few long ones."""
    arrays = [_array(p, 1.0, 0.0) for p in polys] + [_walk(w) for w in walks]
    assert polygon_facts(arrays) == [facts_of(a) for a in arrays]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(-2, 2), st.integers(-2, 2)), min_size=3, max_size=30),
       st.integers(0, 3))
def test_near_misses_of_monotone_runs(steps: list[tuple[int, int]], gap: int) -> None:
    """Two copies of a walk side by side, ``gap`` apart, joined at both ends: long chains
    whose boxes overlap all along, edges that touch or miss by one unit."""
    d = np.array(steps, np.float64)
    run = np.cumsum(np.vstack(([0.0, 0.0], d)), axis=0)
    outline = np.vstack((run, run[::-1] + np.array([gap, 0.0])))
    arrays = [outline, outline[::-1].copy(), np.ascontiguousarray(outline[:, ::-1])]
    assert polygon_facts(arrays) == [facts_of(a) for a in arrays]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflow, as in facts_of itself
@settings(max_examples=150, deadline=None)
@given(st.lists(st.lists(st.tuples(extreme, extreme), min_size=3, max_size=12), min_size=1,
                max_size=5))
def test_extreme_coordinates(polys: list[list[tuple[float, float]]]) -> None:
    """Differences and products that overflow (inf, then NaN) or underflow."""
    arrays = [np.array(p, np.float64) for p in polys]
    assert repr(polygon_facts(arrays)) == repr([facts_of(a) for a in arrays])


def test_named_shapes() -> None:
    figure_eight = [[0, 0], [2, 2], [4, 0], [4, 4], [2, 2], [0, 4]]  # touches itself at (2, 2)
    bow_tie = [[0, 0], [4, 4], [4, 0], [0, 4]]
    retraced = [[0, 0], [4, 0], [4, 2], [6, 2], [2, 2], [2, 4], [0, 4]]  # collinear overlap
    vertex_on_edge = [[0, 0], [6, 0], [6, 4], [3, 0.0], [0, 4]]
    spike = [[0, 0], [4, 0], [4, 2], [8, 2], [4, 2], [4, 4], [0, 4]]
    # the first and last chains (which share vertex 0) also touch further on
    wrap = [[0, 0], [3, 0], [3, 1], [1, 1], [1, 0.0], [1, -1], [-1, -1], [-1, 0]]
    stair = [[x, x + s] for x in range(12) for s in (0, 1)]
    ladder = stair + [[x + 1, x] for x in range(11, -1, -1) for _ in (0,)]
    # spans that overflow: the grid cannot take them; 0 * inf is NaN in the area test
    huge = [[-1e308, 0], [1e308, 0], [1e308, 1], [0, -1], [-1e308, 1]]
    two_huge = [[-1e308, 0], [-1e308, 0], [1e308, 0]]
    tall = [[0, -1e308], [0, 1e308], [1, -1e308], [0, 5]]
    shapes = [np.array(s, np.float64) for s in (figure_eight, bow_tie, retraced,
                                                 vertex_on_edge, spike, wrap, stair,
                                                 ladder, huge, two_huge, tall)]
    got = polygon_facts(shapes)
    with np.errstate(over="ignore", invalid="ignore"):  # the reference, on the huge spans
        want = [facts_of(s) for s in shapes]
    assert got == want
    assert got[1].meet == ("cross", 0, 2)
    assert [f.meet is not None for f in got[:6]] == [True] * 6
