"""The leaderboard: entries (one JSON file each), ranking, adding runs, rendering.

docs/leaderboard.md documents the entry schema, the ranking rules and the pages. For the
demo: ``add_run(run_dir, leaderboard_dir, name=None, ...) -> Path`` and
``render(leaderboard_dir, out_dir) -> list[Path]``.
"""

from __future__ import annotations

from ivos_bench.leaderboard.from_run import add_run
from ivos_bench.leaderboard.ranking import Table, rank
from ivos_bench.leaderboard.render import render
from ivos_bench.leaderboard.schema import Entry, entry_from_dict, entry_to_json, read_entry
from ivos_bench.leaderboard.store import StoredEntry, load_entries, save_entry

__all__ = ["Entry", "StoredEntry", "Table", "add_run", "entry_from_dict", "entry_to_json",
           "load_entries", "rank", "read_entry", "render", "save_entry"]
