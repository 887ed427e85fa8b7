"""evaluate_results end to end on real indexes built from tiny DAVIS and IVOS-release datasets."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from ivos_bench.errors import IvosError
from ivos_bench.evaluate import evaluate_results
from ivos_bench.index.api import Index, open_index
from ivos_bench.index.build import build_index
from ivos_bench.masks import davis_palette
from ivos_bench.metrics import score_label_maps

H, W = 36, 48


def _png(path: Path, arr: np.ndarray, palette: bool) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(arr.astype(np.uint8))
    if palette:
        im.putpalette(davis_palette())
    im.save(path)


def _jpg(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.full((H, W, 3), 90, np.uint8))


def _davis_labels(seq: str, i: int) -> np.ndarray:
    lab = np.zeros((H, W), np.uint8)
    lab[4:14, 3 + i:15 + i] = 1
    if seq == "pair":
        lab[18:30, 20 + i:34 + i] = 2
    return lab


@pytest.fixture(scope="module")
def davis(tmp_path_factory: pytest.TempPathFactory) -> tuple[Index, Path]:
    d = tmp_path_factory.mktemp("davis")
    root = d / "DAVIS"
    for seq in ("pair", "solo"):
        for i in range(6):
            _jpg(root / "JPEGImages" / "480p" / seq / f"{i:05d}.jpg")
            _png(root / "Annotations" / "480p" / seq / f"{i:05d}.png", _davis_labels(seq, i), True)
    (root / "ImageSets" / "2017").mkdir(parents=True)
    (root / "ImageSets" / "2017" / "val.txt").write_text("pair\nsolo\n")
    build_index(root, d / "idx")
    results = d / "results"
    for seq in ("pair", "solo"):
        for i in range(6):
            pred = np.roll(_davis_labels(seq, i), i % 3 - 1, axis=i % 2)
            if seq == "solo":
                pred = pred * 255  # binary 0/255 for the single object
            _png(results / seq / f"{i:05d}.png", pred, seq == "pair")
    return open_index(d / "idx"), results


def test_davis_semi_supervised_drops_first_and_last_frame(davis: tuple[Index, Path]) -> None:
    idx, results = davis
    res = evaluate_results(idx, results, "semi-supervised")
    df = res.per_frame()
    assert sorted(set(df["frame_index"])) == [1, 2, 3, 4]
    assert len(df) == 4 * 3  # pair: 2 objects, solo: 1
    for row in df.itertuples():  # ground truth straight from the annotation PNGs
        gt = _davis_labels(row.sequence_id, row.frame_index)
        pred = np.array(Image.open(results / row.sequence_id / f"{row.name}.png"))
        if row.sequence_id == "solo":
            pred = (pred == 255).astype(np.uint8)
        s = score_label_maps(gt, pred, [row.object_id])[0]
        assert (row.J, row.F, row.F_precision, row.F_recall) == (
            s.J, s.F, s.F_precision, s.F_recall)
    g = res.global_table()
    assert g.loc[0, "Objects"] == 3 and g.loc[0, "Frames"] == 8
    assert 0.3 < g.loc[0, "J-Mean"] < 1.0


def test_davis_unsupervised_scores_every_frame_and_workers_agree(
        davis: tuple[Index, Path]) -> None:
    idx, results = davis
    one = evaluate_results(idx, results, "unsupervised", workers=1)
    assert sorted(set(one.per_frame()["frame_index"])) == list(range(6))
    two = evaluate_results(idx.path, results, "unsupervised", workers=2)
    pd.testing.assert_frame_equal(one.per_frame(), two.per_frame())
    sel = evaluate_results(idx, results, "unsupervised", {"sequence": "solo"})
    assert set(sel.per_frame()["sequence_id"]) == {"solo"}


def test_missing_file_is_reported_against_a_real_index(davis: tuple[Index, Path],
                                                       tmp_path: Path) -> None:
    idx, results = davis
    partial = tmp_path / "partial"
    (partial / "solo").mkdir(parents=True)
    for p in sorted((results / "solo").glob("*.png"))[:3]:
        (partial / "solo" / p.name).write_bytes(p.read_bytes())
    with pytest.raises(IvosError, match=r"3 prediction\(s\) missing(.|\n)*solo/00003\.png"):
        evaluate_results(idx, partial, "unsupervised", {"sequence": "solo"})


@pytest.fixture(scope="module")
def release(tmp_path_factory: pytest.TempPathFactory) -> tuple[Index, Path]:
    """bottle1 taught on Translation, evaluated on Scale and in a task beside mug1."""
    d = tmp_path_factory.mktemp("release")
    root = d / "IVOS"
    for split in ("Translation", "Scale"):
        for i in range(5):
            m = np.zeros((H, W), np.uint8)
            m[6:20, 5 + i:17 + i] = 255
            _jpg(root / split / "Images" / "bottle1" / f"{i:05d}.jpg")
            _png(root / split / "Masks" / "bottle1" / f"{i:05d}.png", m, False)
    for i in range(5):
        sem = np.zeros((H, W), np.uint8)
        sem[4:16, 3 + i:13 + i] = 3  # bottle1
        sem[18:32, 20:34] = 12  # mug1
        _jpg(root / "Tasks" / "pouring" / "Images" / "task1" / f"{i:05d}.jpg")
        _png(root / "Tasks" / "pouring" / "Masks_Semantic" / "task1" / f"{i:05d}.png", sem, False)
    build_index(root, d / "idx")
    return open_index(d / "idx"), d


def test_hri_binary_predictions_score_the_taught_instance(release: tuple[Index, Path]) -> None:
    idx, d = release
    from ivos_bench.index.protocols import plan

    evs = [e for u in plan(idx, "hri", idx.selection(instance="bottle1")) for e in u.evaluations]
    assert evs, "the plan evaluates bottle1 somewhere"
    results = d / "results"
    for ev in evs:  # a perfect 0/255 mask of the taught instance in every scored frame
        frames = idx.frames(sequence=ev.sequence_id).set_index("frame_index")
        for fi in ev.frame_indices:
            gt = idx.mask(ev.sequence_id, fi)
            binary = np.isin(gt, list(ev.object_ids)).astype(np.uint8) * 255
            _png(results / ev.sequence_id / f"{frames.loc[fi, 'name']}.png", binary, False)
    res = evaluate_results(idx, results, "hri", {"instance": "bottle1"})
    df = res.per_frame()
    assert set(df["instance"]) == {"bottle1"}
    assert (df["J"] == 1.0).all() and (df["F"] == 1.0).all()
    assert set(res.miou_per_split()) == {s for s in (e.split for e in evs) if s}
    assert "teaching frames excluded" in res.frame_rule


def test_cli_error_is_one_line_naming_the_missing_files(davis: tuple[Index, Path],
                                                        tmp_path: Path) -> None:
    import subprocess
    import sys

    idx, results = davis
    partial = tmp_path / "partial"
    (partial / "solo").mkdir(parents=True)
    (partial / "solo" / "00000.png").write_bytes((results / "solo" / "00000.png").read_bytes())
    cmd = [sys.executable, "-m", "ivos_bench", "evaluate", str(idx.path), "--results",
           str(partial), "--protocol", "unsupervised", "--sequence", "solo"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert r.stderr.startswith("error: ") and "Traceback" not in r.stderr
    assert "5 prediction(s) missing" in r.stderr and "solo/00005.png" in r.stderr
    from click.testing import CliRunner

    from ivos_bench.cli import cli

    out = tmp_path / "out"
    res = CliRunner().invoke(cli, [*cmd[3:], "--allow-missing", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "frames scored: unsupervised" in res.stderr and "5 missing" in res.stderr
    assert "J&F-Mean" in res.stdout
    assert len(pd.read_parquet(out / "scores.parquet")) == 6
