"""A run's unit lines are progress records of the ``ivos_bench.harness`` loggers (INFO), not
prints: a notebook or a Dask client sees them through logging, the CLI on stderr."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from ivos_bench.harness import run_segmenter


def test_unit_lines_go_to_logging_at_info_when_no_terminal(
        release_index: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture,
        capsys: pytest.CaptureFixture[str]) -> None:
    with caplog.at_level(logging.INFO, logger="ivos_bench"):
        run_segmenter(release_index, "oracle", "hri", tmp_path / "run",
                      selection={"split": "scale"})  # progress=None, stderr not a terminal
    lines = [(r.name, r.levelno, r.getMessage()) for r in caplog.records]
    assert [line[:2] for line in lines] == [("ivos_bench.harness.report", logging.INFO)] * 2
    assert lines[0][2].startswith("[1/2] bottle1: done (6 frames")
    assert capsys.readouterr().err == ""  # nothing printed by the library
