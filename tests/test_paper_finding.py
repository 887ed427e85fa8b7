"""The headline measurement (docs/motadapt.md, "Reproducing the paper's IVOS finding"): the
shipped `measured--ivos-synth-small--hri--*` leaderboard rows hold the paper's order, and
the demo's runs of the bundled MotAdapt segmenters on the small world, seed 0, still
measure them. The second takes under three minutes on 2 CPU cores."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ivos_bench.demo import run_demo, shipped_leaderboard_dir

SPLITS = ("scale", "rotation", "tasks")
ROWS = {"baseline": "baseline", "motadapt-continuous": "motadapt-1",
        "motadapt-discrete": "motadapt-2"}
#: mIoU points a re-measurement may differ by from the shipped rows (float summation order
#: of other CPUs or thread counts; on CI's 2-core machine it is the same to the decimal)
TOLERANCE = 0.5


def _shipped(stem: str) -> dict[str, float]:
    path = shipped_leaderboard_dir() / f"measured--ivos-synth-small--hri--{stem}.json"
    scores = json.loads(path.read_text())["scores"]
    return {s: float(scores[s]["mIoU"]) for s in SPLITS}


def test_shipped_rows_hold_the_papers_order() -> None:
    base, one, two = (_shipped(ROWS[s]) for s in ROWS)
    for split in SPLITS:
        assert two[split] >= one[split] > base[split], split
    assert two["scale"] - base["scale"] >= 25


@pytest.mark.slow
def test_the_demo_measures_the_shipped_rows(tmp_path: Path) -> None:
    result = run_demo(tmp_path / "demo", preset="small", seed=0, segmenters=tuple(ROWS),
                      log=lambda _: None)
    for spec, stem in ROWS.items():
        shipped = _shipped(stem)
        for split in SPLITS:
            assert abs(result.miou[spec][split] - shipped[split]) <= TOLERANCE, (spec, split)
