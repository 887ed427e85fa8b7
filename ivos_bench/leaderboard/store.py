"""The leaderboard folder: one validated JSON file per entry.

File names are ``<kind>--<dataset>--<protocol>--<slug of name>.json``; the stem is the
entry's id. ``schema.json`` (the JSON Schema) and any file not ending in ``.json`` are
not entries.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path

from ivos_bench.atomic import write_text
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.leaderboard.schema import Entry, entry_to_json, read_entry

SCHEMA_FILE = "schema.json"


@dataclass(frozen=True)
class StoredEntry:
    """An entry and the file it was read from (``id`` is the file stem)."""

    id: str
    path: Path
    entry: Entry


def slug(text: str) -> str:
    """Lower-case ASCII slug: letters, digits and single dashes (``MotAdapt-2 (ours)`` ->
    ``motadapt-2-ours``); ``entry`` when nothing is left."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    ascii_text = ascii_text.replace("&", " and ").replace("+", " plus ")
    return re.sub(r"[^a-z0-9]+", "-", ascii_text.lower()).strip("-")[:80] or "entry"


def entry_id(entry: Entry) -> str:
    """The id (file stem) an entry is stored under."""
    return "--".join((entry.kind, slug(entry.dataset.name), entry.protocol, slug(entry.name)))


def load_entries(leaderboard_dir: str | Path) -> list[StoredEntry]:
    """Read and validate every entry of the folder, sorted by id. A missing folder is an
    InputUnreadable; a bad entry an IvosError naming its file and field."""
    folder = Path(leaderboard_dir)
    if not folder.is_dir():
        raise InputUnreadable("no such leaderboard folder", file=folder)
    entries = []
    for path in sorted(folder.glob("*.json")):
        if path.name == SCHEMA_FILE or path.name.startswith("."):
            continue
        entries.append(StoredEntry(path.stem, path, read_entry(path)))
    return entries


def save_entry(entry: Entry, leaderboard_dir: str | Path, *, replace: bool = False) -> Path:
    """Write ``entry`` to ``<leaderboard_dir>/<entry_id>.json`` atomically and return the
    path. An existing entry of that id is refused unless ``replace``."""
    path = Path(leaderboard_dir) / f"{entry_id(entry)}.json"
    if path.exists() and not replace:
        raise IvosError(f"an entry named {entry.name!r} already exists for dataset "
                        f"{entry.dataset.name!r} and protocol {entry.protocol!r} "
                        "(choose another --name, or --replace it)", file=path)
    write_text(path, entry_to_json(entry))
    return path
