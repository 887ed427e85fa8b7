"""MotAdapt through the real harness on the tiny synthetic world (seconds)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from PIL import Image


def test_hri_run_saves_pseudo_labels(tmp_path: Path) -> None:
    from ivos_bench.harness import run_segmenter
    from ivos_bench.index.build import build_index
    from ivos_bench.synth import generate

    generate(tmp_path / "world", preset="tiny", seed=0, layout="raw")
    build_index(tmp_path / "world", tmp_path / "idx", progress=False)
    out = tmp_path / "run"
    result = run_segmenter(tmp_path / "idx", "motadapt-discrete", "hri", out,
                           params={"threads": 1}, save_pseudo_labels=True, progress=False)
    assert result.ok
    for inst in ("bottle1", "mug1"):
        files = sorted((out / "pseudo_labels" / inst).glob("*.png"))
        assert [f.name for f in files] == ["000000.png", "000001.png"]
        for f in files:
            lab = np.array(Image.open(f))
            assert lab.shape == (120, 160) and set(np.unique(lab)) <= {0, 1, 255}
            assert (lab == 1).any() and (lab == 0).any()
    scores = pd.read_parquet(out / "scores.parquet")
    assert len(scores) > 0 and scores["J"].between(0, 1).all()
