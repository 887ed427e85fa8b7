"""pack_submission / `ivos-bench submit` on real runs: completeness checks, deterministic
zips, and a round trip through extract_submission and the evaluator."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from ivos_run_world import build_world, copy_run, edit_run_json, make_run
from PIL import Image

from ivos_bench.cli import cli
from ivos_bench.errors import IvosError
from ivos_bench.evaluate import evaluate_results
from ivos_bench.masks import write_palette_png
from ivos_bench.submission import MANIFEST_NAME, extract_submission, pack_submission


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("subworld")
    index = build_world(base)
    return {"index": index, "run": make_run(index, base / "run", spec="motion"),
            "oracle": make_run(index, base / "oracle", spec="oracle")}


def predictions(run: Path) -> list[Path]:
    return sorted(p for p in (run / "predictions").rglob("*.png"))


def test_pack_round_trip_and_determinism(world: dict[str, Path], tmp_path: Path) -> None:
    summary = pack_submission(world["run"], tmp_path / "a.zip")
    assert summary.files == len(predictions(world["run"])) and summary.sequences >= 3
    pack_submission(world["run"], tmp_path / "b.zip")
    assert (tmp_path / "a.zip").read_bytes() == (tmp_path / "b.zip").read_bytes()
    with zipfile.ZipFile(tmp_path / "a.zip") as zf:
        names = zf.namelist()
    assert names[-1] == MANIFEST_NAME and "run.json" in names
    assert names[:-1] == sorted(names[:-1])
    results = extract_submission(tmp_path / "a.zip", tmp_path / "x", require_manifest=True)
    for src in predictions(world["run"]):
        rel = src.relative_to(world["run"] / "predictions")
        assert (results / rel).read_bytes() == src.read_bytes()
    # scoring the extracted submission gives the run's own numbers, except on task videos
    # where the merge of several taught instances' masks overlaps (docs/runs.md)
    scored = evaluate_results(world["index"], results, "hri")
    own = pd.read_parquet(world["run"] / "scores.parquet")
    merged = own.merge(scored.scores, on=["sequence_id", "frame_index", "object_id"])
    assert len(merged) == len(own)
    single = merged[~merged["sequence_id"].str.startswith("tasks/")]
    assert len(single) > 0
    assert np.allclose(single["J_x"], single["J_y"]) and np.allclose(single["F_x"], single["F_y"])


def test_missing_prediction_is_refused(world: dict[str, Path], tmp_path: Path) -> None:
    run = copy_run(world["run"], tmp_path / "run")
    victim = predictions(run)[3]
    victim.unlink()
    with pytest.raises(IvosError, match=r"1 scored frame\(s\) have no prediction") as err:
        pack_submission(run, tmp_path / "s.zip")
    assert victim.relative_to(run / "predictions").as_posix() in str(err.value)
    assert not (tmp_path / "s.zip").exists()


def _rewrite(path: Path, array: np.ndarray, mode: str = "P") -> None:
    if mode == "P":
        write_palette_png(path, array)
    else:
        Image.fromarray(array, mode=mode).save(path)


def test_wrong_size_values_and_colour_are_refused(world: dict[str, Path], tmp_path: Path) -> None:
    run = copy_run(world["run"], tmp_path / "size")
    victim = predictions(run)[0]
    h, w = np.array(Image.open(victim)).shape
    _rewrite(victim, np.zeros((h + 1, w), np.uint8))
    with pytest.raises(IvosError, match=f"prediction is {w}x{h + 1}, the frame is {w}x{h}"):
        pack_submission(run, tmp_path / "s.zip")
    run = copy_run(world["run"], tmp_path / "ids")
    victim = predictions(run)[0]
    bad = np.zeros((h, w), np.uint8)
    bad[0, 0] = 7
    _rewrite(victim, bad)
    with pytest.raises(IvosError, match=r"object id\(s\) \[7\]"):
        pack_submission(run, tmp_path / "s.zip")
    run = copy_run(world["run"], tmp_path / "rgb")
    victim = predictions(run)[0]
    _rewrite(victim, np.zeros((h, w, 3), np.uint8), mode="RGB")
    with pytest.raises(IvosError, match="not RGB"):
        pack_submission(run, tmp_path / "s.zip")


def test_binary_0_255_masks_are_accepted(world: dict[str, Path], tmp_path: Path) -> None:
    run = copy_run(world["run"], tmp_path / "binary")
    victim = next(p for p in predictions(run) if "scale" in p.as_posix())
    labels = np.array(Image.open(victim))
    _rewrite(victim, np.where(labels > 0, 255, 0).astype(np.uint8), mode="L")
    assert pack_submission(run, tmp_path / "s.zip").files == len(predictions(run))


def test_names_and_stray_files_must_match_the_index(world: dict[str, Path],
                                                    tmp_path: Path) -> None:
    run = copy_run(world["run"], tmp_path / "extra")
    extra = predictions(run)[0].with_name("999999.png")
    extra.write_bytes(predictions(run)[0].read_bytes())
    with pytest.raises(IvosError, match="not a frame of the index"):
        pack_submission(run, tmp_path / "s.zip")
    run = copy_run(world["run"], tmp_path / "stray")
    (run / "predictions" / "notes.txt").write_text("hello")
    with pytest.raises(IvosError, match=r"not a \.png prediction"):
        pack_submission(run, tmp_path / "s.zip")
    run = copy_run(world["run"], tmp_path / "link")
    (run / "predictions" / "teaching" / "evil.png").symlink_to("/etc/hostname")
    with pytest.raises(IvosError, match="symbolic link"):
        pack_submission(run, tmp_path / "s.zip")


def test_run_checks_apply(world: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(IvosError, match="oracle"):
        pack_submission(world["oracle"], tmp_path / "s.zip")
    run = copy_run(world["run"], tmp_path / "noindex")
    edit_run_json(run, dataset__index_path=str(tmp_path / "gone"))
    with pytest.raises(IvosError, match="give --index"):
        pack_submission(run, tmp_path / "s.zip")
    assert pack_submission(run, tmp_path / "s.zip", index=world["index"]).files > 0
    failed = copy_run(world["run"], tmp_path / "failed")
    edit_run_json(failed, status="failed")
    with pytest.raises(IvosError, match="not 'complete'"):
        pack_submission(failed, tmp_path / "f.zip")


def test_cli_submit(world: dict[str, Path], tmp_path: Path) -> None:
    runner = CliRunner()
    out = tmp_path / "sub.zip"
    result = runner.invoke(cli, ["submit", str(world["run"]), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "prediction(s)" in result.output and out.is_file()
    again = runner.invoke(cli, ["submit", str(world["run"]), "-o", str(out)])
    assert again.exit_code == 1 and "exists" in again.output
    forced = runner.invoke(cli, ["submit", str(world["run"]), "-o", str(out), "--force"])
    assert forced.exit_code == 0, forced.output
