"""The rendered table and page committed in ivos_bench/data/leaderboard/rendered/ are what
`leaderboard render` makes of the shipped entries now (re-render after adding an entry)."""

from __future__ import annotations

from pathlib import Path

from ivos_bench.leaderboard import render
from ivos_bench.resources import data_dir

SHIPPED = data_dir("leaderboard")


def test_committed_rendering_is_up_to_date(tmp_path: Path) -> None:
    render(SHIPPED, tmp_path)
    for name in ("leaderboard.md", "index.html"):
        assert (tmp_path / name).read_text() == (SHIPPED / "rendered" / name).read_text(), (
            f"{SHIPPED / 'rendered' / name} is stale: run `ivos-bench leaderboard render "
            "--entries shipped -o ivos_bench/data/leaderboard/rendered`")
