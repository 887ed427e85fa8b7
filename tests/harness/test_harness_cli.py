"""``ivos-bench run`` and ``ivos-bench segmenters`` as a user calls them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from harness_data import plugin

from ivos_bench.cli import main


def cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exit_:
        main(args)
    out, err = capsys.readouterr()
    return int(exit_.value.code or 0), out, err


def test_segmenters_lists_names_descriptions_and_params(capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    code, out, _ = cli(["segmenters"], capsys)
    assert code == 0
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "Optical-flow magnitude" in lines["motion"] and "oracle" in lines
    code, out, _ = cli(["segmenters", "--verbose"], capsys)
    assert "--param preset=<one of 'ultrafast', 'fast', 'medium'> (default 'fast')" in out
    assert "[oracle: refused by the leaderboard]" in out


def test_run_writes_run_dir_and_prints_scores(release_index: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "run"
    code, out, err = cli(["run", str(release_index), "--segmenter", "oracle", "--protocol", "hri",
                          "--split", "scale", "-o", str(out_dir), "--seed", "3"], capsys)
    assert code == 0, err
    assert "scale: mIoU 100.0" in out and f"wrote {out_dir}" in out
    assert "[1/2] bottle1: done (6 frames" in err  # plain log lines when not a terminal
    run = json.loads((out_dir / "run.json").read_text())
    assert run["selection"] == {"split": ["scale"]} and run["seed"] == 3
    assert sorted(run["sequences"]) == ["Scale/bottle1", "Scale/mug1"]
    code, _, err = cli(["run", str(release_index), "--segmenter", "oracle", "--protocol", "hri",
                        "-o", str(out_dir)], capsys)
    assert code == 1 and "exists and is not empty: use --resume" in err


def test_failed_unit_exits_1_naming_it(release_index: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(["run", str(release_index), "--segmenter", plugin("FailOnMug"),
                        "--protocol", "hri", "-o", str(tmp_path / "run")], capsys)
    assert code == 1
    assert "error: 1 unit(s) failed: mug1" in err and "Traceback" not in err


def test_bad_param_and_bad_spec_are_one_line_errors(release_index: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    base = ["run", str(release_index), "--protocol", "hri", "-o", str(tmp_path / "run")]
    code, _, err = cli([*base, "--segmenter", "motion", "--param", "presett=fast"], capsys)
    assert code == 1 and "unknown parameter(s) presett for segmenter motion; valid: preset" in err
    code, _, err = cli([*base, "--segmenter", "motoin"], capsys)
    assert code == 1 and "no segmenter named 'motoin'" in err
    assert not (tmp_path / "run").exists()
