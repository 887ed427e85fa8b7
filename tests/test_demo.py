"""The end-to-end demo on the tiny world: every stage leaves its output and the scores
it prints are the runs' own."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ivos_bench.demo import format_miou_table, run_demo
from ivos_bench.synth import WORLD_VERSION


def test_demo_runs_end_to_end_on_the_tiny_world(tmp_path: Path) -> None:
    lines: list[str] = []
    result = run_demo(tmp_path / "demo", preset="tiny", segmenters=("all-foreground", "motion"),
                      log=lines.append)
    text = "\n".join(lines)
    assert set(result.runs) == {"all-foreground", "motion"}
    for spec, run_dir in result.runs.items():
        scores = pd.read_parquet(run_dir / "scores.parquet")
        per_seq = scores.groupby(["split", "sequence_id"])["J"].mean().groupby("split").mean()
        for split, value in per_seq.items():
            assert abs(result.miou[spec][split] - 100 * value) < 1e-9
        assert f"run {spec} (hri)" in text
    # the leaderboard in the demo folder holds the measured runs beside the paper's rows
    entries = [json.loads(p.read_text()) for p in (result.base / "leaderboard").glob("*.json")]
    measured = sorted(e["name"] for e in entries if e["kind"] == "measured")
    assert measured == ["All-foreground", "Motion (DIS flow)"]
    assert any(e["kind"] == "reported" for e in entries)
    page = result.leaderboard_pages[-1].read_text()
    assert "All-foreground" in page and "Motion (DIS flow)" in page
    assert "IVOS mIoU" in text


def test_cached_world_is_reused(tmp_path: Path) -> None:
    base = tmp_path / "demo"
    run_demo(base, preset="tiny", segmenters=("all-foreground",), log=lambda _: None)
    stamp = (base / "world" / "dataset.json").stat().st_mtime_ns
    lines: list[str] = []
    run_demo(base, preset="tiny", segmenters=("all-foreground",), log=lines.append)
    assert (base / "world" / "dataset.json").stat().st_mtime_ns == stamp
    assert any("cached" in ln for ln in lines)


def test_a_cached_world_of_another_preset_or_seed_is_regenerated(tmp_path: Path) -> None:
    base = tmp_path / "demo"
    run_demo(base, preset="tiny", segmenters=("all-foreground",), log=lambda _: None)
    lines: list[str] = []
    run_demo(base, preset="tiny", seed=3, segmenters=("all-foreground",), log=lines.append)
    assert any("holds preset tiny seed 0; regenerating" in ln for ln in lines)
    gen = json.loads((base / "world" / "dataset.json").read_text())["generator"]
    assert (gen["preset"], gen["seed"]) == ("tiny", 3)


def test_a_cached_world_of_an_older_generator_is_regenerated(tmp_path: Path) -> None:
    base = tmp_path / "demo"
    run_demo(base, preset="tiny", segmenters=("all-foreground",), log=lambda _: None)
    path = base / "world" / "dataset.json"
    meta = json.loads(path.read_text())
    del meta["generator"]["world_version"]  # as the generator wrote it before version 2
    path.write_text(json.dumps(meta))
    lines: list[str] = []
    run_demo(base, preset="tiny", segmenters=("all-foreground",), log=lines.append)
    assert any("world version 1, now" in ln and "regenerating" in ln for ln in lines)
    assert json.loads(path.read_text())["generator"]["world_version"] == WORLD_VERSION


def test_cli_demo_takes_a_preset(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from ivos_bench.cli import cli

    out = tmp_path / "d"
    res = CliRunner().invoke(cli, ["demo", "-o", str(out), "--preset", "tiny",
                                    "--segmenter", "all-foreground"])
    assert res.exit_code == 0, res.output
    info = json.loads((out / "index" / "meta" / "info.json").read_text())
    assert info["name"] == "ivos-synth-tiny"
    assert (out / "runs" / "all-foreground" / "run.json").is_file()


def test_miou_table_puts_paper_numbers_beside_ours() -> None:
    ours = {"motadapt-discrete": {"scale": 71.0, "rotation": 50.0, "tasks": 41.0}}
    table = format_miou_table(ours)
    row = next(ln for ln in table.splitlines() if ln.startswith("motadapt-discrete"))
    assert "71.0" in row and "69.0" in row and "51.5" in row and "40.6" in row
