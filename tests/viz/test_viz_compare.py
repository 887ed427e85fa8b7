"""Two runs compared: the pure functions against plain loops, the entities of a recording
read back, the blueprint's comparison row, and what ``ivos-bench view`` prints."""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import rerun as rr
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from viz_fixtures import TASK, TEACH, World, blob, blueprint_views, read_rrd

from ivos_bench import cli
from ivos_bench.errors import IvosError
from ivos_bench.masks import read_label_png
from ivos_bench.viz import classes as C
from ivos_bench.viz import load_run, log_sequence, make_blueprint, write_recording
from ivos_bench.viz.compare import (
    CompareSummary,
    TopFrame,
    compare_scores,
    disagreement_map,
    format_summaries,
    run_pairs,
    summarize,
    summary_markdown,
    top_differences,
)

A, B = "motadapt-run", "other-run"
K = "/" + TASK
PAIR = f"{K}/compare/motadapt-run\\ vs\\ other-run"

# ---------------------------------------------------------------- pure functions

_J = st.sampled_from([i / 8 for i in range(9)] + [math.nan])  # exact sums; NaN sometimes
_ROWS = st.dictionaries(st.tuples(st.integers(0, 7), st.integers(1, 3)), _J, max_size=20)


def _table(rows: dict[tuple[int, int], float], instance: str | None = None) -> pd.DataFrame:
    items = sorted(rows.items())
    return pd.DataFrame({"sequence_id": "s", "frame_index": [f for (f, _), _ in items],
                         "object_id": [o for (_, o), _ in items],
                         "instance": [instance if o == 1 else None for (_, o), _ in items],
                         "J": [j for _, j in items], "F": 0.0})


def _mean(values: list[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return sum(finite) / len(finite) if finite else math.nan


def _reference(a: dict[tuple[int, int], float], b: dict[tuple[int, int], float],
               k: int) -> dict[str, Any]:
    """The comparison written as plain loops."""
    per_object = []
    for key in sorted(a):
        if key in b:
            per_object.append((key[0], key[1], a[key], b[key], a[key] - b[key]))
    by_frame: dict[int, list[tuple[float, float, float]]] = {}
    for f, _, ja, jb, dj in per_object:
        by_frame.setdefault(f, []).append((ja, jb, dj))
    frames = {f: tuple(_mean([v[i] for v in vals]) for i in range(3))
              for f, vals in sorted(by_frame.items())}
    finite = [(f, v) for f, v in frames.items() if not math.isnan(v[2])]
    ranked = sorted(finite, key=lambda fv: (-abs(fv[1][2]), fv[0]))[:k]
    fa, fb = {f for f, _ in a}, {f for f, _ in b}
    return dict(per_object=per_object, frames=frames, top=[f for f, _ in ranked],
                only_a=sorted(fa - fb), only_b=sorted(fb - fa),
                a_better=sum(1 for _, v in finite if v[2] > 1e-9),
                b_better=sum(1 for _, v in finite if v[2] < -1e-9),
                equal=sum(1 for _, v in finite if abs(v[2]) <= 1e-9),
                unmatched_a=sum(1 for key in a if key not in b),
                unmatched_b=sum(1 for key in b if key not in a))


def _same(x: float, y: float) -> bool:
    return (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, abs=1e-12)


@settings(max_examples=150, deadline=None)
@given(a=_ROWS, b=_ROWS, k=st.integers(0, 10))
def test_comparison_matches_a_plain_loop(a: dict, b: dict, k: int) -> None:
    ref = _reference(a, b, k)
    got = compare_scores(_table(a, "bottle2"), _table(b), "A", "B")
    rows = list(got.objects[["frame_index", "object_id", "J_A", "J_B", "dJ"]]
                .itertuples(index=False, name=None))
    assert [r[:2] for r in rows] == [r[:2] for r in ref["per_object"]]
    assert all(_same(x, y) for r, s in zip(rows, ref["per_object"], strict=True)
               for x, y in zip(r[2:], s[2:], strict=True))
    assert got.objects["label"].tolist() == [
        "bottle2" if o == 1 else f"object{o}" for _, o, *_ in ref["per_object"]]
    assert got.frames["frame_index"].tolist() == list(ref["frames"])
    for (ja, jb, dj), want in zip(got.frames[["J_A", "J_B", "dJ"]].itertuples(index=False),
                                  ref["frames"].values(), strict=True):
        assert _same(ja, want[0]) and _same(jb, want[1]) and _same(dj, want[2])
    assert list(got.only_a) == ref["only_a"] and list(got.only_b) == ref["only_b"]
    assert (got.unmatched_a, got.unmatched_b) == (ref["unmatched_a"], ref["unmatched_b"])
    top = top_differences(got.frames, k)
    assert [t.frame_index for t in top] == ref["top"]
    assert all(_same(t.dJ, ref["frames"][t.frame_index][2]) for t in top)
    s = summarize("s", got, k)
    assert (s.frames_compared, s.a_better, s.b_better, s.equal) == (
        len(ref["frames"]), ref["a_better"], ref["b_better"], ref["equal"])
    assert [t.frame_index for t in s.top] == ref["top"]
    assert _same(s.mean_dJ, _mean([v[2] for v in ref["frames"].values()]))
    assert (s.only_a, s.only_b) == (tuple(ref["only_a"]), tuple(ref["only_b"]))


@settings(max_examples=50, deadline=None)
@given(a=_ROWS, b=_ROWS)
def test_swapping_the_runs_negates_dj_and_swaps_the_counts(a: dict, b: dict) -> None:
    ab = summarize("s", compare_scores(_table(a), _table(b), "A", "B"))
    ba = summarize("s", compare_scores(_table(b), _table(a), "B", "A"))
    assert (ab.a_better, ab.b_better, ab.equal) == (ba.b_better, ba.a_better, ba.equal)
    assert (ab.only_a, ab.only_b) == (ba.only_b, ba.only_a)
    assert _same(ab.mean_dJ, -ba.mean_dJ)
    assert [t.frame_index for t in ab.top] == [t.frame_index for t in ba.top]


def test_ties_go_to_the_earlier_frame_and_nan_frames_are_left_out() -> None:
    frames = pd.DataFrame({"frame_index": [0, 1, 2, 3, 4], "J_A": [0.5, 0.2, 0.9, 0.0, 1.0],
                           "J_B": [0.5, 0.6, 0.5, math.nan, 0.9],
                           "dJ": [0.0, -0.4, 0.4, math.nan, 0.1]})
    top = top_differences(frames, 3)
    assert [(t.frame_index, t.better) for t in top] == [(1, "B"), (2, "A"), (4, "A")]
    assert [t.frame_index for t in top_differences(frames, 10)] == [1, 2, 4, 0]
    assert top_differences(frames, 0) == [] and top_differences(frames.iloc[0:0]) == []
    assert TopFrame(0, 0.5, 0.5, 1e-10).better == "equal"


def test_a_run_scoring_a_frame_object_twice_is_an_error() -> None:
    twice = _table({(1, 1): 0.5})
    twice = pd.concat([twice, twice])
    with pytest.raises(IvosError, match="run 'B' scores frame 1 object 1 more than once"):
        compare_scores(_table({(1, 1): 0.5}), twice, "A", "B")
    with pytest.raises(IvosError, match="lack column"):
        compare_scores(_table({}).drop(columns="J"), _table({}))


def test_pairs_compare_each_later_run_with_the_first() -> None:
    assert run_pairs(["a"]) == [] and run_pairs([]) == []
    assert run_pairs(["a", "b"]) == [("a", "b")]
    assert run_pairs(["a", "b", "c"]) == [("a", "b"), ("a", "c")]


def test_disagreement_marks_where_only_one_run_predicts_foreground() -> None:
    a = np.array([[0, 1, 2, 0], [255, 0, 1, 1]], np.uint8)
    b = np.array([[0, 0, 2, 1], [0, 0, 0, 2]], np.uint8)
    assert disagreement_map(a, b, 7, 8).tolist() == [[0, 7, 0, 8], [7, 0, 7, 0]]
    with pytest.raises(IvosError, match="cannot be compared"):
        disagreement_map(a, b[:, :2], 7, 8)
    assert C.ONLY_A == 7 and C.ONLY_B == 8
    labels = {c.id: c.label for c in C.class_table()}
    assert (labels[C.ONLY_A], labels[C.ONLY_B]) == ("only run A", "only run B")


def _summary(seq: str, tops: list[tuple[int, float]], run_b: str = "b") -> CompareSummary:
    top = tuple(TopFrame(f, 0.5 + d / 2, 0.5 - d / 2, d)
                for f, d in sorted(tops, key=lambda t: (-abs(t[1]), t[0])))
    return CompareSummary(seq, "a", run_b, len(tops), sum(d for _, d in tops) / len(tops),
                          sum(d > 0 for _, d in tops), sum(d < 0 for _, d in tops), 0,
                          (9,), (), top)


def test_terminal_lines_rank_frames_over_all_sequences() -> None:
    lines = format_summaries([_summary("s1", [(3, 0.25), (1, -0.5)]),
                              _summary("s2", [(0, 0.5), (7, 0.125), (5, 0.0625)]),
                              _summary("s1", [(2, 0.75)], run_b="c")], k=3)
    assert lines[0] == ("a (A) vs b (B): 2 sequence(s), 5 frame(s) compared, "
                        "mean dJ = J_A - J_B +0.0875")  # over the frames, not the sequences
    assert lines[1] == ("  A better on 4, B better on 1, equal on 0; scored by A only 2, "
                        "by B only 0 frame(s)")
    rows = [line.split() for line in lines[3:6]]
    assert [(r[0], r[1], r[4], r[5]) for r in rows] == [
        ("s1", "1", "-0.5000", "B"), ("s2", "0", "+0.5000", "A"), ("s1", "3", "+0.2500", "A")]
    assert lines[6].startswith("a (A) vs c (B): 1 sequence(s)")
    assert format_summaries([]) == []


def test_markdown_names_the_runs_and_the_top_frames() -> None:
    text = summary_markdown(_summary("s1", [(3, 0.25), (1, -0.5)]))
    assert "A = **a** (the first `--run`), B = **b**" in text
    assert "| 2 | -0.1250 | 1 | 1 | 0 |" in text  # frames, mean dJ, A better, B better, equal
    assert "Frames scored by A only (1): 9" in text
    assert text.index("| 1 | 0.2500 | 0.7500 | -0.5000 | B (b) |") < \
        text.index("| 3 | 0.6250 | 0.3750 | +0.2500 | A (a) |")


# ---------------------------------------------------------------- a recording of two runs

A_SCORES = {(0, 1): 0.7, (1, 1): 0.5, (1, 2): 0.9, (2, 1): 0.6, (2, 2): 0.2}
B_SCORES = {(1, 1): 0.8, (1, 2): 0.9, (2, 1): 0.1, (2, 2): 0.3, (3, 1): 0.4, (3, 2): 0.4}


def _write_scores(run_dir: Path, rows: dict[tuple[int, int], float]) -> pd.DataFrame:
    df = pd.DataFrame([dict(sequence_id=TASK, split="tasks", frame_index=f, name=f"{f:06d}",
                            object_id=o, instance="bottle3" if o == 1 else None, J=j, F=j / 2)
                       for (f, o), j in sorted(rows.items(), key=lambda x: (x[0][1], x[0][0]))])
    df.to_parquet(run_dir / "scores.parquet")
    return df


def _disk_png(path: Path, cx: int, cy: int, r: int) -> None:
    yy, xx = np.mgrid[0:24, 0:32]
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray((((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r) * 1).astype(np.uint8),
                    mode="L").save(path)


@pytest.fixture()
def two_runs(world: World, tmp_path: Path) -> tuple[World, Path, Path]:
    """The fixture run (A) and a copy of it (B) with other scores and predictions:
    A scores task frames 0-2, B frames 1-3 (objects 1 and 2); both predict frames 1, 2,
    B also frame 3."""
    other = tmp_path / B
    shutil.copytree(world.run_dir, other)
    _write_scores(world.run_dir, A_SCORES)
    _write_scores(other, B_SCORES)
    for i in (1, 2, 3):
        _disk_png(other / "predictions" / TASK / f"{i:06d}.png", 15, 12, 5)
    return world, world.run_dir, other


def _per_frame_dj() -> dict[int, float]:
    """dJ per frame from the two score tables, with pandas."""
    a = pd.Series(A_SCORES).rename_axis(["f", "o"])
    b = pd.Series(B_SCORES).rename_axis(["f", "o"])
    both = pd.concat([a, b], axis=1, join="inner", keys=["a", "b"])
    return (both["a"] - both["b"]).groupby(level="f").mean().to_dict()


def test_recording_holds_dj_summary_and_disagreement(two_runs: tuple, tmp_path: Path) -> None:
    world, run_a, run_b = two_runs
    out = write_recording(world.index, tmp_path / "cmp.rrd", None, [run_a, run_b])
    ents = read_rrd(out)[0]
    dj = ents[f"{PAIR}/dJ"]
    want = _per_frame_dj()
    assert dj.frames_with("Scalars:scalars") == sorted(want) == [1, 2]
    assert [v[0] for v in dj.values("Scalars:scalars")] == pytest.approx(
        [want[f] for f in sorted(want)])
    assert sorted(t for t in dj.time_ns if t is not None) == [
        round((2.0 + f / 5.0) * 1e9) for f in (1, 2)]
    for label, oid in (("bottle3", 1), ("object2", 2)):
        rows = ents[f"{PAIR}/dJ/{label}"]
        frames = sorted(f for f, o in A_SCORES if o == oid and (f, o) in B_SCORES)
        assert rows.frames_with("Scalars:scalars") == frames
        assert [v[0] for v in rows.values("Scalars:scalars")] == pytest.approx(
            [A_SCORES[(f, oid)] - B_SCORES[(f, oid)] for f in frames])
    text = ents[f"{PAIR}/summary"]
    assert text.static == 1
    doc = text.values("TextDocument:text")[0][0]
    top = max(want, key=lambda f: abs(want[f]))
    assert top == 2
    top_row = f"| {top} | 0.4000 | 0.2000 | +0.2000 | A ({A}) |"
    assert doc.index("| frame | J_A |") < doc.index(top_row) < doc.index(
        f"| 1 | 0.7000 | 0.8500 | -0.1500 | B ({B}) |")
    assert "Frames scored by A only (1): 0" in doc and "Frames scored by B only (1): 3" in doc
    dis = ents[f"{PAIR}/disagreement"]
    assert dis.frames_with("SegmentationImage:buffer") == [1, 2]  # frames both predicted
    maps = dis.values("SegmentationImage:buffer")
    for f, value in zip((1, 2), maps, strict=True):
        pa = read_label_png(run_a / "predictions" / TASK / f"{f:06d}.png")
        pb = read_label_png(run_b / "predictions" / TASK / f"{f:06d}.png")
        got = np.frombuffer(blob(value), np.uint16).reshape(24, 32)
        assert np.array_equal(got == C.ONLY_A, (pa != 0) & (pb == 0))
        assert np.array_equal(got == C.ONLY_B, (pb != 0) & (pa == 0))
        assert np.array_equal(got == 0, (pa != 0) == (pb != 0))
        assert (got == C.ONLY_A).any() and (got == C.ONLY_B).any()
    assert not any("/compare" in k for k in ents if k.startswith("/" + TEACH))


def test_predictions_of_other_sizes_are_a_located_error(two_runs: tuple,
                                                         tmp_path: Path) -> None:
    world, run_a, run_b = two_runs
    Image.fromarray(np.zeros((5, 5), np.uint8), mode="L").save(
        run_b / "predictions" / TASK / "000002.png")
    with pytest.raises(IvosError, match=r"000002\.png: predictions of shapes .* cannot be "
                                        r"compared \(the prediction of other-run is"):
        write_recording(world.index, tmp_path / "bad.rrd", None, [run_a, run_b])
    assert not (tmp_path / "bad.rrd").exists()


def test_one_run_logs_no_comparison(world: World, tmp_path: Path) -> None:
    out = write_recording(world.index, tmp_path / "one.rrd", None, [world.run_dir])
    assert not any("/compare" in k for k in read_rrd(out)[0])


def test_one_object_compared_has_only_the_frame_series(two_runs: tuple,
                                                       tmp_path: Path) -> None:
    world, run_a, run_b = two_runs
    _write_scores(run_a, {k: v for k, v in A_SCORES.items() if k[1] == 1})
    out = write_recording(world.index, tmp_path / "o.rrd", None, [run_a, run_b])
    ents = read_rrd(out)[0]
    assert sorted(k for k in ents if k.startswith(f"{PAIR}/dJ")) == [f"{PAIR}/dJ"]
    assert [v[0] for v in ents[f"{PAIR}/dJ"].values("Scalars:scalars")] == pytest.approx(
        [0.5 - 0.8, 0.6 - 0.1])


def _views(path: Path) -> set[tuple[str, str]]:
    return blueprint_views(path)


def test_blueprint_has_a_comparison_row_only_with_two_runs(two_runs: tuple,
                                                            tmp_path: Path) -> None:
    world, run_a, run_b = two_runs
    rec = rr.RecordingStream("t", recording_id="t", send_properties=False)
    rec.save(tmp_path / "bp.rrd")
    runs = [load_run(run_a), load_run(run_b)]
    two = log_sequence(rec, world.index, TASK, runs)
    one = log_sequence(rec, world.index, TASK, runs[:1])
    teach = log_sequence(rec, world.index, TEACH, runs)
    rec.disconnect()
    assert [(c.run_a, c.run_b, c.objects, c.disagreement) for c in two.comparisons] == [
        (A, B, ("bottle3", "object2"), True)]
    assert two.comparisons[0].summary.top[0].frame_index == 2
    assert one.comparisons == [] and teach.comparisons == []
    root: Any = make_blueprint([two]).root_container
    _, scores, compare, robot = root.contents  # below the J/F/IoU row, above the robot's
    assert [str(v.name) for v in scores.contents] == ["J", "F", "IoU"]
    assert len(robot.contents) == 4  # the arm in 3D, position, velocity, acceleration
    assert [str(v.name) for v in compare.contents] == [
        f"J difference ({A} − {B})", f"{A} vs {B}: summary", f"{A} vs {B}: disagreement"]
    assert [type(v).__name__ for v in compare.contents] == [
        "TimeSeriesView", "TextDocumentView", "Spatial2DView"]
    assert len(make_blueprint([one]).root_container.contents) == 3
    assert len(make_blueprint([teach]).root_container.contents) == 1  # no scores there
    both = write_recording(world.index, tmp_path / "two.rrd", None, [run_a, run_b])
    single = write_recording(world.index, tmp_path / "one.rrd", None, [run_a])
    wanted = {("TimeSeries", f"J difference ({A} − {B})"),
              ("TextDocument", f"{A} vs {B}: summary"), ("2D", f"{A} vs {B}: disagreement")}
    assert wanted <= _views(both)
    assert not {n for _, n in _views(single) if "difference" in n or " vs " in n}


# ---------------------------------------------------------------- the command line

def _view(world: World, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
          capsys: pytest.CaptureFixture[str], *runs: Path) -> str:
    import ivos_bench

    monkeypatch.setattr(ivos_bench, "open_index", lambda path: world.index)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "idx").mkdir(exist_ok=True)
    args = ["view", "idx", "--save", "v.rrd"]
    for r in runs:
        args += ["--run", str(r)]
    with pytest.raises(SystemExit) as exc:
        cli.main(args)
    assert exc.value.code == 0
    return capsys.readouterr().out


def test_cli_prints_the_comparison(two_runs: tuple, tmp_path: Path,
                                   monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    world, run_a, run_b = two_runs
    out = _view(world, tmp_path, monkeypatch, capsys, run_a, run_b).splitlines()
    assert out[0].startswith("wrote v.rrd (")
    assert out[1] == (f"{A} (A) vs {B} (B): 1 sequence(s), 2 frame(s) compared, "
                      "mean dJ = J_A - J_B +0.0250")
    assert out[2] == ("  A better on 1, B better on 1, equal on 0; scored by A only 1, "
                      "by B only 1 frame(s)")
    assert out[3].split() == ["sequence", "frame", "J_A", "J_B", "dJ", "better"]
    assert [line.split() for line in out[4:]] == [
        [TASK, "2", "0.400", "0.200", "+0.2000", "A"],
        [TASK, "1", "0.700", "0.850", "-0.1500", "B"]]


def test_cli_with_one_run_prints_only_what_it_wrote(world: World, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = _view(world, tmp_path, monkeypatch, capsys, world.run_dir)
    assert out.count("\n") == 1 and out.startswith("wrote v.rrd (")


def test_cli_compares_each_later_run_with_the_first(two_runs: tuple, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    world, run_a, run_b = two_runs
    third = tmp_path / "third-run"
    shutil.copytree(run_a, third)
    out = _view(world, tmp_path, monkeypatch, capsys, run_a, run_b, third)
    heads = [line for line in out.splitlines() if " vs " in line]
    assert [h.split(":")[0] for h in heads] == [f"{A} (A) vs {B} (B)",
                                                f"{A} (A) vs third-run (B)"]
    assert "mean dJ = J_A - J_B +0.0000" in heads[1]
    assert "A better on 0, B better on 0, equal on 3" in out


def test_cli_says_so_when_no_sequence_is_scored_by_both(two_runs: tuple, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    world, run_a, run_b = two_runs
    (run_b / "scores.parquet").unlink()
    out = _view(world, tmp_path, monkeypatch, capsys, run_a, run_b).splitlines()
    assert out[1:] == ["compared runs: no sequence is scored by the first run and another"]


@pytest.fixture(scope="module")
def harness_runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny synthetic world, its index, and two hri runs: oracle and all-foreground."""
    d = tmp_path_factory.mktemp("viz-compare")
    for args in (["synth", str(d / "W"), "--preset", "tiny"],
                 ["index", str(d / "W"), "-o", str(d / "W.index")],
                 ["run", str(d / "W.index"), "--segmenter", "oracle", "--protocol", "hri",
                  "-o", str(d / "oracle")],
                 ["run", str(d / "W.index"), "--segmenter", "all-foreground", "--protocol",
                  "hri", "-o", str(d / "allfg")]):
        with pytest.raises(SystemExit) as exc:
            cli.main(args)
        assert exc.value.code == 0, args
    return d


def test_cli_on_harness_runs_prints_their_largest_differences(
        harness_runs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    d = harness_runs
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        cli.main(["view", str(d / "W.index"), "--save", "h.rrd", "--run", str(d / "allfg"),
                  "--run", str(d / "oracle")])
    assert exc.value.code == 0
    out = capsys.readouterr().out.splitlines()
    a = pd.read_parquet(d / "allfg" / "scores.parquet")
    b = pd.read_parquet(d / "oracle" / "scores.parquet")
    both = a.merge(b, on=["sequence_id", "frame_index", "object_id"], suffixes=("_a", "_b"))
    both["dJ"] = both["J_a"] - both["J_b"]
    per_frame = both.groupby(["sequence_id", "frame_index"])["dJ"].mean()
    assert out[1].startswith(f"allfg (A) vs oracle (B): {both['sequence_id'].nunique()} "
                             f"sequence(s), {len(per_frame)} frame(s) compared")
    assert f"B better on {int((per_frame < -1e-9).sum())}," in out[2]
    rows = [line.split() for line in out[4:]]
    assert len(rows) == min(5, len(per_frame))
    assert [float(r[4]) for r in rows] == pytest.approx(
        sorted(per_frame.tolist(), key=abs, reverse=True)[:len(rows)], abs=5e-5)
    seq, frame = rows[0][0], int(rows[0][1])
    assert abs(per_frame[(seq, frame)]) == pytest.approx(per_frame.abs().max())
