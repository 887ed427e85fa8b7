"""``run_segmenter`` end to end on tiny real indexes: outputs, merge, failures, resume."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from harness_data import plugin

import ivos_bench
from ivos_bench import open_index
from ivos_bench.errors import IvosError
from ivos_bench.harness import run_segmenter
from ivos_bench.masks import read_label_png
from ivos_bench.version import git_commit

TASK = "Tasks/pouring/task1"


def files(run_dir: Path, sub: str = "predictions") -> dict[str, bytes]:
    root = run_dir / sub
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*.png"))}


def test_oracle_hri_run_dir_layout_scores_and_run_json(release_index: Path, tmp_path: Path
                                                       ) -> None:
    out = tmp_path / "run"
    result = run_segmenter(release_index, "oracle", "hri", out, progress=False)
    assert result.ok
    idx = open_index(release_index)
    # predictions: DAVIS results layout, scored frames only, ids of the index
    preds = files(out)
    assert sorted(preds) == sorted(f"{s}/{i:05d}.png" for s in ("Scale/bottle1", "Scale/mug1", TASK)
                                   for i in range(6))
    task = read_label_png(out / "predictions" / TASK / "00003.png")
    np.testing.assert_array_equal(task, idx.mask(TASK, 3))
    # per-frame scores: only evaluated sequences, never the teaching frames
    scores = pd.read_parquet(out / "scores.parquet")
    assert set(scores["sequence_id"]) == {"Scale/bottle1", "Scale/mug1", TASK}
    assert (scores["J"] == 1).all() and (scores["F"] == 1).all() and len(scores) == 24
    assert set(scores.loc[scores["sequence_id"] == TASK, "instance"]) == {"bottle1", "mug1"}
    assert list(result.per_split["Split"]) == ["all", "scale", "tasks"]
    assert (result.per_split["mIoU"] == 1).all()
    run = json.loads((out / "run.json").read_text())
    assert run == result.run
    assert run["schema"] == "ivos-bench-run" and run["status"] == "complete"
    assert run["segmenter"]["is_oracle"] and run["segmenter"]["class"] == "baselines.simple:Oracle"
    assert run["dataset"]["fingerprint"] == idx.info.fingerprint
    assert run["protocol"] == "hri" and run["selection"] == {}
    assert [u["id"] for u in run["units"]] == ["bottle1", "mug1"]
    assert all(u["status"] == "done" and u["timings"]["frames"] == 12 for u in run["units"])
    assert run["units"][0]["teach_frames"] == [0, 1]
    assert run["sequences"][TASK] == {"units": [0, 1], "status": "done", "frames": 6}
    assert run["summary"]["frames_scored"] == 24 and run["failures"] == []
    assert {"python", "platform", "cpu_count", "torch"} <= set(run["environment"])
    assert run["ivos_bench_version"] == ivos_bench.__version__
    assert run["ivos_bench_commit"] == git_commit()  # this checkout's commit, or None
    assert not list(out.glob("units/*/staging"))  # merge inputs dropped once complete


@pytest.mark.parametrize(("levels", "expected"), [
    ({"bottle1": "0.6", "mug1": "0.9"}, 2),  # highest probability wins
    ({"bottle1": "0.7", "mug1": "0.7"}, 1),  # tie -> lower object id
    ({"bottle1": "0.6", "mug1": "0.4"}, 1),  # mug is not foreground at all
])
def test_merge_rule_and_scores_before_merge(release_index: Path, tmp_path: Path,
                                            levels: dict[str, str], expected: int) -> None:
    result = run_segmenter(release_index, plugin("ByInstance"), "hri", tmp_path / "run",
                           params=levels, progress=False, save_probabilities=True)
    assert result.ok
    merged = read_label_png(tmp_path / "run" / "predictions" / TASK / "00000.png")
    assert (merged == expected).all()
    prob = read_label_png(tmp_path / "run" / "probabilities" / TASK / "2" / "00000.png")
    # ByInstance returns float32: q = round(255 p) of the float32 value, in float64
    expected_q = np.rint(255 * np.float64(np.float32(levels["mug1"])))
    assert (prob == expected_q).all()
    # each instance is scored on its own prediction, whatever the merge kept
    bottle = result.scores[(result.scores["sequence_id"] == TASK)
                           & (result.scores["object_id"] == 1)]
    assert len(bottle) == 6 and (bottle["J"] > 0).all()


def test_failing_unit_is_recorded_run_goes_on_and_resume_reruns_it(release_index: Path,
                                                                   tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = run_segmenter(release_index, plugin("FailOnMug"), "hri", out, progress=False)
    assert not result.ok and [f["unit"] for f in result.failures] == ["mug1"]
    run = result.run
    assert run["status"] == "failed"
    assert run["units"][1]["error"]["message"] == "boom in mug1"
    assert "RuntimeError: boom in mug1" in run["units"][1]["error"]["traceback"]
    assert run["sequences"][TASK]["status"] == "partial"
    # the task video holds bottle1's prediction only (a failed unit contributes nothing)
    task = read_label_png(out / "predictions" / TASK / "00000.png")
    assert set(np.unique(task)) == {1}
    assert set(result.scores["instance"]) == {"bottle1"}
    assert not (out / "predictions" / "Scale" / "mug1").exists()
    # resume reruns the failed unit only (and it fails again, deterministically)
    again = run_segmenter(release_index, plugin("FailOnMug"), "hri", out, resume=True,
                          progress=False)
    assert [f["unit"] for f in again.failures] == ["mug1"]
    assert again.run["units"][0]["timings"] == run["units"][0]["timings"]


def test_interrupt_keeps_finished_units_and_resume_finishes(release_index: Path, tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    marker = tmp_path / "interrupt"
    marker.write_text("")
    monkeypatch.setenv("IVOS_TEST_INTERRUPT", str(marker))
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_segmenter(release_index, plugin("InterruptOnMug"), "hri", out, progress=False)
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "interrupted"
    assert [u["status"] for u in run["units"]] == ["done", "pending"]
    assert sorted(files(out)) == [f"Scale/bottle1/{i:05d}.png" for i in range(6)]
    with pytest.raises(IvosError, match="exists and is not empty: use --resume"):
        run_segmenter(release_index, plugin("InterruptOnMug"), "hri", out, progress=False)
    marker.unlink()
    done = run_segmenter(release_index, plugin("InterruptOnMug"), "hri", out, resume=True,
                         progress=False)
    fresh = run_segmenter(release_index, plugin("InterruptOnMug"), "hri", tmp_path / "fresh",
                          progress=False)
    assert done.ok and done.run["status"] == "complete"
    assert files(out) == files(tmp_path / "fresh")
    pd.testing.assert_frame_equal(done.scores, fresh.scores)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "scores.parquet"), fresh.scores)


def test_a_unit_being_published_when_the_next_is_interrupted_is_kept(
        release_index: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Units are published (files, scores, run.json) on a helper thread while the next one
    runs: an interruption meanwhile waits for the publication, and a publishing error is
    raised, not lost."""
    import threading
    import time

    from ivos_bench.harness.run_state import RunState

    marker = tmp_path / "interrupt"
    marker.write_text("")
    monkeypatch.setenv("IVOS_TEST_INTERRUPT", str(marker))
    original = RunState._accept
    threads: list[str] = []

    def slow_accept(self: RunState, result: object) -> None:
        threads.append(threading.current_thread().name)
        time.sleep(0.5)  # still publishing bottle1 when mug1 interrupts
        original(self, result)  # type: ignore[arg-type]

    monkeypatch.setattr(RunState, "_accept", slow_accept)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_segmenter(release_index, plugin("InterruptOnMug"), "hri", out, progress=False)
    assert threads and all(t.startswith("ivos-publish") for t in threads)
    run = json.loads((out / "run.json").read_text())
    assert [u["status"] for u in run["units"]] == ["done", "pending"]
    assert sorted(files(out)) == [f"Scale/bottle1/{i:05d}.png" for i in range(6)]
    assert len(pd.read_parquet(out / "scores.parquet"))

    def failing_accept(self: RunState, result: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(RunState, "_accept", failing_accept)
    marker.unlink()
    with pytest.raises(OSError, match="No space left"):
        run_segmenter(release_index, plugin("InterruptOnMug"), "hri", tmp_path / "full",
                      progress=False)


def test_resume_refuses_a_different_run(release_index: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    run_segmenter(release_index, plugin("ByInstance"), "hri", out, progress=False,
                  selection={"instance": "bottle1"})
    cases = [
        ({"spec": "all-foreground"}, "segmenter.class differs"),
        ({"params": {"mug1": "0.1"}}, "segmenter.params differs"),
        ({"seed": 3}, "seed differs"),
        ({"selection": {}}, "selection differs"),
    ]
    for change, message in cases:
        kwargs = {"spec": plugin("ByInstance"), "params": None, "seed": 0,
                  "selection": {"instance": "bottle1"}, **change}
        with pytest.raises(IvosError, match=message):
            run_segmenter(release_index, kwargs.pop("spec"), "hri", out, resume=True,
                          progress=False, **kwargs)


def test_force_replaces_a_run_but_never_a_foreign_folder(release_index: Path, tmp_path: Path
                                                         ) -> None:
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("precious")
    with pytest.raises(IvosError, match="refusing to delete a non-empty folder"):
        run_segmenter(release_index, "all-foreground", "hri", foreign, force=True,
                      progress=False)
    assert (foreign / "thesis.tex").read_text() == "precious"
    out = tmp_path / "run"
    run_segmenter(release_index, "oracle", "hri", out, progress=False)
    run_segmenter(release_index, "all-foreground", "hri", out, force=True, progress=False,
                  selection={"instance": "mug1"})
    run = json.loads((out / "run.json").read_text())
    assert run["segmenter"]["name"] == "all-foreground"
    assert sorted({k.split("/")[1] for k in files(out)}) == ["mug1", "pouring"]


def test_protocol_checks(release_index: Path, tmp_path: Path) -> None:
    with pytest.raises(IvosError, match=r"does not support the hri protocol \(it supports: "
                                        r"semi-supervised\)"):
        run_segmenter(release_index, plugin("MaskEcho"), "hri", tmp_path / "a", progress=False)
    with pytest.raises(IvosError, match="unknown protocol 'zero-shot'"):
        run_segmenter(release_index, "oracle", "zero-shot", tmp_path / "b", progress=False)
    with pytest.raises(IvosError, match="nothing to run on selection instance=nobody"):
        run_segmenter(release_index, "oracle", "hri", tmp_path / "c", progress=False,
                      selection={"instance": "nobody"})
    assert not (tmp_path / "a").exists() and not (tmp_path / "c").exists()


def test_semi_supervised_teaches_each_object_with_its_first_mask(davis_index: Path,
                                                                 tmp_path: Path) -> None:
    result = run_segmenter(davis_index, plugin("MaskEcho"), "semi-supervised",
                           tmp_path / "run", progress=False)
    assert result.ok
    # one unit per plan unit; the two-object video is taught once per object
    assert [u["id"] for u in result.run["units"]] == ["blobs", "single"]
    assert result.run["sequences"]["blobs"] == {"units": [0], "status": "done", "frames": 4}
    scores = result.scores
    assert sorted(set(scores["frame_index"])) == [1, 2, 3, 4]  # first given, last skipped
    # a 10x12 box that moved i px: J = 10 * (12 - i) / (10 * (12 + i))
    for i in (1, 2, 3, 4):
        rows = scores[scores["frame_index"] == i]
        np.testing.assert_allclose(rows["J"], (12 - i) / (12 + i))
    labels = read_label_png(tmp_path / "run" / "predictions" / "blobs" / "00001.png")
    assert set(np.unique(labels)) == {0, 1, 2}


def test_unsupervised_motion_finds_the_moving_object(davis_index: Path, tmp_path: Path) -> None:
    result = run_segmenter(davis_index, "motion", "unsupervised", tmp_path / "run",
                           progress=False, selection={"sequence": "single"})
    assert result.ok
    scores = result.scores
    assert list(scores["frame_index"]) == [0, 1, 2, 3, 4, 5]
    assert scores["J"].mean() > 0.3
    floor = run_segmenter(davis_index, "all-foreground", "unsupervised", tmp_path / "floor",
                          progress=False, selection={"sequence": "single"})
    assert scores["J"].mean() > 3 * floor.scores["J"].mean()


def test_pseudo_labels_and_probabilities_are_written(release_index: Path, tmp_path: Path
                                                      ) -> None:
    out = tmp_path / "run"
    result = run_segmenter(release_index, plugin("Pseudo"), "hri", out, progress=False,
                           save_pseudo_labels=True, save_probabilities=True,
                           selection={"instance": "bottle1"})
    assert result.ok and result.run["options"]["save_pseudo_labels"]
    assert sorted(files(out, "pseudo_labels")) == ["bottle1/00000.png", "bottle1/00001.png"]
    pl = read_label_png(out / "pseudo_labels" / "bottle1" / "00001.png")
    assert pl.shape == (40, 56) and pl[0, 0] == 1 and pl[0, 30] == 0 and pl[0, -1] == 255
    probs = files(out, "probabilities")
    assert sorted(probs) == sorted([f"Scale/bottle1/1/{i:05d}.png" for i in range(6)]
                                   + [f"{TASK}/1/{i:05d}.png" for i in range(6)])


def test_workers_give_byte_identical_results(release_index: Path, tmp_path: Path) -> None:
    one = run_segmenter(release_index, plugin("SeededNoise"), "hri", tmp_path / "one",
                        progress=False, save_probabilities=True, seed=7)
    two = run_segmenter(release_index, plugin("SeededNoise"), "hri", tmp_path / "two",
                        progress=False, save_probabilities=True, seed=7, workers=2)
    assert one.ok and two.ok
    assert {u["worker"] for u in two.run["units"]} != {u["worker"] for u in one.run["units"]}
    assert files(tmp_path / "one") == files(tmp_path / "two")
    assert files(tmp_path / "one", "probabilities") == files(tmp_path / "two", "probabilities")
    pd.testing.assert_frame_equal(one.scores, two.scores)
    run_segmenter(release_index, plugin("SeededNoise"), "hri", tmp_path / "other",
                  progress=False, seed=8)
    assert files(tmp_path / "other") != files(tmp_path / "one")


def test_custom_units_replace_the_plan(release_index: Path, tmp_path: Path) -> None:
    from ivos_bench.index.protocols import Evaluation, TeachUnit

    unit = TeachUnit("mug1", "Scale/mug1", (0,), False,
                     [Evaluation("Scale/mug1", (3, 5), (1,), "scale")])
    result = run_segmenter(release_index, "oracle", "hri", tmp_path / "run", units=[unit],
                           progress=False)
    assert result.ok and result.run["units"][0]["teach_frames"] == [0]
    assert list(result.scores["frame_index"]) == [3, 5]
    assert sorted(files(tmp_path / "run")) == ["Scale/mug1/00003.png", "Scale/mug1/00005.png"]


def test_a_scored_teaching_frame_is_read_once_and_given_as_read(davis_index: Path,
                                                                 tmp_path: Path) -> None:
    idx = open_index(davis_index)
    reads: list[tuple[str, int]] = []
    real = idx.image

    def counted(seq: str, frame: int | str) -> np.ndarray:
        reads.append((seq, int(frame)))
        return real(seq, frame)

    idx.image = counted  # type: ignore[method-assign]
    plain = run_segmenter(idx, plugin("RedChannel"), "unsupervised", tmp_path / "plain",
                          progress=False)
    # unsupervised teaches on frames 0 and 1 and scores them too: each frame read once
    assert len(reads) == len(set(reads)) == plain.run["units"][0]["evaluations"][0][
        "frames"] * len(plain.run["units"])
    wiped = run_segmenter(idx, plugin("RedChannelWipesTeaching"), "unsupervised",
                          tmp_path / "wiped", progress=False)
    assert files(tmp_path / "wiped") == files(tmp_path / "plain")  # not the wiped pixels
    assert wiped.scores["J"].tolist() == plain.scores["J"].tolist()


def test_run_json_counts_predictions_as_path_suffix_does(tmp_path: Path) -> None:
    """The frames of a sequence in run.json: the entries of its prediction folder whose
    ``Path.suffix`` is ``.png`` (counted from the names, without a Path each)."""
    from ivos_bench.harness.run_state import _count_png

    folder = tmp_path / "predictions" / "seq"
    folder.mkdir(parents=True)
    for name in ("00000.png", "00001.png", ".png", "..png", ".00002.png.77.tmp", "a.PNG",
                 "b.jpg", "png", "c.png.bak"):
        (folder / name).write_bytes(b"")
    (folder / "sub.png").mkdir()
    want = sum(1 for p in folder.iterdir() if p.suffix == ".png")
    assert _count_png(str(folder)) == want == 4
    assert _count_png(str(tmp_path / "missing")) == 0
    assert _count_png(str(folder / "00000.png")) == 0  # a file, not a folder
