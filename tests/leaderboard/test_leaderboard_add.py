"""add_run and `ivos-bench leaderboard add/show/render` on real runs of a tiny world:
a good run becomes a measured entry; every refusal rule holds."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from ivos_run_world import build_world, copy_run, edit_run_json, make_run

from ivos_bench import open_index
from ivos_bench.cli import cli
from ivos_bench.errors import IvosError
from ivos_bench.evaluate import EvaluationResult
from ivos_bench.leaderboard.from_run import add_run
from ivos_bench.leaderboard.ranking import rank
from ivos_bench.leaderboard.store import load_entries


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("world")
    index = build_world(base)
    other = build_world(base / "other", seed=1)
    return {"base": base, "index": index, "other_index": other,
            "run": make_run(index, base / "runs" / "fg"),
            "motion": make_run(index, base / "runs" / "motion", spec="motion"),
            "oracle": make_run(index, base / "runs" / "oracle", spec="oracle"),
            "partial": make_run(index, base / "runs" / "part", selection={"instance": "bottle1"}),
            "scale": make_run(index, base / "runs" / "scale", selection={"split": ["scale"]})}


def test_good_run_becomes_a_measured_entry(world: dict[str, Path], tmp_path: Path) -> None:
    path = add_run(world["run"], tmp_path / "lb", name="All FG", link="https://example.org")
    entry = load_entries(tmp_path / "lb")[0].entry
    assert path.name == "measured--tiny-raw--hri--all-fg.json"
    assert (entry.kind, entry.protocol, entry.dataset.name) == ("measured", "hri", "tiny-raw")
    assert entry.dataset.fingerprint == open_index(world["index"]).info.fingerprint
    assert entry.segmenter is not None and entry.segmenter.spec == "all-foreground"
    # the numbers are ivos_bench.evaluate's aggregation of the run's scores, in percent
    table = EvaluationResult.from_scores(pd.read_parquet(world["run"] / "scores.parquet"))
    expected = table.global_table().set_index("Split")
    for split, values in entry.scores.items():
        assert values["mIoU"] == pytest.approx(100 * expected.loc[split, "mIoU"], abs=1e-4)
        assert values["J&F-Mean"] == pytest.approx(100 * expected.loc[split, "J&F-Mean"],
                                                   abs=1e-4)
    assert set(entry.scores) == set(expected.index) - {"all"}
    assert "P" not in entry.scores["scale"], "FBMS P/R/F only under the unsupervised protocol"


def test_whole_split_selection_is_accepted(world: dict[str, Path], tmp_path: Path) -> None:
    add_run(world["scale"], tmp_path, name="scale only")
    assert list(load_entries(tmp_path)[0].entry.scores) == ["scale"]


def test_oracle_is_refused(world: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(IvosError, match="oracle"):
        add_run(world["oracle"], tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_incomplete_runs_are_refused(world: dict[str, Path], tmp_path: Path) -> None:
    failed = copy_run(world["run"], tmp_path / "failed")
    data = json.loads((failed / "run.json").read_text())
    data["status"] = "failed"
    data["units"][0]["status"] = "failed"
    (failed / "run.json").write_text(json.dumps(data))
    with pytest.raises(IvosError, match=r"run\.json: the run's status is 'failed'"):
        add_run(failed, tmp_path / "lb")
    pending = copy_run(world["run"], tmp_path / "pending")
    data = json.loads((pending / "run.json").read_text())
    data["units"][1]["status"] = "pending"
    (pending / "run.json").write_text(json.dumps(data))
    with pytest.raises(IvosError, match=r"1 unit.* not done"):
        add_run(pending, tmp_path / "lb")
    dropped = copy_run(world["run"], tmp_path / "dropped")
    data = json.loads((dropped / "run.json").read_text())
    data["units"] = data["units"][:1]
    data["summary"]["units"] = 1
    (dropped / "run.json").write_text(json.dumps(data))
    with pytest.raises(IvosError, match="plan on this index has 2 unit"):
        add_run(dropped, tmp_path / "lb")
    lost = copy_run(world["run"], tmp_path / "lost")
    scores = pd.read_parquet(lost / "scores.parquet")
    scores.iloc[1:].to_parquet(lost / "scores.parquet")
    with pytest.raises(IvosError, match=r"scores\.parquet misses 1 object-frame"):
        add_run(lost, tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_fingerprint_and_protocol_must_match_the_index(world: dict[str, Path],
                                                       tmp_path: Path) -> None:
    with pytest.raises(IvosError, match="claims dataset fingerprint"):
        add_run(world["run"], tmp_path / "lb", index=world["other_index"])
    forged = copy_run(world["run"], tmp_path / "forged")
    edit_run_json(forged, dataset__fingerprint="0" * 64)
    with pytest.raises(IvosError, match="claims dataset fingerprint 0000"):
        add_run(forged, tmp_path / "lb")
    claims = copy_run(world["run"], tmp_path / "claims")
    edit_run_json(claims, protocol="semi-supervised")
    with pytest.raises(IvosError, match="semi-supervised"):
        add_run(claims, tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_partial_selection_is_refused(world: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(IvosError, match="restricted by instance"):
        add_run(world["partial"], tmp_path / "lb")


def test_without_index_warns_or_refuses(world: dict[str, Path], tmp_path: Path,
                                        caplog: pytest.LogCaptureFixture) -> None:
    moved = copy_run(world["run"], tmp_path / "moved")
    edit_run_json(moved, dataset__index_path=str(tmp_path / "gone"))
    with pytest.raises(IvosError, match="give --index"):
        add_run(moved, tmp_path / "lb", require_index=True)
    warnings: list[str] = []
    add_run(moved, tmp_path / "lb", warn=warnings.append)
    assert len(warnings) == 1 and "not re-checked" in warnings[0]
    with caplog.at_level(logging.WARNING, logger="ivos_bench"):
        add_run(moved, tmp_path / "lb", replace=True)  # no callback: the logger is told
    assert [(r.name, r.getMessage()) for r in caplog.records] == [
        ("ivos_bench.leaderboard.from_run", warnings[0])]
    # the internal consistency checks still apply without the index
    lost = copy_run(moved, tmp_path / "lost")
    pd.read_parquet(lost / "scores.parquet").iloc[1:].to_parquet(lost / "scores.parquet")
    with pytest.raises(IvosError, match="does not hold"):
        add_run(lost, tmp_path / "lb2")


def test_cli_add_show_render(world: dict[str, Path], tmp_path: Path) -> None:
    board = tmp_path / "lb"  # add creates it
    runner = CliRunner()
    result = runner.invoke(cli, ["leaderboard", "add", str(world["run"]), "--dir", str(board),
                                 "--name", "All FG"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(cli, ["leaderboard", "add", str(world["motion"]), "--dir", str(board)])
    assert result.exit_code == 0, result.output
    again = runner.invoke(cli, ["leaderboard", "add", str(world["run"]), "--dir", str(board),
                                "--name", "All FG"])
    assert again.exit_code != 0 and "already exists" in str(again.exception or again.output)
    shown = runner.invoke(cli, ["leaderboard", "show", "--dir", str(board), "--dataset",
                                "tiny-raw", "--split", "scale"])
    assert shown.exit_code == 0, shown.output
    tables = rank(load_entries(board), dataset="tiny-raw", split="scale")
    first = tables[0].rows[0].item.entry.name
    lines = [ln for ln in shown.output.splitlines() if ln.startswith(("1 ", "2 "))]
    assert len(lines) == 2 and first in lines[0]
    assert "MotAdapt" not in shown.output, "another dataset's entries must not be mixed in"
    out = runner.invoke(cli, ["leaderboard", "render", "--dir", str(board), "-o",
                              str(tmp_path / "site")])
    assert out.exit_code == 0, out.output
    assert "All FG" in (tmp_path / "site" / "index.html").read_text()
    none = runner.invoke(cli, ["leaderboard", "show", "--dir", str(board), "--dataset", "nope"])
    assert none.exit_code == 1 and "no entries" in none.output
    # without --dir, add writes to $IVOS_BENCH_LEADERBOARD, which show then merges
    env = {"IVOS_BENCH_LEADERBOARD": str(tmp_path / "env-lb")}
    added = runner.invoke(cli, ["leaderboard", "add", str(world["motion"])], env=env)
    assert added.exit_code == 0, added.output
    assert [p.parent for p in (tmp_path / "env-lb").glob("*.json")] == [tmp_path / "env-lb"]
    shown = runner.invoke(cli, ["leaderboard", "show", "--dataset", "tiny-raw"], env=env)
    assert shown.exit_code == 0 and "motion" in shown.output and "All FG" not in shown.output
