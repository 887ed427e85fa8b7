"""evaluate_results and the CLI on a results folder (index and protocol plan stand-ins)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from evaluate_fakes import FakeEvaluation, FakeIndex, moving_square_masks
from PIL import Image

from ivos_bench.errors import IvosError
from ivos_bench.evaluate import evaluate_results, read_prediction
from ivos_bench.metrics import score_label_maps


@dataclass(frozen=True)
class FakeUnit:
    instance: str | None
    evaluations: tuple[FakeEvaluation, ...]


def _palette_png(path: Path, labels: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    im = Image.fromarray(labels.astype(np.uint8), mode="P")
    im.putpalette([0, 0, 0, 200, 0, 0, 0, 200, 0] + [255, 255, 255] * 253)
    im.save(path)


@pytest.fixture
def world(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[FakeIndex, Path]:
    """Three sequences (one with two objects), a results folder of shifted predictions and a
    plan that drops the first and last frame (as the DAVIS semi-supervised rule)."""
    rng = np.random.default_rng(0)
    data: dict[str, tuple[np.ndarray, dict[int, str | None]]] = {}
    data["bear"] = (moving_square_masks(7), {1: None})
    two = moving_square_masks(6)
    two[:, 14:22, 18:30] = 2
    data["dogs/jump"] = (two, {1: "dog1", 2: "dog2"})
    data["cows"] = (moving_square_masks(5, size=10), {1: None})
    idx = FakeIndex(data, path=tmp_path / "index")
    results = tmp_path / "results"
    for seq, (masks, _) in data.items():
        for i, gt in enumerate(masks):
            pred = np.roll(gt, int(rng.integers(-2, 3)), axis=int(rng.integers(0, 2)))
            if seq == "bear":
                pred = (pred > 0).astype(np.uint8) * 255  # binary 0/255 for one object
            _palette_png(results / seq / f"{i:05d}.png", pred)

    def plan(idx_: Any, protocol: str, selection: Any) -> list[FakeUnit]:
        units = []
        for seq in sorted(idx_.data):
            if selection.sequence and seq not in selection.sequence:
                continue
            n = len(idx_.data[seq][0])
            ids = tuple(idx_.data[seq][1])
            units.append(FakeUnit(None, (FakeEvaluation(seq, tuple(range(1, n - 1)), ids,
                                                        "val"),)))
        return units

    monkeypatch.setattr("ivos_bench.index.protocols.plan", plan)
    return idx, results


def test_scores_every_planned_frame_from_the_png_files(world: tuple[FakeIndex, Path]) -> None:
    idx, results = world
    res = evaluate_results(idx, results, "semi-supervised")
    df = res.per_frame()
    assert len(df) == 5 + 4 * 2 + 3  # first and last frame dropped
    for row in df.itertuples():
        gt = idx.mask(row.sequence_id, row.frame_index)
        pred = read_prediction(results / row.sequence_id / f"{row.name}.png")
        if row.sequence_id == "bear":
            pred = (pred == 255).astype(np.uint8)
        s = score_label_maps(gt, pred, [row.object_id])[0]
        assert (row.J, row.F) == (s.J, s.F)
    assert "after the first" in res.frame_rule
    assert res.global_table().loc[0, "Objects"] == 4


def test_same_numbers_for_any_worker_count_and_chunking(world: tuple[FakeIndex, Path],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    idx, results = world
    one = evaluate_results(idx, results, "semi-supervised", workers=1)
    two = evaluate_results(idx, results, "semi-supervised", workers=2)
    pd.testing.assert_frame_equal(one.per_frame(), two.per_frame())
    assert one.to_json() == two.to_json()
    import ivos_bench.evaluate.run as run_mod

    monkeypatch.setattr(run_mod, "CHUNK_FRAMES", 2)  # sequences split over several jobs
    three = evaluate_results(idx, results, "semi-supervised", workers=3)
    pd.testing.assert_frame_equal(one.per_frame(), three.per_frame())


def test_missing_predictions_fail_with_a_list_or_score_empty(
        world: tuple[FakeIndex, Path]) -> None:
    idx, results = world
    (results / "cows" / "00002.png").unlink()
    (results / "dogs" / "jump" / "00001.png").unlink()
    with pytest.raises(IvosError, match=r"2 prediction\(s\) missing(.|\n)*cows/00002\.png"
                                        r"(.|\n)*dogs/jump/00001\.png"):
        evaluate_results(idx, results, "semi-supervised")
    res = evaluate_results(idx, results, "semi-supervised", allow_missing=True)
    assert res.missing == ("cows/00002.png", "dogs/jump/00001.png")
    cows = res.per_frame().query("sequence_id == 'cows' and frame_index == 2")
    assert list(cows["J"]) == [0.0]


def test_size_mismatch_and_colour_png_name_the_file(world: tuple[FakeIndex, Path]) -> None:
    idx, results = world
    _palette_png(results / "cows" / "00002.png", np.zeros((10, 10), np.uint8))
    with pytest.raises(IvosError, match=r"cows/00002\.png.*10x10"):
        evaluate_results(idx, results, "semi-supervised")
    with pytest.raises(IvosError, match=r"cows/00002\.png.*10x10"):  # raised in a worker
        evaluate_results(idx, results, "semi-supervised", workers=2)
    Image.new("RGB", (32, 24)).save(results / "cows" / "00002.png")
    with pytest.raises(IvosError, match=r"cows/00002\.png.*RGB"):
        evaluate_results(idx, results, "semi-supervised")


def test_cli_prints_rule_and_table_and_writes_fresh_output(
        world: tuple[FakeIndex, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    idx, results = world
    import ivos_bench

    monkeypatch.setattr(ivos_bench, "open_index", lambda path: idx)
    from ivos_bench.cli.evaluate import evaluate

    (tmp_path / "index").mkdir()
    out = tmp_path / "out"
    args = [str(tmp_path / "index"), "--results", str(results), "--protocol", "semi-supervised",
            "--sequence", "bear", "--sequence", "cows", "-o", str(out)]
    r = CliRunner().invoke(evaluate, args)
    assert r.exit_code == 0, r.output
    assert "frames scored: semi-supervised" in r.output
    assert "J&F-Mean" in r.output
    g = pd.read_csv(out / "global_results.csv")
    assert g.loc[0, "Sequences"] == 2
    r = CliRunner().invoke(evaluate, args)
    assert r.exit_code != 0 and "not empty" in str(r.exception)
    r = CliRunner().invoke(evaluate, [*args, "--force", "--json"])
    assert r.exit_code == 0
    summary = json.loads(r.stdout)
    assert summary["global"][0]["Objects"] == 2
    # a zipped results folder is extracted safely and scored the same
    zpath = tmp_path / "sub.zip"
    with zipfile.ZipFile(zpath, "w") as zf:
        for p in sorted(results.rglob("*.png")):
            zf.write(p, p.relative_to(results).as_posix())
    r = CliRunner().invoke(evaluate, [str(tmp_path / "index"), "--submission", str(zpath),
                                      "--protocol", "semi-supervised", "--sequence", "bear",
                                      "--sequence", "cows", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["global"] == summary["global"]
