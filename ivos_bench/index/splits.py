"""Split definition files (``ivos_bench/data/splits/*.json``, docs/protocols.md) and split
assignment.

A split file names splits; each split is a rule (or a list of rules, OR) over sequence
columns: ``{"setting": [...], "transformation": [...], ...}`` (AND across keys, OR within),
plus ``sequence`` (ids, or prefixes ending in ``/``) and ``imageset`` (DAVIS
``<year>/<set>``). ``layouts`` (optional) limits where the file applies by default.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.jsonfile import read_json_object

RULE_KEYS = ("setting", "transformation", "illumination", "category", "instance", "task",
             "actor", "session", "group", "sequence", "imageset")
SPLITS_FORMAT = "ivos-bench-splits"


@dataclass(frozen=True)
class SplitSet:
    """One split file: ``name`` (e.g. ``ivos-v1``), ``splits`` name -> OR-list of rules."""

    name: str
    version: int
    splits: dict[str, list[dict[str, tuple[str, ...]]]]
    layouts: tuple[str, ...] = ()
    source: str | None = None


def builtin_dir() -> Path:
    """The shipped ``ivos_bench/data/splits/`` folder (see :mod:`ivos_bench.resources`)."""
    from ivos_bench.resources import data_dir

    return data_dir("splits")


def _rule(value: Any, file: Path, split: str) -> dict[str, tuple[str, ...]]:
    if not isinstance(value, dict):
        raise IvosError(f"split {split!r}: a rule must be an object of key -> values", file=file)
    out: dict[str, tuple[str, ...]] = {}
    for k, v in value.items():
        if k not in RULE_KEYS:
            raise IvosError(f"split {split!r}: unknown rule key {k!r} (known: "
                            f"{', '.join(RULE_KEYS)})", file=file)
        vals = [v] if isinstance(v, str) else v
        if not isinstance(vals, list) or not all(isinstance(x, str) for x in vals):
            raise IvosError(f"split {split!r}: {k!r} must be a string or a list of strings",
                            file=file)
        out[k] = tuple(vals)
    return out


def load_split_file(path: str | Path) -> SplitSet:
    """Read and check one split file."""
    path = Path(path)
    data = read_json_object(path)
    if data.get("format") != SPLITS_FORMAT:
        raise IvosError(f'not a split file: "format" must be "{SPLITS_FORMAT}"', file=path)
    name, splits = data.get("name"), data.get("splits")
    if not isinstance(name, str) or not name or ":" in name:
        raise IvosError('"name" must be a non-empty string without ":"', file=path)
    if not isinstance(splits, dict) or not splits:
        raise IvosError('"splits" must be an object of split name -> rule', file=path)
    parsed: dict[str, list[dict[str, tuple[str, ...]]]] = {}
    for split, rule in splits.items():
        rules = rule if isinstance(rule, list) else [rule]
        parsed[split] = [_rule(r, path, split) for r in rules]
    layouts = data.get("layouts", [])
    version = data.get("version", 1)
    if not isinstance(version, int):
        raise IvosError('"version" must be an integer', file=path)
    return SplitSet(name, version, parsed, tuple(layouts), str(path))


def load_split_paths(paths: Iterable[str | Path]) -> list[SplitSet]:
    """Split files from files and folders (every ``*.json`` of a folder whose format is
    a split file; other JSON files there are skipped), in the order given."""
    out: list[SplitSet] = []
    for p in map(Path, paths):
        if p.is_dir():
            for f in sorted(p.glob("*.json")):
                try:
                    head = json.loads(f.read_text(encoding="utf-8"))
                except ValueError as exc:
                    raise InputUnreadable(f"not valid JSON: {exc}", file=f) from exc
                if isinstance(head, dict) and head.get("format") == SPLITS_FORMAT:
                    out.append(load_split_file(f))
        else:
            out.append(load_split_file(p))
    return out


def default_split_sets(layout: str) -> list[SplitSet]:
    """The built-in split files that apply to ``layout``."""
    return [s for s in load_split_paths([builtin_dir()]) if not s.layouts or layout in s.layouts]


def _matches(row: dict[str, Any], rule: dict[str, tuple[str, ...]]) -> bool:
    for key, allowed in rule.items():
        if key == "sequence":
            sid = row["sequence_id"]
            if not any(sid == a or (a.endswith("/") and sid.startswith(a)) for a in allowed):
                return False
        elif key == "imageset":
            if not set(row.get("imagesets") or ()) & set(allowed):
                return False
        elif row.get(key) not in allowed:
            return False
    return True


def assign(rows: list[dict[str, Any]], split_sets: list[SplitSet]) -> list[tuple[str, str, str]]:
    """``(split_set, split, sequence_id)`` for every sequence row and split it matches."""
    out: list[tuple[str, str, str]] = []
    for ss in split_sets:
        for split, rules in ss.splits.items():
            for row in rows:
                if any(_matches(row, r) for r in rules):
                    out.append((ss.name, split, row["sequence_id"]))
    return sorted(set(out))


def primary_split(row: dict[str, Any], split_sets: list[SplitSet]) -> str | None:
    """The first split (file order, then split order) that ``row`` matches."""
    for ss in split_sets:
        for split, rules in ss.splits.items():
            if any(_matches(row, r) for r in rules):
                return split
    return None
