"""The leaderboard: entries (one JSON file each), ranking, adding runs, rendering.

docs/leaderboard.md documents the entry schema, the ranking rules and the pages.
"""

from __future__ import annotations

from ivos_bench.leaderboard.schema import Entry, entry_from_dict, entry_to_json, read_entry
from ivos_bench.leaderboard.store import StoredEntry, load_entries, save_entry

__all__ = ["Entry", "StoredEntry", "entry_from_dict", "entry_to_json", "load_entries",
           "read_entry", "save_entry"]
