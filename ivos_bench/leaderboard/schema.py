"""The leaderboard entry: typed dataclasses, validation of the JSON form, serialisation.

One entry is one JSON file in the leaderboard folder;
``ivos_bench/data/leaderboard/schema.json`` is the same schema as a JSON Schema document,
and docs/leaderboard.md describes every field.
Scores are percentages (the paper's scale: 0-100; decays -100..100).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.vocab import PROTOCOLS, SCORE_KEYS, score_key

SCHEMA_VERSION = 1
KINDS = ("measured", "reported")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._+-]*$")
_HEX_RE = re.compile(r"^[0-9a-f]{8,128}$")
_DATE_RE = re.compile(r"^\d{4}(-\d{2}(-\d{2})?)?$")
_TOP_KEYS = ("schema_version", "name", "description", "link", "kind", "protocol", "dataset",
             "segmenter", "scores", "date", "package_version", "source")


@dataclass(frozen=True)
class DatasetRef:
    """The dataset an entry was scored on: its name and content fingerprint (None for a
    ``reported`` entry whose dataset copy is unknown)."""

    name: str
    fingerprint: str | None = None


@dataclass(frozen=True)
class SegmenterRef:
    """The segmenter spec as given to ``ivos-bench run`` and its full parameters."""

    spec: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Source:
    """Where the numbers come from: a publication (``citation``, ``table``) for reported
    entries; the run (``run``: its created time and segmenter class) for measured ones."""

    citation: str | None = None
    table: str | None = None
    note: str | None = None
    run: str | None = None


@dataclass(frozen=True)
class Entry:
    """One leaderboard entry. ``scores`` maps split -> score key -> percent value."""

    name: str
    kind: str
    protocol: str
    dataset: DatasetRef
    scores: dict[str, dict[str, float]]
    date: str
    description: str = ""
    link: str | None = None
    segmenter: SegmenterRef | None = None
    package_version: str | None = None
    source: Source = field(default_factory=Source)
    schema_version: int = SCHEMA_VERSION

    def score(self, split: str, key: str) -> float | None:
        """The value of ``key`` on ``split``, or None. ``J&F-Mean`` is derived as
        (J-Mean + F-Mean) / 2 when the entry gives those two but not it (see :meth:`derived`)."""
        values = self.scores.get(split, {})
        if key in values:
            return values[key]
        if key == "J&F-Mean" and "J-Mean" in values and "F-Mean" in values:
            return (values["J-Mean"] + values["F-Mean"]) / 2
        return None

    def derived(self, split: str, key: str) -> bool:
        """True when :meth:`score` computes ``key`` rather than reading it from the entry."""
        return key not in self.scores.get(split, {}) and self.score(split, key) is not None


# --------------------------------------------------------------------------- validation


class _Checker:
    def __init__(self, source: str | Path) -> None:
        self.source = source

    def fail(self, where: str, message: str) -> IvosError:
        return IvosError(f"field '{where}': {message}", file=self.source)

    def obj(self, value: Any, where: str, allowed: tuple[str, ...],
            required: tuple[str, ...]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected an object, got {_kind(value)}")
        for key in value:
            if key not in allowed:
                raise self.fail(f"{where}.{key}" if where else str(key),
                                f"unknown field (allowed: {', '.join(allowed)})")
        for key in required:
            if key not in value:
                raise self.fail(f"{where}.{key}" if where else key, "missing")
        return value

    def text(self, value: Any, where: str, *, optional: bool = False, pattern: re.Pattern[str]
             | None = None, max_len: int = 2000, empty: bool = False) -> str | None:
        if value is None and optional:
            return None
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string{' or null' if optional else ''}, "
                            f"got {_kind(value)}")
        if not value.strip() and not empty:
            raise self.fail(where, "must not be empty")
        if len(value) > max_len:
            raise self.fail(where, f"longer than {max_len} characters")
        if pattern is not None and value and not pattern.match(value):
            raise self.fail(where, f"{value!r} does not match {pattern.pattern}")
        return value

    def choice(self, value: Any, where: str, choices: tuple[str, ...]) -> str:
        if value not in choices:
            raise self.fail(where, f"expected one of {', '.join(choices)}, got {value!r}")
        return str(value)


def _kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__


def entry_from_dict(data: Any, source: str | Path = "<entry>") -> Entry:
    """Validate the JSON form of an entry and build it; IvosError naming ``source`` and
    the field (``scores.scale.mIoU``) and what is wrong."""
    c = _Checker(source)
    top = c.obj(data, "", _TOP_KEYS, ("schema_version", "name", "kind", "protocol", "dataset",
                                      "scores", "date"))
    if top["schema_version"] != SCHEMA_VERSION or isinstance(top["schema_version"], bool):
        raise c.fail("schema_version", f"expected {SCHEMA_VERSION}, got {top['schema_version']!r}")
    kind = c.choice(top["kind"], "kind", KINDS)
    name = c.text(top["name"], "name", max_len=200)
    description = c.text(top.get("description", ""), "description", empty=True) or ""
    link = c.text(top.get("link"), "link", optional=True)
    if link is not None and not re.match(r"^https?://[^\s]+$", link):
        raise c.fail("link", f"expected an http:// or https:// URL, got {link!r}")
    protocol = c.choice(top["protocol"], "protocol", PROTOCOLS)

    ds = c.obj(top["dataset"], "dataset", ("name", "fingerprint"), ("name",))
    dataset = DatasetRef(
        name=str(c.text(ds["name"], "dataset.name", pattern=_NAME_RE, max_len=100)),
        fingerprint=c.text(ds.get("fingerprint"), "dataset.fingerprint", optional=True,
                           pattern=_HEX_RE))

    segmenter: SegmenterRef | None = None
    if top.get("segmenter") is not None:
        seg = c.obj(top["segmenter"], "segmenter", ("spec", "params"), ("spec",))
        params = seg.get("params", {})
        if not isinstance(params, Mapping):
            raise c.fail("segmenter.params", f"expected an object, got {_kind(params)}")
        segmenter = SegmenterRef(str(c.text(seg["spec"], "segmenter.spec")), dict(params))

    package_version = c.text(top.get("package_version"), "package_version", optional=True,
                             max_len=100)
    date = str(c.text(top["date"], "date", pattern=_DATE_RE, max_len=10))
    _check_date(c, date)

    src = c.obj(top.get("source") or {}, "source", ("citation", "table", "note", "run"), ())
    source_ref = Source(**{k: c.text(src.get(k), f"source.{k}", optional=True)
                           for k in ("citation", "table", "note", "run")})

    scores = _scores(c, top["scores"])
    if kind == "measured":
        for where, value in (("dataset.fingerprint", dataset.fingerprint),
                             ("segmenter", segmenter), ("package_version", package_version)):
            if value is None:
                raise c.fail(where, "required for a measured entry")
    return Entry(name=str(name), kind=kind, protocol=protocol, dataset=dataset, scores=scores,
                 date=date, description=description, link=link, segmenter=segmenter,
                 package_version=package_version, source=source_ref)


def _check_date(c: _Checker, date: str) -> None:
    parts = [int(p) for p in date.split("-")] + [1, 1]
    try:
        _dt.date(parts[0], parts[1], parts[2])
    except ValueError as exc:
        raise c.fail("date", f"{date!r} is not a valid date ({exc})") from exc


def _scores(c: _Checker, value: Any) -> dict[str, dict[str, float]]:
    if not isinstance(value, Mapping) or not value:
        raise c.fail("scores", f"expected a non-empty object of splits, got {_kind(value)}")
    scores: dict[str, dict[str, float]] = {}
    for split, metrics in value.items():
        c.text(split, "scores", pattern=_NAME_RE, max_len=100)
        where = f"scores.{split}"
        if not isinstance(metrics, Mapping) or not metrics:
            raise c.fail(where, f"expected a non-empty object of scores, got {_kind(metrics)}")
        out: dict[str, float] = {}
        for key, number in metrics.items():
            if key not in SCORE_KEYS:
                raise c.fail(f"{where}.{key}", f"unknown score (allowed: {', '.join(SCORE_KEYS)})")
            if isinstance(number, bool) or not isinstance(number, int | float) \
                    or not math.isfinite(number):
                raise c.fail(f"{where}.{key}", f"expected a finite number, got {number!r}")
            low = -100.0 if score_key(key).signed else 0.0
            if not low <= number <= 100.0:
                raise c.fail(f"{where}.{key}", f"{number} is outside [{low:g}, 100] "
                             "(scores are percentages)")
            out[str(key)] = float(number)
        scores[str(split)] = out
    return scores


# --------------------------------------------------------------------------- JSON


def entry_to_dict(entry: Entry) -> dict[str, Any]:
    """The JSON form of ``entry`` (what :func:`entry_from_dict` reads back)."""
    return {
        "schema_version": entry.schema_version,
        "name": entry.name,
        "description": entry.description,
        "link": entry.link,
        "kind": entry.kind,
        "protocol": entry.protocol,
        "dataset": {"name": entry.dataset.name, "fingerprint": entry.dataset.fingerprint},
        "segmenter": None if entry.segmenter is None else
        {"spec": entry.segmenter.spec, "params": entry.segmenter.params},
        "scores": {split: dict(sorted(values.items())) for split, values in entry.scores.items()},
        "date": entry.date,
        "package_version": entry.package_version,
        "source": {k: v for k, v in vars(entry.source).items() if v is not None},
    }


def entry_to_json(entry: Entry) -> str:
    """Deterministic JSON text: sorted keys, 2-space indent, trailing newline."""
    return json.dumps(entry_to_dict(entry), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise json.JSONDecodeError(f"duplicate key {key!r}", "", 0)
        out[key] = value
    return out


def read_entry(path: str | Path) -> Entry:
    """Read and validate one entry file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputUnreadable(f"cannot read leaderboard entry ({exc})", file=path) from exc
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as exc:
        raise InputUnreadable(f"not valid JSON: {exc.msg}", file=path, line=exc.lineno,
                              column=exc.colno) from exc
    return entry_from_dict(data, path)
