from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from baselines.motadapt.flow import dis_flow, flow_to_color, frame_flows, make_colorwheel


def test_colorwheel_has_55_colours_at_known_anchors() -> None:
    w = make_colorwheel()
    assert w.shape == (55, 3)
    # start of each segment: red, yellow, green, cyan, blue, magenta
    assert w[0].tolist() == [255, 0, 0]
    assert w[15].tolist() == [255, 255, 0]
    assert w[21].tolist() == [0, 255, 0]
    assert w[25].tolist() == [0, 255, 255]
    assert w[36].tolist() == [0, 0, 255]
    assert w[49].tolist() == [255, 0, 255]
    # inside segments: floor(255 * i / n)
    assert w[1].tolist() == [255, 17, 0]
    assert w[27].tolist() == [0, 209, 255]
    assert w[54].tolist() == [255, 0, 43]  # 255 - floor(255 * 5 / 6)


def _one(u: float, v: float, max_flow: float | None = None) -> list[int]:
    flow = np.array([[[u, v]]], np.float32)
    return flow_to_color(flow, max_flow=max_flow)[0, 0].tolist()


def test_known_directions() -> None:
    assert _one(1, 0) == [255, 0, 0]  # right: red
    assert _one(-1, 0) == [0, 209, 255]  # left: wheel[27]
    assert _one(0, 1) == [255, 229, 0]  # down: halfway wheel[13..14]
    assert _one(0, -1) == [88, 0, 255]  # up: halfway wheel[40..41]
    assert _one(0, 0) == [255, 255, 255]  # no motion: white


def test_magnitude_saturation_and_overflow() -> None:
    assert _one(1, 0, max_flow=2.0) == [255, 127, 127]  # half magnitude: half saturated
    assert _one(4, 0, max_flow=2.0) == [191, 0, 0]  # beyond max: darkened by 0.75


def test_normalised_by_largest_vector() -> None:
    flow = np.zeros((1, 2, 2), np.float32)
    flow[0, 0] = (10, 0)
    flow[0, 1] = (5, 0)
    img = flow_to_color(flow)
    assert img[0, 0].tolist() == [255, 0, 0]
    assert img[0, 1].tolist() == [255, 127, 127]


def test_non_finite_is_black_and_bad_shape_rejected() -> None:
    flow = np.array([[[np.nan, 0.0], [1.0, 0.0]]], np.float32)
    img = flow_to_color(flow)
    assert img[0, 0].tolist() == [0, 0, 0]
    assert img[0, 1].tolist() == [255, 0, 0]
    with pytest.raises(ValueError):
        flow_to_color(np.zeros((3, 3)))


@settings(max_examples=50, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(0.1, 10))
def test_scale_invariance_of_direction(u: float, v: float, k: float) -> None:
    assume(u * u + v * v > 0.01)  # far above the 1e-5 guard of the normalisation
    flow = np.array([[[u, v], [0, 0]]], np.float64)
    a = flow_to_color(flow)
    b = flow_to_color(flow * k)
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 1
    assert a[0, 1].tolist() == [255, 255, 255]


def test_dis_flow_recovers_a_shift() -> None:
    rng = np.random.default_rng(0)
    import cv2

    noise = rng.integers(0, 255, (80, 100), dtype=np.uint8)
    base = np.asarray(cv2.GaussianBlur(noise, (7, 7), 2), np.uint8)
    shifted = np.roll(base, 3, axis=1)  # content moves 3 px right
    flow = dis_flow(base, shifted, preset="medium")
    u = np.median(flow[20:60, 20:80, 0])
    v = np.median(flow[20:60, 20:80, 1])
    assert abs(u - 3) < 0.5 and abs(v) < 0.5
    flows = frame_flows([base, shifted])
    assert len(flows) == 2
    assert np.median(flows[1][20:60, 20:80, 0]) == pytest.approx(3, abs=0.5)
    assert frame_flows([base])[0].shape == (80, 100, 2)


def _reference_color(flow: np.ndarray) -> np.ndarray:
    """The float64 reference (Middlebury computeColor / flow_vis), pixel by pixel."""
    w = make_colorwheel()
    u, v = flow[..., 0].astype(np.float64), flow[..., 1].astype(np.float64)
    m = np.sqrt(u * u + v * v).max() + 1e-5
    out = np.zeros((*u.shape, 3), np.uint8)
    for (y, x), _ in np.ndenumerate(u):
        uu, vv = u[y, x] / m, v[y, x] / m
        rad = np.hypot(uu, vv)
        fk = (np.arctan2(-vv, -uu) / np.pi + 1) / 2 * 54
        k0 = int(np.floor(fk))
        k1 = (k0 + 1) % 55
        f = fk - k0
        for i in range(3):
            col = (1 - f) * w[k0, i] / 255 + f * w[k1, i] / 255
            col = 1 - rad * (1 - col) if rad <= 1 else col * 0.75
            out[y, x, i] = int(np.floor(255 * col))
    return out


def test_matches_float64_reference_within_one_level() -> None:
    flow = np.random.default_rng(1).normal(0, 4, (12, 15, 2)).astype(np.float32)
    diff = np.abs(flow_to_color(flow).astype(int) - _reference_color(flow).astype(int))
    assert diff.max() <= 1 and (diff > 0).mean() < 0.01


@pytest.mark.parametrize("u, v", [(93.07263839482818, 248.2144576244333),
                                  (285.3197870560922, -235.51366296831165),
                                  (-198.00692911835233, -210.11067247472275)])
def test_largest_vector_stays_on_the_wheel_for_large_flows(u: float, v: float) -> None:
    # float32 rounding once put the normalised largest vector just past radius 1 (darkened)
    flow = np.array([[[u, v], [0, 0]]], np.float64)
    a = flow_to_color(flow).astype(int)
    b = flow_to_color(flow * 1.0001).astype(int)
    assert np.abs(a - b).max() <= 1
    assert a[0, 0].max() == 255  # on the wheel's rim a channel is saturated
