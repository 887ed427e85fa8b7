"""``ivos-bench live`` with the bundled lite MotAdapt-2 on an easy clip: the recorded
pre-annotations, once indexed, overlap the clip's ground truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from clip import make_clip

from tests.cli_main import run_main


@pytest.mark.slow
def test_motadapt_pre_annotations_match_the_ground_truth(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    clip = make_clip(tmp_path / "clip.avi", num_frames=90)
    root = tmp_path / "ds"
    code, _, err = run_main(["live", "--segmenter", "motadapt-discrete", "--source",
                             str(clip.path), "--teach-frames", "3", "--no-pace",
                             "--param", "threads=1", "--param", "steps=25",
                             "--record", str(root), "--instance", "toy1"], capsys)
    assert code == 0, err
    assert "segmented 87)" in err and "(3 pseudo-labels)" in err, err
    code, _, err = run_main(["index", str(root), "-o", str(tmp_path / "ds.index")], capsys)
    assert code == 0, err
    from ivos_bench import open_index

    idx = open_index(tmp_path / "ds.index")
    frames = idx.frames()
    (seq,) = set(frames["sequence_id"])
    annotated = [int(i) for i in frames.loc[frames["annotated"], "frame_index"]]
    assert annotated == list(range(3, 90))  # the segmented frames (no drop, unpaced)
    ious = []
    for i in annotated:
        pred, gt = idx.instance_mask(seq, i, "toy1"), clip.masks[i]
        ious.append((pred & gt).sum() / max((pred | gt).sum(), 1))
    assert float(np.mean(ious)) >= 0.5, ious
