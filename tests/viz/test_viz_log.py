"""Core logging on plain arrays: timelines, gaps, and what an .rrd holds after a round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from hypothesis import given, settings
from hypothesis import strategies as st
from viz_fixtures import blob, read_rrd

from ivos_bench.errors import IvosError
from ivos_bench.viz import log as L


def _rec(path: Path) -> rr.RecordingStream:
    rec = rr.RecordingStream("ivos-bench-test", recording_id="test", send_properties=False)
    rec.save(path)
    return rec


def _close(rec: rr.RecordingStream) -> None:
    rec.flush()
    rec.disconnect()


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(st.sets(st.integers(0, 40), max_size=41), st.integers(1, 41))
def test_gaps_after_are_the_first_unlogged_frame_of_each_hole(logged: set[int], n: int) -> None:
    tl = L.SequenceTimeline.from_fps(n, 10.0)
    gaps = set(L.SequenceTimeline.gaps_after(tl, sorted(logged)).tolist())
    expected = {f for f in range(1, n) if f - 1 in logged and f not in logged}
    assert gaps == expected


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(st.lists(st.floats(-1.0, 5.0, allow_nan=False), max_size=20))
def test_nearest_frames_minimise_the_time_distance(times: list[float]) -> None:
    tl = L.SequenceTimeline.from_fps(30, 7.0, start_s=0.25)
    got = tl.nearest_frames(times)
    for t, f in zip(times, got, strict=True):
        best = np.min(np.abs(tl.times_s - t))
        assert abs(tl.times_s[f] - t) == pytest.approx(best, abs=1e-12)


def test_timeline_refuses_unknown_frames_and_bad_input() -> None:
    tl = L.SequenceTimeline(np.array([0, 2, 5]), np.array([0.0, 0.2, 0.5]))
    assert tl.times_of([5, 0]).tolist() == [0.5, 0.0]
    with pytest.raises(IvosError, match="frame 3 is not a frame"):
        tl.times_of([3])
    with pytest.raises(IvosError, match="strictly increasing"):
        L.SequenceTimeline(np.array([0, 0]), np.array([0.0, 0.1]))
    with pytest.raises(IvosError, match="fps must be positive"):
        L.SequenceTimeline.from_fps(3, 0.0)


@settings(deadline=None)  # a loaded 2-core CI machine must not fail on timing
@given(st.one_of(
    st.floats(0.0, 1.0).map(lambda v: np.full((2, 3), v, np.float32)),
    st.integers(0, 65535).map(lambda v: np.full((2, 3), v, np.uint16))))
def test_probability_quantisation_matches_round_255p(prob: np.ndarray) -> None:
    q = L.probability_to_u8(prob)
    assert q.dtype == np.uint8
    p = prob.astype(np.float64) / (65535.0 if prob.dtype == np.uint16 else 1.0)
    assert np.all(np.abs(q.astype(np.float64) - 255 * p) <= 0.5 + 1e-6)


def test_probability_out_of_range_is_refused() -> None:
    with pytest.raises(IvosError, match=r"\[0, 1\]"):
        L.probability_to_u8(np.full((2, 2), 1.5))


def test_entity_paths_keep_nesting_and_escape_names() -> None:
    assert L.entity_path("teaching/bottle/bottle2/scale/indoor") == \
        "/teaching/bottle/bottle2/scale/indoor"
    assert L.entity_path("a b") == r"/a\ b"


def test_round_trip_images_segmentations_and_scalars(tmp_path: Path) -> None:
    path = tmp_path / "core.rrd"
    rec = _rec(path)
    tl = L.SequenceTimeline.from_fps(6, 4.0, start_s=1.0)
    jpegs = [bytes([0xFF, 0xD8, 0xFF, i]) for i in range(6)]
    maps = [np.full((3, 4), 1302 + i, np.uint16) for i in (0, 1, 4)]
    # batch=2 splits the images into three send_columns calls
    assert L.log_images(rec, "/s/image", tl, range(6), iter(jpegs), batch=2) == 6
    L.log_segmentations(rec, "/s/gt", tl, [0, 1, 4], iter(maps), batch=2)
    L.log_scalars(rec, "/s/J", [0, 1, 2], tl.times_of([0, 1, 2]), [0.25, np.nan, 1.0])
    L.log_scalars(rec, "/s/exec", None, [1.05, 1.1], [3.0, 4.0])
    _close(rec)
    ents, recs, _ = read_rrd(path)
    assert [r.recording_id for r in recs] == ["test"]
    img = ents["/s/image"]
    assert img.frames_with("EncodedImage:blob") == list(range(6))
    assert [blob(b) for b in img.values("EncodedImage:blob")] == jpegs
    assert img.time_ns == [round((1.0 + f / 4.0) * 1e9) for f in img.frame if f is not None]
    gt = ents["/s/gt"]
    assert gt.frames_with("SegmentationImage:buffer") == [0, 1, 4]
    assert gt.frames_with("Clear:is_recursive") == [2, 5]  # nothing stale on 2, 3 and 5
    bufs = [np.frombuffer(blob(b), np.uint16) for b in gt.values("SegmentationImage:buffer")]
    assert [int(b[0]) for b in bufs] == [1302, 1303, 1306]
    fmt = gt.values("SegmentationImage:format")[0][0]
    assert (fmt["width"], fmt["height"]) == (4, 3)
    j = ents["/s/J"]
    assert j.frames_with("Scalars:scalars") == [0, 2]  # NaN dropped
    assert [v[0] for v in j.values("Scalars:scalars")] == [0.25, 1.0]
    ex = ents["/s/exec"]
    assert ex.frame == [None, None]  # time timeline only
    assert ex.time_ns == [1_050_000_000, 1_100_000_000]


def test_polygons_close_and_keep_labels_per_frame(tmp_path: Path) -> None:
    path = tmp_path / "poly.rrd"
    rec = _rec(path)
    tl = L.SequenceTimeline.from_fps(3, 1.0)
    tri = L.Polygon(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]]), "bottle2 (object)", 1302)
    line = L.Polygon(np.array([[1.0, 1.0], [2.0, 2.0]]), "hand", 11, closed=False)
    L.log_polygons(rec, "/s/poly", tl, [0, 1], [[tri, line], [tri]])
    _close(rec)
    rows = read_rrd(path)[0]["/s/poly"]
    strips = rows.values("LineStrips2D:strips")
    assert strips[0][0] == [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 0.0]]
    assert strips[0][1] == [[1.0, 1.0], [2.0, 2.0]]
    assert len(strips[1]) == 1
    assert rows.values("LineStrips2D:labels")[0] == ["bottle2 (object)", "hand"]
    assert rows.values("LineStrips2D:class_ids")[0] == [1302, 11]
    assert rows.frames_with("Clear:is_recursive") == [2]


def test_length_mismatch_is_an_error(tmp_path: Path) -> None:
    rec = _rec(tmp_path / "bad.rrd")
    tl = L.SequenceTimeline.from_fps(3, 1.0)
    with pytest.raises(IvosError, match="2 items for 3 frames"):
        L.log_images(rec, "/s/image", tl, [0, 1, 2], [b"\xff\xd8\xff", b"\xff\xd8\xff"])
    with pytest.raises(IvosError, match="uint8/uint16"):
        L.log_segmentations(rec, "/s/gt", tl, [0], [np.zeros((2, 2), np.float32)])
    _close(rec)
