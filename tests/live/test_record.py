"""SessionRecorder: a live teaching session recorded into the IVOS raw layout reads back
through validate and the index exactly as recorded."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ivos_bench import open_index, vocab
from ivos_bench.annotations import polygon_mask
from ivos_bench.errors import IvosError
from ivos_bench.index.build import build_index
from ivos_bench.layouts.validate import validate_path
from ivos_bench.live.record import (
    JPEG_QUALITY,
    MIN_COMPONENT_PIXELS,
    RECORDED_BY,
    SessionRecorder,
    mask_polygons,
)

H, W, N = 48, 64, 20
SEQ = "teaching/bottle/bottle1/translation/indoor"
EMPTY = 7  # the frame given an empty mask
UNMASKED = (3, 11)  # frames given no mask at all
TWO = 12  # the frame given a two-component mask (plus a speck)


def _frame(i: int) -> np.ndarray:
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[..., 0] = 200  # red: the JPEG must come back red (RGB -> BGR done right)
    rgb[..., 1] = 4 * i
    rgb[..., 2] = 30
    return rgb


def _mask(i: int) -> np.ndarray:
    m = np.zeros((H, W), np.uint8)
    if i == EMPTY:
        return m.astype(bool)
    cv2.ellipse(m, (12 + 2 * i, 24), (9, 6), 10 * i, 0, 360, 1, -1)  # a moving ellipse
    if i == TWO:
        m[:] = 0
        m[5:15, 5:20] = 1
        m[30:44, 40:60] = 1
        m[34:38, 46:52] = 0  # a hole
    return m.astype(bool)


def _record(root: Path, **kw: object) -> dict[int, np.ndarray]:
    masks: dict[int, np.ndarray] = {}
    with SessionRecorder(root, instance="bottle1", fps=15, width=W, height=H,
                         **kw) as rec:  # type: ignore[arg-type]
        for i in range(N):
            assert rec.add_frame(_frame(i)) == i
            if i in UNMASKED:
                continue
            m = _mask(i)
            if i == TWO:
                speck = m.copy()
                speck[0, W - 1] = True  # a 1-pixel speck: dropped
                rec.add_mask(i, speck)
            else:
                rec.add_mask(i, m)
            masks[i] = m
    return masks


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[int, np.ndarray]]:
    root = tmp_path_factory.mktemp("live") / "ds"
    return root, _record(root)


def test_layout_files_and_metadata(recorded: tuple[Path, dict[int, np.ndarray]]) -> None:
    root, _ = recorded
    ds = json.loads((root / "dataset.json").read_text())
    assert ds["layout"] == "ivos-raw" and ds["name"] == "ds"
    folder = root / SEQ
    assert sorted(p.name for p in (folder / "frames").iterdir()) == [
        f"{i:06d}.jpg" for i in range(N)]
    meta = json.loads((folder / "session.json").read_text())
    assert {k: meta[k] for k in ("kind", "category", "instance", "transformation",
                                 "illumination", "fps", "width", "height", "num_frames",
                                 "recorded_by", "pre_annotated")} == {
        "kind": "teaching", "category": "bottle", "instance": "bottle1",
        "transformation": "translation", "illumination": "indoor", "fps": 15.0, "width": W,
        "height": H, "num_frames": N, "recorded_by": RECORDED_BY, "pre_annotated": True}
    assert "interrupted" not in meta
    bgr = cv2.imread(str(folder / "frames" / "000005.jpg"))
    assert np.abs(bgr[..., ::-1].astype(int) - _frame(5)).max() <= 6  # quality 90, RGB kept
    assert JPEG_QUALITY == 90
    # nothing but the dataset and the session: no staging folder left
    assert sorted(p.name for p in (root / SEQ).parent.iterdir()) == ["indoor"]
    via = json.loads((folder / "annotations.json").read_text())
    assert len(via["_via_img_metadata"]) == N  # every frame listed
    region = via["_via_attributes"]["region"]
    assert region["instance"]["default_value"] == "bottle1"
    assert region["category"]["default_options"] == {"bottle": True}


def test_validates_without_errors(recorded: tuple[Path, dict[int, np.ndarray]]) -> None:
    root, _ = recorded
    problems = validate_path(root)
    assert [p for p in problems if p.severity == "error"] == []
    # warnings: the hole's zero-width bridge touches the outline; the unmasked and the
    # empty frames are gaps in the annotation
    assert {(p.code, p.frame) for p in problems if p.code == "self-touching"} == {
        ("self-touching", f"{TWO:06d}.jpg")}
    gaps = sorted(int(str(p.frame)[:6]) + 1 for p in problems if p.code == "annotation-gap")
    assert gaps == sorted([*UNMASKED, EMPTY])
    assert {p.code for p in problems} <= {"self-touching", "annotation-gap"}


def test_index_reads_the_masks_exactly(recorded: tuple[Path, dict[int, np.ndarray]],
                                       tmp_path: Path) -> None:
    root, masks = recorded
    build_index(root, tmp_path / "idx")
    idx = open_index(tmp_path / "idx")
    seqs = idx.sequences()
    assert list(seqs["sequence_id"]) == [SEQ]
    row = seqs.iloc[0]
    assert (row["category"], row["instance"], row["transformation"], row["illumination"]) == (
        "bottle", "bottle1", "translation", "indoor")
    assert (row["num_frames"], row["width"], row["height"], row["fps"]) == (N, W, H, 15.0)
    masked = sorted(i for i, m in masks.items() if m.any())
    assert row["num_annotated"] == len(masked)
    frames = idx.frames()
    assert list(frames.loc[frames["annotated"], "frame_index"]) == masked
    objs = idx.objects()
    assert list(zip(objs["instance"], objs["category"], objs["role"], strict=True)) == [
        ("bottle1", "bottle", "object")]
    for i in masked:
        np.testing.assert_array_equal(idx.instance_mask(SEQ, i, "bottle1"), masks[i])
        np.testing.assert_array_equal(idx.mask(SEQ, i) != 0, masks[i])
    regions = idx.regions()
    assert (regions["frame_index"] == TWO).sum() == 2  # one polygon per component


def test_second_recorder_refused_then_forced(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    _record(root)
    with pytest.raises(IvosError, match="exists already"):
        SessionRecorder(root, instance="bottle1", fps=15, width=W, height=H)
    with SessionRecorder(root, instance="bottle1", fps=15, width=W, height=H,
                         force=True) as rec:
        rec.add_frame(_frame(0))
        rec.add_frame(_frame(1))
    meta = json.loads((root / SEQ / "session.json").read_text())
    assert meta["num_frames"] == 2 and meta["pre_annotated"] is False
    assert len(list((root / SEQ / "frames").iterdir())) == 2
    assert sorted(p.name for p in (root / SEQ).parent.iterdir()) == ["indoor"]


def test_force_with_nothing_recorded_keeps_the_old_session(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    _record(root)
    rec = SessionRecorder(root, instance="bottle1", fps=15, width=W, height=H, force=True)
    assert rec.close() == root / SEQ
    assert json.loads((root / SEQ / "session.json").read_text())["num_frames"] == N
    assert sorted(p.name for p in (root / SEQ).parent.iterdir()) == ["indoor"]


def _leftovers(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*")
                  if p.name.startswith(".") or "partial" in p.name)


def test_exception_in_block_keeps_a_complete_interrupted_session(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    with pytest.raises(RuntimeError, match="camera"), \
            SessionRecorder(root, instance="mug2", fps=30, width=W, height=H) as rec:
        for i in range(4):
            rec.add_frame(_frame(i))
            rec.add_mask(i, _mask(i))
            staging = [p for p in rec.session_dir.parent.iterdir()]
            assert len(staging) == 1 and staging[0].name.startswith(".indoor.")
            assert not rec.session_dir.exists()  # nothing in the dataset while recording
        raise RuntimeError("camera lost")
    folder = root / "teaching/mug/mug2/translation/indoor"
    meta = json.loads((folder / "session.json").read_text())
    assert meta["interrupted"] is True and meta["num_frames"] == 4
    assert _leftovers(root) == []
    assert [p for p in validate_path(root) if p.severity == "error"] == []


def test_exception_before_any_frame_leaves_no_session(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    with pytest.raises(KeyboardInterrupt), \
            SessionRecorder(root, instance="mug2", fps=30, width=W, height=H):
        raise KeyboardInterrupt
    assert not (root / "teaching/mug/mug2/translation/indoor").exists()
    assert _leftovers(root) == []
    assert sorted(p.name for p in root.iterdir()) == ["dataset.json"]  # no empty folders


def test_a_session_published_meanwhile_is_not_replaced(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    first = SessionRecorder(root, instance="mug2", fps=30, width=W, height=H)
    second = SessionRecorder(root, instance="mug2", fps=30, width=W, height=H)
    for rec, n in ((first, 2), (second, 3)):
        for i in range(n):
            rec.add_frame(_frame(i))
    first.close()
    with pytest.raises(IvosError, match="meanwhile"):
        second.close()
    meta = json.loads((first.session_dir / "session.json").read_text())
    assert meta["num_frames"] == 2
    assert _leftovers(root) == []


def test_failed_close_leaves_no_staging_and_no_session(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import ivos_bench.live.record as record

    root = tmp_path / "ds"
    rec = SessionRecorder(root, instance="mug2", fps=30, width=W, height=H)
    rec.add_frame(_frame(0))

    def boom(*a: object, **k: object) -> str:
        raise OSError("disk full")

    monkeypatch.setattr(record, "render_via", boom)
    with pytest.raises(OSError, match="disk full"):
        rec.close()
    assert not rec.session_dir.exists()
    assert _leftovers(root) == []
    assert rec.close() == rec.session_dir  # idempotent


def test_new_root_gets_dataset_json_and_non_raw_root_is_refused(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    SessionRecorder(empty, instance="bowl3", fps=30, width=W, height=H).close()
    assert json.loads((empty / "dataset.json").read_text())["layout"] == "ivos-raw"
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    with pytest.raises(IvosError, match="not an IVOS raw dataset"):
        SessionRecorder(other, instance="bowl3", fps=30, width=W, height=H)
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]
    (other / "dataset.json").write_text('{"layout": "something-else"}')
    with pytest.raises(IvosError, match="not an IVOS raw dataset"):
        SessionRecorder(other, instance="bowl3", fps=30, width=W, height=H)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(IvosError, match="not a folder"):
        SessionRecorder(a_file, instance="bowl3", fps=30, width=W, height=H)


@pytest.mark.parametrize(("kw", "match"), [
    ({"instance": "a/b1"}, "instance must be"),
    ({"instance": ".."}, "instance must be"),
    ({"instance": ""}, "instance must be"),
    ({"instance": "Bottle1"}, "instance must be"),
    ({"instance": "widget"}, "cannot derive a category"),
    ({"instance": "x1", "category": "a/b"}, "category must be"),
    ({"instance": "bottle1", "transformation": "zoom"}, "unknown transformation 'zoom'"),
    ({"instance": "bottle1", "illumination": "night"}, "unknown illumination 'night'"),
    ({"instance": "bottle1", "fps": 0}, "fps must be"),
    ({"instance": "bottle1", "width": 0}, "width must be"),
])
def test_bad_arguments_are_clear_errors(tmp_path: Path, kw: dict[str, object],
                                        match: str) -> None:
    args: dict[str, object] = {"fps": 30, "width": W, "height": H, **kw}
    with pytest.raises(IvosError, match=match):
        SessionRecorder(tmp_path / "ds", **args)  # type: ignore[arg-type]
    assert not (tmp_path / "ds" / "teaching").exists()


def test_explicit_category_and_other_names(tmp_path: Path) -> None:
    rec = SessionRecorder(tmp_path / "ds", instance="widget", category="gadget",
                          transformation="non_rigid", illumination="daylight", fps=30,
                          width=W, height=H)
    rec.add_frame(_frame(0))
    assert rec.close() == tmp_path / "ds/teaching/gadget/widget/non_rigid/daylight"
    assert (rec.session_dir / "session.json").is_file()


def test_bad_frames_and_masks(tmp_path: Path) -> None:
    with SessionRecorder(tmp_path / "ds", instance="jar1", fps=30, width=W, height=H) as rec:
        with pytest.raises(IvosError, match="uint8"):
            rec.add_frame(np.zeros((H, W, 3), np.float32))
        with pytest.raises(IvosError, match="uint8"):
            rec.add_frame(np.zeros((W, H, 3), np.uint8))
        with pytest.raises(IvosError, match="no recorded frame 0"):
            rec.add_mask(0, np.zeros((H, W), bool))
        assert rec.add_frame(_frame(0)) == 0
        with pytest.raises(IvosError, match="mask must be"):
            rec.add_mask(0, np.zeros((H, W), np.float32))
        with pytest.raises(IvosError, match="mask must be"):
            rec.add_mask(0, np.zeros((H + 1, W), bool))
        rec.add_mask(0, _mask(0).astype(np.uint8) * 255)  # integers: nonzero is foreground
    rec.close()  # idempotent
    with pytest.raises(IvosError, match="closed"):
        rec.add_frame(_frame(1))


def test_vocab_agrees_with_the_synthetic_world() -> None:
    from ivos_bench.synth.scenes import TRANSFORMATIONS

    assert vocab.TRANSFORMATIONS == TRANSFORMATIONS


masks = st.integers(1, 20).flatmap(lambda h: st.integers(1, 20).flatmap(
    lambda w: arrays(np.bool_, (h, w))))


def _expected(mask: np.ndarray, min_pixels: int) -> tuple[int, np.ndarray]:
    """Independently of the module: the 8-connected components of at least
    ``min_pixels`` pixels, each with its 4-connected holes under ``min_pixels`` filled."""
    from scipy import ndimage

    labels, n = ndimage.label(mask, structure=np.ones((3, 3)))
    want = np.zeros_like(mask)
    kept = 0
    for k in range(1, n + 1):
        comp = labels == k
        if comp.sum() < min_pixels:
            continue
        kept += 1
        holes, m = ndimage.label(~np.pad(comp, 1))  # 4-connected background pieces
        for j in range(1, m + 1):
            piece = holes == j
            if not piece[0, 0] and piece.sum() < min_pixels:
                comp |= piece[1:-1, 1:-1]
        want |= comp
    return kept, want


@settings(max_examples=300, deadline=None)
@given(masks, st.sampled_from([0, 1, 3, MIN_COMPONENT_PIXELS]))
def test_polygons_rasterize_to_the_mask_less_specks_and_small_holes(
        mask: np.ndarray, min_pixels: int) -> None:
    h, w = mask.shape
    kept, want = _expected(mask, min_pixels)
    polys = mask_polygons(mask, min_pixels)
    assert len(polys) == kept  # one polygon per kept component
    got = np.zeros_like(mask)
    for p in polys:
        m = polygon_mask(p, h, w)
        assert not (got & m).any()
        got |= m
    np.testing.assert_array_equal(got, want)
    if min_pixels <= 1:
        np.testing.assert_array_equal(got, mask)  # exact


def test_small_holes_are_filled_large_ones_kept() -> None:
    m = np.zeros((30, 30), bool)
    m[2:28, 2:28] = True
    m[5:7, 5:7] = False  # 4 pixels: filled
    m[15:20, 15:20] = False  # 25 pixels: kept
    (poly,) = mask_polygons(m)
    want = m.copy()
    want[5:7, 5:7] = True
    np.testing.assert_array_equal(polygon_mask(poly, 30, 30), want)


def test_a_leftover_staging_folder_is_no_session(recorded: tuple[Path, dict[int, np.ndarray]],
                                                 tmp_path: Path) -> None:
    """A process killed between writing session.json and the final rename leaves a
    hidden staging folder with a session.json: the loaders skip it, validate warns."""
    import shutil

    from ivos_bench.layouts.raw import find_sessions

    root = tmp_path / "ds"
    shutil.copytree(recorded[0], root)
    shutil.copytree(root / SEQ, (root / SEQ).with_name(".indoor.0badc0de.partial"))
    assert [s.sequence_id for s in find_sessions(root)] == [SEQ]
    codes = [(p.code, p.severity) for p in validate_path(root) if p.code == "session-path"]
    assert codes == [("session-path", "warning")]
