"""Validation of what a segmenter returns: quantisation, and failures naming sequence/frame."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from harness_data import plugin
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ivos_bench.harness import run_segmenter
from ivos_bench.harness.outputs import FOREGROUND_Q, OutputError, quantize


@given(arrays(np.float64, (3, 4), elements=st.floats(0, 1)))
def test_probability_foreground_iff_at_least_half(p: np.ndarray) -> None:
    q = quantize(p, (3, 4))
    assert q.dtype == np.uint8
    np.testing.assert_array_equal(q >= FOREGROUND_Q, p >= 0.5)
    assert np.all(np.abs(q.astype(float) - 255 * p) <= 0.5 + 1e-9)


@pytest.mark.parametrize("mask", [np.array([[True, False]]), np.array([[1, 0]], np.int64),
                                  np.array([[255, 0]], np.uint8), np.array([[1, 0]], np.uint8)])
def test_masks_of_every_documented_kind(mask: np.ndarray) -> None:
    np.testing.assert_array_equal(quantize(mask, (1, 2)), [[255, 0]])


@pytest.mark.parametrize(("out", "message"), [
    (np.zeros((2, 2)), r"shape \(2, 2\), expected \(1, 2\)"),
    (np.zeros((1, 2, 1)), "shape"),
    (np.array([[np.nan, 0.0]]), "NaN"),
    (np.array([[np.inf, 0.0]]), "NaN or infinite"),
    (np.array([[1.5, 0.0]]), r"outside \[0, 1\]"),
    (np.array([[-0.1, 0.0]]), r"outside \[0, 1\]"),
    (np.array([[2, 0]], np.int32), "0/1 or 0/255"),
    (np.array([[7, 0]], np.uint8), "0/1 or 0/255"),
    (np.array([["a", "b"]]), "dtype <U1"),
    (np.array([[1j, 0]]), "dtype complex"),
])
def test_bad_outputs_are_refused(out: np.ndarray, message: str) -> None:
    with pytest.raises(OutputError, match=message):
        quantize(out, (1, 2))


@pytest.mark.parametrize(("name", "frame", "message"), [
    ("HalfSize", 0, "output has shape (20, 28), expected (40, 56) (H, W)"),
    ("NaNOnThird", 2, "NaN"),
])
def test_bad_output_is_a_recorded_failure_naming_sequence_and_frame(
        release_index: Path, tmp_path: Path, name: str, frame: int, message: str) -> None:
    result = run_segmenter(release_index, plugin(name), "hri", tmp_path / "run", progress=False,
                           selection={"instance": "bottle1"})
    assert not result.ok
    [failure] = result.failures
    assert failure["unit"] == "bottle1" and failure["frame_index"] == frame
    assert failure["sequence_id"] == "Scale/bottle1"
    assert failure["message"].startswith(f"sequence Scale/bottle1, frame {frame}: ")
    assert message in failure["message"]
    unit = result.run["units"][0]
    assert unit["status"] == "failed" and "Traceback" in unit["error"]["traceback"]
    assert len(result.scores) == 0 and not (tmp_path / "run" / "predictions").exists()


@pytest.mark.parametrize(("name", "options", "message"), [
    ("ShortVideo", {}, "segment_video yielded 5 results for 6 frames"),
    ("BadPseudo", {"save_pseudo_labels": True},
     "pseudo-label of teaching frame 0 has values other than 0, 1 and 255"),
    ("TransposedPseudo", {"save_pseudo_labels": True},
     "pseudo-label of teaching frame 0 is uint8 ("),
])
def test_video_and_pseudo_label_contract_violations_fail_the_unit(
        release_index: Path, tmp_path: Path, name: str, options: dict[str, bool],
        message: str) -> None:
    result = run_segmenter(release_index, plugin(name), "hri", tmp_path / "run", progress=False,
                           selection={"instance": "bottle1"}, **options)
    [failure] = result.failures
    assert message in failure["message"]
    assert not (tmp_path / "run" / "pseudo_labels").exists()


def test_pseudo_labels_are_not_validated_unless_asked(release_index: Path, tmp_path: Path
                                                      ) -> None:
    result = run_segmenter(release_index, plugin("BadPseudo"), "hri", tmp_path / "run",
                           progress=False, selection={"instance": "bottle1"})
    assert result.ok
