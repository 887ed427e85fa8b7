"""Read any VIA file into a :class:`ViaProject`, detecting the format from the content.

Formats (docs/annotations.md): VIA 1.x/2.x JSON exports, VIA 2 project JSON, VIA 3
project JSON (image and video), VIA 1/2 CSV (with or without the VIA 1.0 ``#`` header)
and VIA 3 CSV. The file name is never used to decide.

:func:`read_via` is strict: the first malformed field raises :class:`IvosError` naming the
file, frame (VIA file name) and region. :func:`parse_via` with an ``issues`` list is the
lenient form ``validate`` uses: malformed regions are recorded and skipped.
A file that cannot be read at all raises :class:`InputUnreadable` in both forms.

JSON is parsed with a duplicate-key check (:mod:`ivos_bench.annotations.json_keys`): a key
held twice is an error naming both lines, never a silently lost copy. VIA's own quirks
(docs/annotations.md, "VIA quirks read with a warning") are read and reported as
``via-quirk`` warnings: in ``issues`` (lenient) or the ``warnings`` list (strict).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ivos_bench.annotations import schema as sch
from ivos_bench.annotations.json_keys import DuplicateKey, loads_checked
from ivos_bench.annotations.model import (
    VIA3_SHAPE_IDS,
    Region,
    Shape,
    ShapeKind,
    TemporalSegment,
    ViaFile,
    ViaProject,
    base_name,
    is_url,
)
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath, as_path

CSV12_COLUMNS = ("filename", "file_size", "file_attributes", "region_count", "region_id",
                 "region_shape_attributes", "region_attributes")
CSV3_COLUMNS = ("metadata_id", "file_list", "flags", "temporal_coordinates",
                "spatial_coordinates", "metadata")


@dataclass(frozen=True)
class ReadIssue:
    """A problem found while reading (lenient mode). ``frame`` is the VIA file name."""

    message: str
    severity: str = "error"
    frame: str | None = None
    region: int | None = None
    line: int | None = None
    column: int | None = None
    code: str | None = None


class _Skip(Exception):
    """Internal: the current region/file is malformed and was recorded (lenient mode)."""


class _Ctx:
    def __init__(self, path: str, issues: list[ReadIssue] | None,
                 warnings: list[ReadIssue] | None = None,
                 attribute_map: Mapping[str, str] | None = None) -> None:
        self.path = path
        self.issues = issues
        self.fields = sch.field_names(attribute_map)  # attributes of category/instance/role
        # strict mode: errors raise, warnings go here (None: dropped)
        self.warnings = issues if issues is not None else warnings
        # file-level VIA quirks: message -> [first frame, region, line, count] (flush())
        self.tallies: dict[str, list[Any]] = {}
        # False once the file's text is known to hold no JSON array with a true/false
        # (_bools_in_arrays): then number lists need no scan for bools
        self.bools_in_arrays = True

    def error(self, message: str, frame: str | None = None, region: int | None = None,
              line: int | None = None, column: int | None = None,
              code: str | None = None) -> _Skip:
        """Raise (strict) or record and return a _Skip for the caller to raise."""
        if self.issues is None:
            raise IvosError(message, file=self.path, frame=frame, region=region, line=line,
                            column=column)
        self.issues.append(ReadIssue(message, "error", frame, region, line, column, code))
        return _Skip()

    def warn(self, message: str, frame: str | None = None, region: int | None = None,
             line: int | None = None, code: str | None = None) -> None:
        if self.warnings is not None:
            self.warnings.append(ReadIssue(message, "warning", frame, region, line, None, code))

    def tally(self, message: str, frame: str | None = None, region: int | None = None,
              line: int | None = None) -> None:
        """A VIA quirk that may recur in every entry: one warning per VIA file, at its first
        place, with the count (:meth:`flush`)."""
        t = self.tallies.get(message)
        if t is None:
            self.tallies[message] = [frame, region, line, 1]
        else:
            t[3] += 1

    def flush(self) -> None:
        """Emit the tallied quirks as warnings (code ``via-quirk``)."""
        for message, (frame, region, line, n) in self.tallies.items():
            self.warn(f"{message} ({n} time{'' if n == 1 else 's'} in this file, the first "
                      "here)", frame, region, line, "via-quirk")
        self.tallies.clear()

    def duplicates(self, found: list[DuplicateKey], line: int | None = None) -> None:
        """Report duplicate JSON keys: ``line`` given (a CSV cell), at that line; else at
        the later copy's line and column. Strict: raises for the first."""
        for d in found:
            if line is None:
                self.error(d.describe(), line=d.line, column=d.column, code="duplicate-key")
            else:
                self.error(d.describe(lines=False), line=line, code="duplicate-key")


# ---------------------------------------------------------------- numbers and shapes


def _number(ctx: _Ctx, value: Any, what: str, frame: str | None, region: int | None,
            line: int | None = None) -> float:
    """A JSON number (or a numeric string, as some tools write) as float; non-finite kept
    for strict callers to refuse below."""
    if isinstance(value, bool) or value is None:
        raise ctx.error(f"{what} must be a number, got {json.dumps(value)}", frame, region, line)
    if isinstance(value, (int, float)):
        try:
            out = float(value)
        except OverflowError:
            out = math.inf if value > 0 else -math.inf
    elif isinstance(value, str):
        try:
            out = float(value.strip())
        except ValueError:
            raise ctx.error(f"{what} must be a number, got {value!r}", frame, region,
                            line) from None
        ctx.tally("numbers written as strings (e.g. \"12\"): read as numbers", frame, region,
                  line)
    else:
        raise ctx.error(f"{what} must be a number, got {type(value).__name__}", frame, region,
                        line)
    if not math.isfinite(out):
        raise ctx.error(f"{what} is not finite ({value!r})", frame, region, line)
    return out


#: Element types the bulk path takes as they are (bool is a subclass of int, not the type).
_PLAIN_NUMBERS = frozenset((int, float))


def _all_finite(arr: np.ndarray) -> bool:
    return bool(np.logical_and.reduce(np.isfinite(arr), axis=None))


def _bools_in_arrays(text: str) -> bool:
    """Whether a JSON array in ``text`` may hold ``true``/``false``: such a token preceded,
    past JSON whitespace, by ``[`` or ``,`` (an object's values follow ``:``). Text inside
    strings counts too: a false alarm only costs the slower check."""
    for token in ("true", "false"):
        i = text.find(token)
        while i >= 0:
            j = i - 1
            while j >= 0 and text[j] in " \t\r\n":
                j -= 1
            if j >= 0 and text[j] in "[,":
                return True
            i = text.find(token, i + len(token))
    return False


def _bulk(ctx: _Ctx, first: list[Any], second: list[Any] | None = None) -> np.ndarray | None:
    """float64 array of ``first`` (or, given ``second`` of the same length, a (2, N) array
    of both) when every value is a plain finite int/float: the common case, converted in
    C (``struct``, no Python call per number). None when any is not, for the per-value
    path to convert it or to name the first bad one. ``struct`` refuses strings, None and
    containers but takes bools as 0/1, so lists are scanned for bools unless the file has
    none in any array (:attr:`_Ctx.bools_in_arrays`)."""
    if ctx.bools_in_arrays:
        for values in (first, second or ()):
            if not _PLAIN_NUMBERS.issuperset(set(map(type, values))):
                return None
    n = len(first) + (0 if second is None else len(second))
    try:
        packed = (struct.pack(f"{n}d", *first) if second is None
                  else struct.pack(f"{n}d", *first, *second))
    except struct.error:  # a string, None, a list, an int beyond float range ...
        return None
    arr = np.frombuffer(packed, np.float64)
    if second is not None:
        arr = arr.reshape(2, len(first))
    return arr if _all_finite(arr) else None


def _number_array(ctx: _Ctx, value: Any, what: str, frame: str | None, region: int | None,
                  line: int | None = None) -> np.ndarray:
    """``value`` (a JSON list) as a float64 array, with :func:`_number`'s rules per value."""
    if not isinstance(value, list):
        raise ctx.error(f"{what} must be a list of numbers", frame, region, line)
    arr = _bulk(ctx, value)
    if arr is None:
        arr = np.array([_number(ctx, v, what, frame, region, line) for v in value],
                       dtype=np.float64)
    return arr


def _numbers(ctx: _Ctx, value: Any, what: str, frame: str | None, region: int | None,
             line: int | None = None) -> list[float]:
    out: list[float] = _number_array(ctx, value, what, frame, region, line).tolist()
    return out


def _params(ctx: _Ctx, d: dict[str, Any], names: tuple[str, ...], kind: str, frame: str | None,
            region: int | None, line: int | None) -> dict[str, float]:
    out = {}
    for n in names:
        if n not in d:
            raise ctx.error(f"{kind} lacks field {n!r}", frame, region, line)
        out[n] = _number(ctx, d[n], f"{kind} {n}", frame, region, line)
    return out


def _shape_v12(ctx: _Ctx, d: Any, version: int, frame: str | None, region: int | None,
               line: int | None = None) -> Shape:
    if not isinstance(d, dict):
        raise ctx.error("shape_attributes must be an object", frame, region, line)
    name = d.get("name")
    if not isinstance(name, str):
        raise ctx.error("shape_attributes lacks a shape 'name'", frame, region, line)
    name = name.strip().lower()
    if name == "rect":
        p = _params(ctx, d, ("x", "y", "width", "height"), name, frame, region, line)
        return Shape(ShapeKind.RECT, params=p)
    if name == "circle":
        return Shape(ShapeKind.CIRCLE, params=_params(ctx, d, ("cx", "cy", "r"), name, frame,
                                                      region, line))
    if name == "ellipse":
        p = _params(ctx, d, ("cx", "cy", "rx", "ry"), name, frame, region, line)
        p["theta"] = _number(ctx, d["theta"], "ellipse theta", frame, region, line) \
            if "theta" in d else 0.0
        return Shape(ShapeKind.ELLIPSE, params=p)
    if name == "point":
        p = _params(ctx, d, ("cx", "cy"), name, frame, region, line)
        return Shape(ShapeKind.POINT, np.array([[p["cx"], p["cy"]]], dtype=np.float64), p)
    if name in ("polygon", "polyline"):
        if "all_points_x" not in d or "all_points_y" not in d:
            raise ctx.error(f"{name} lacks all_points_x/all_points_y", frame, region, line)
        raw_x, raw_y = d["all_points_x"], d["all_points_y"]
        xy = None
        if isinstance(raw_x, list) and isinstance(raw_y, list) and len(raw_x) == len(raw_y):
            xy = _bulk(ctx, raw_x, raw_y)  # both lists in one conversion: (2, N)
        if xy is None:  # convert value by value: the error names the first bad one
            xs = _number_array(ctx, raw_x, f"{name} all_points_x", frame, region, line)
            ys = _number_array(ctx, raw_y, f"{name} all_points_y", frame, region, line)
            if len(xs) != len(ys):
                raise ctx.error(f"{name} has {len(xs)} x but {len(ys)} y coordinates", frame,
                                region, line)
            xy = np.array([xs, ys], dtype=np.float64)
        xs, ys = xy
        pts = xy.T.reshape(-1, 2)
        if name == "polygon" and version == 1 and len(pts) >= 2 \
                and xs[0] == xs[-1] and ys[0] == ys[-1]:
            pts = pts[:-1]  # VIA 1 closes polygons by repeating the first vertex
        return Shape(ShapeKind.POLYGON if name == "polygon" else ShapeKind.POLYLINE, pts)
    raise ctx.error(f"unknown shape {name!r}", frame, region, line)


_PARAM_KINDS = frozenset((ShapeKind.POINT, ShapeKind.RECT, ShapeKind.CIRCLE, ShapeKind.ELLIPSE))


def _shape_v3(ctx: _Ctx, xy: list[Any], frame: str | None, region: int | None,
              line: int | None = None) -> Shape:
    sid = xy[0]
    if isinstance(sid, str) and sid.strip().isdigit():
        sid = int(_number(ctx, sid, "VIA 3 shape id", frame, region, line))
    if isinstance(sid, bool) or not isinstance(sid, (int, float)) or sid not in VIA3_SHAPE_IDS:
        raise ctx.error(f"unknown VIA 3 shape id {sid!r}", frame, region, line)
    kind = VIA3_SHAPE_IDS[int(sid)]
    arr = _number_array(ctx, xy[1:], f"{kind.value} coordinates", frame, region, line)
    # the parametric shapes' numbers as Python floats; vertex shapes keep the array
    v: list[float] = arr.tolist() if kind in _PARAM_KINDS else []

    def need(n: int, exact: bool = True) -> None:
        if (len(arr) != n) if exact else (len(arr) < n or len(arr) % 2):
            raise ctx.error(f"{kind.value} needs {n}{'' if exact else '+ (even)'} numbers, got "
                            f"{len(arr)}", frame, region, line)

    if kind == ShapeKind.POINT:
        need(2)
        return Shape(kind, np.array([v], dtype=np.float64), {"cx": v[0], "cy": v[1]})
    if kind == ShapeKind.RECT:
        need(4)
        return Shape(kind, params=dict(zip(("x", "y", "width", "height"), v, strict=True)))
    if kind == ShapeKind.CIRCLE:
        need(3)
        return Shape(kind, params=dict(zip(("cx", "cy", "r"), v, strict=True)))
    if kind == ShapeKind.ELLIPSE:
        if len(arr) not in (4, 5):
            raise ctx.error(f"ellipse needs 4 numbers, got {len(arr)}", frame, region, line)
        p = dict(zip(("cx", "cy", "rx", "ry"), v[:4], strict=True))
        p["theta"] = v[4] if len(v) == 5 else 0.0
        return Shape(kind, params=p)
    if kind == ShapeKind.EXTREME_RECT:
        need(8)
    elif kind == ShapeKind.EXTREME_CIRCLE:
        need(6)
    elif kind == ShapeKind.LINE:
        need(4)
    else:
        need(2, exact=False)
    return Shape(kind, arr.reshape(-1, 2))


# ---------------------------------------------------------------- attributes


def _ivos_field(value: Any) -> str | None:
    if isinstance(value, str):
        return value.strip() or None
    if isinstance(value, dict):  # VIA 2 checkbox-style {label: true}
        chosen = [str(k) for k, v in value.items() if v]
        return chosen[0] if len(chosen) == 1 else None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return str(value)
    return None


#: What an ``undefined`` value in a CSV attribute cell is read as (then taken as missing).
_UNDEFINED = "\x00undefined\x00"
#: JSON strings (kept) or a bare ``undefined`` (VIA 2.0.x CSV exports write these).
_UNDEFINED_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|\bundefined\b')


def _make_region(file: str, shape: Shape, index: int, attrs: dict[str, Any],
                 frame: int | None = None, time: float | None = None,
                 fields: tuple[str, str, str] = sch.IVOS_FIELDS) -> Region:
    cat, inst, role = fields
    return Region(file, shape, index, attrs, _ivos_field(attrs.get(cat)),
                  _ivos_field(attrs.get(inst)), _ivos_field(attrs.get(role)), frame, time)


def _attrs(ctx: _Ctx, value: Any, what: str, frame: str | None, region: int | None,
           line: int | None = None) -> dict[str, Any]:
    if value is None or value == "":
        return {}
    if not isinstance(value, dict):
        raise ctx.error(f"{what} must be an object", frame, region, line)
    out = dict(value)  # parsed JSON: the keys are strings
    if float in map(type, out.values()) or _UNDEFINED in out.values():  # C-level scans
        for k, v in value.items():
            if v == _UNDEFINED or (isinstance(v, float) and not math.isfinite(v)):
                del out[k]
                shown = "undefined" if v == _UNDEFINED else json.dumps(v)
                ctx.warn(f"{what}: attribute {k!r} is {shown} (a VIA export bug): taken as "
                         "missing", frame, region, line, "via-quirk")
    return out


def _size(ctx: _Ctx, value: Any, frame: str, line: int | None = None,
          text: bool = False) -> int | None:
    """A file size (None: unknown). ``text``: a CSV cell, where every number is text."""
    if value is None or value == "":
        return None
    try:
        size = int(value) if not isinstance(value, bool) else None
    except (TypeError, ValueError, OverflowError):  # OverflowError: inf (e.g. 1e999)
        size = None
    if size is None or (isinstance(value, float) and not value.is_integer()):
        ctx.warn(f"file size {value!r} is not an integer", frame, line=line)
        return None
    if isinstance(value, str) and not text:
        ctx.tally("file size written as a string: read as a number", frame, line=line)
    # -1 is how VIA (and write_via) write "unknown" (e.g. an image loaded from a URL):
    # read as unknown without a word, else every written file would warn
    if size < -1:
        ctx.warn(f"file size {value!r} is negative: taken as unknown", frame, line=line)
    return None if size < 0 else size


def _file_name(ctx: _Ctx, name: str, line: int | None = None) -> str:
    """``name`` as it is; a URL (``http://``, ``file://``) is noted once per file."""
    if is_url(name):
        ctx.tally("file names are URLs: the last component of the URL path (percent-decoded)"
                  " is the frame", name, line=line)
    return name


# ---------------------------------------------------------------- VIA 1/2 JSON


def _entries_v12(ctx: _Ctx, meta: dict[str, Any], version: int | None
                 ) -> tuple[int, list[ViaFile], list[Region]]:
    if version is None:
        version = 2
        for e in meta.values():
            # a non-empty {"0": ...}: VIA 2 writes [] but some tools {} for no regions
            if isinstance(e, dict) and ((isinstance(e.get("regions"), dict) and e["regions"])
                                        or "base64_img_data" in e or "fileref" in e):
                version = 1
                break
    files: list[ViaFile] = []
    regions: list[Region] = []
    names: set[str] = set()
    per_file: dict[str, int] = {}  # regions so far per file (a file listed twice continues)
    for key, e in meta.items():
        try:
            if not isinstance(e, dict):
                raise ctx.error(f"entry {key!r} must be an object", str(key))
            name = e.get("filename")
            if not isinstance(name, str) or not name:
                raise ctx.error(f"entry {key!r} lacks a 'filename'", str(key))
            fattrs = _attrs(ctx, e.get("file_attributes"), "file_attributes", name, None)
            if "fileref" in e and not isinstance(e["fileref"], str):
                ctx.tally("'fileref' is an object (VIA 1 wrote the browser's File object): "
                          "ignored", name)
            if name in names:
                ctx.warn("file is listed twice; its regions are merged", name)
            else:
                names.add(name)
                files.append(ViaFile(_file_name(ctx, name), _size(ctx, e.get("size"), name),
                                     fattrs))
        except _Skip:
            continue
        raw = e.get("regions", [])
        if raw == {} and version == 2:
            ctx.tally("no regions written as {} (the VIA 1 form) in a VIA 2 file", name)
        if isinstance(raw, dict):  # VIA 1: {"0": region, "1": ...}; ids are positions
            keys = list(raw)
            if all(isinstance(k, str) and k.isdigit() for k in keys):
                keys.sort(key=int)
            items = [raw[k] for k in keys]
        elif isinstance(raw, list):
            items = raw
        else:
            ctx.error("'regions' must be a list or an object", name)
            continue
        base = per_file.get(name, 0)
        per_file[name] = base + len(items)
        for i, r in enumerate(items):
            try:
                if r in ({}, [], None) or (isinstance(r, dict)
                                           and r.get("shape_attributes") in ({}, [])):
                    ctx.warn("empty region (no shape): skipped", name, base + i,
                             code="via-quirk")
                    continue
                if not isinstance(r, dict):
                    raise ctx.error("region must be an object", name, i)
                shape = _shape_v12(ctx, r.get("shape_attributes"), version, name, i)
                attrs = _attrs(ctx, r.get("region_attributes"), "region_attributes", name, i)
                regions.append(_make_region(name, shape, base + i, attrs, fields=ctx.fields))
            except _Skip:
                continue
    return version, files, regions


# ---------------------------------------------------------------- VIA 3


def _via3(ctx: _Ctx, d: dict[str, Any], fps: float | None) -> ViaProject:
    table = d.get("attribute") if isinstance(d.get("attribute"), dict) else {}
    assert isinstance(table, dict)
    attr_defs = sch.via3_attribute_table(table)
    files_raw = d.get("file") if isinstance(d.get("file"), dict) else {}
    views = d.get("view") if isinstance(d.get("view"), dict) else {}
    meta = d.get("metadata")
    assert isinstance(files_raw, dict) and isinstance(views, dict)
    if not isinstance(meta, dict):
        raise ctx.error("VIA 3 'metadata' must be an object")
    fid_name: dict[str, str] = {}
    fid_video: dict[str, bool] = {}
    for fid, f in files_raw.items():
        if not isinstance(f, dict):
            ctx.error(f"file {fid!r} must be an object")
            continue
        name = f.get("fname") if isinstance(f.get("fname"), str) and f.get("fname") else None
        if name is None and isinstance(f.get("src"), str) and f["src"]:
            name = base_name(f["src"])
        if name is None:
            ctx.error(f"file {fid!r} lacks 'fname'")
            continue
        fid_name[str(fid)] = _file_name(ctx, name)
        fid_video[str(fid)] = f.get("type") in (4, 8)
    vid_fid: dict[str, str] = {}
    for vid, v in views.items():
        fl = v.get("fid_list") if isinstance(v, dict) else None
        if isinstance(fl, list) and fl and str(fl[0]) in fid_name:
            vid_fid[str(vid)] = str(fl[0])
    rows: list[tuple[str, Any, Any, Any, int | None]] = []
    for mid, m in meta.items():
        if not isinstance(m, dict):
            ctx.error(f"metadata {mid!r} must be an object")
            continue
        vid = str(m.get("vid", str(mid).split("_")[0]))
        if vid not in vid_fid:
            ctx.error(f"metadata {mid!r} refers to unknown view {vid!r}")
            continue
        rows.append((fid_name[vid_fid[vid]], m.get("z", []), m.get("xy", []), m.get("av", {}),
                     None))
    files = [ViaFile(fid_name[f], None, {}, fid_video[f]) for f in fid_name]
    return _via3_rows(ctx, rows, files, attr_defs, table, fps, variant="project")


def _via3_rows(ctx: _Ctx, rows: list[tuple[str, Any, Any, Any, int | None]],
               files: list[ViaFile], attr_defs: dict[str, dict[str, Any]],
               table: dict[str, Any], fps: float | None, variant: str) -> ViaProject:
    file_attrs: dict[str, dict[str, Any]] = {f.name: dict(f.attributes) for f in files}
    video = {f.name: f.is_video for f in files}
    regions: list[Region] = []
    segments: list[TemporalSegment] = []
    counts: dict[tuple[str, Any], int] = {}  # region index is per file and video time
    for name, z, xy, av, line in rows:
        t0 = z[0] if isinstance(z, list) and len(z) == 1 else None
        key = (name, t0 if isinstance(t0, (int, float, str)) else None)
        idx = counts.get(key, 0)
        try:
            if not isinstance(z, list) or not isinstance(xy, list):
                raise ctx.error("metadata z and xy must be lists", name, idx, line)
            zs = _numbers(ctx, z, "temporal coordinate z", name, idx, line)
            if not isinstance(av, dict):
                raise ctx.error("metadata av must be an object", name, idx, line)
            attrs: dict[str, Any] = {}
            for aid, value in av.items():
                definition = attr_defs.get(str(aid))
                if definition is None:
                    ctx.warn(f"attribute id {aid!r} is not in the attribute table", name, idx,
                             line)
                    attrs[str(aid)] = value
                else:
                    attrs[str(definition["aname"])] = sch.via3_value_to_label(definition, value)
            if not xy:
                if not zs:
                    file_attrs.setdefault(name, {}).update(attrs)
                else:
                    if len(zs) > 2:
                        raise ctx.error(f"temporal coordinate z has {len(zs)} values", name, idx,
                                        line)
                    segments.append(TemporalSegment(name, zs[0], zs[-1], attrs))
                    video[name] = True
                continue
            shape = _shape_v3(ctx, xy, name, idx, line)
            time = zs[0] if zs else None
            frame = None
            if time is not None:
                video[name] = True
                if fps:
                    frame = round(time * fps)
            regions.append(_make_region(name, shape, idx, attrs, frame, time, ctx.fields))
            counts[key] = idx + 1
        except _Skip:
            counts[key] = idx + 1
    out_files = [ViaFile(f.name, f.size, file_attrs.get(f.name, {}), video.get(f.name, False))
                 for f in files]
    return ViaProject(3, variant, out_files, regions, segments, dict(table), ctx.path)


# ---------------------------------------------------------------- CSV


def _csv_json(ctx: _Ctx, cell: str, what: str, frame: str | None, region: int | None,
              line: int, attributes: bool = False) -> Any:
    """A CSV cell's JSON. ``attributes``: an attribute cell, where a bare ``undefined``
    (VIA 2.0.x) is read as :data:`_UNDEFINED` (for :func:`_attrs` to take as missing)."""
    if not cell.strip():
        return {}
    try:
        value, dups = loads_checked(cell)
    except ValueError as exc:
        if not (attributes and "undefined" in cell):
            raise ctx.error(f"{what} is not valid JSON: {exc}", frame, region, line) from None
        fixed = _UNDEFINED_TOKEN.sub(lambda m: m.group() if m.group()[0] == '"'
                                     else json.dumps(_UNDEFINED), cell)
        try:
            value, dups = loads_checked(fixed)
        except ValueError:
            raise ctx.error(f"{what} is not valid JSON: {exc}", frame, region, line) from None
        if value == _UNDEFINED:
            ctx.warn(f"{what} is undefined (a VIA export bug): taken as none", frame, region,
                     line, "via-quirk")
            value = {}
    ctx.duplicates(dups, line)
    return value


def _read_csv(ctx: _Ctx, text: str, fps: float | None) -> ViaProject:
    lines = text.splitlines()
    comments: list[tuple[int, str]] = []  # (1-based line, text)
    header_at = None
    kind = None
    for i, ln in enumerate(lines):
        s = ln.strip()
        if not s:
            continue
        body = s.lstrip("#").strip()
        if body.upper().startswith("CSV_HEADER"):
            body = body.split("=", 1)[-1].strip()
        cols = tuple(c.strip().strip('"') for c in body.split(","))
        if cols[:7] == CSV12_COLUMNS:
            header_at, kind = i, (1 if s.startswith("#") else 2)
            break
        if cols[:6] == CSV3_COLUMNS:
            header_at, kind = i, 3
            break
        if s.startswith("#"):
            comments.append((i + 1, s))
            continue
        break
    if header_at is None or kind is None:
        raise InputUnreadable("not a VIA file: neither VIA JSON nor a VIA CSV header",
                              file=ctx.path, line=1)
    body_text = "\n".join(lines[header_at + 1:])
    reader = csv.reader(io.StringIO(body_text), strict=True)
    records: list[tuple[int, list[str]]] = []
    start = 1
    try:
        for row in reader:
            records.append((header_at + 1 + start, row))  # 1-based line where the row starts
            start = reader.line_num + 1
    except csv.Error as exc:
        raise InputUnreadable(f"CSV syntax error: {exc}", file=ctx.path,
                              line=header_at + 1 + reader.line_num) from None
    if kind == 3:
        return _csv3(ctx, records, comments, fps)
    return _csv12(ctx, records, kind)


def _csv12(ctx: _Ctx, records: list[tuple[int, list[str]]], version: int) -> ViaProject:
    files: dict[str, ViaFile] = {}
    regions: list[Region] = []
    per_file: dict[str, int] = {}
    for line, row in records:
        if not row or (len(row) == 1 and not row[0].strip()) or row[0].startswith("#"):
            continue
        while len(row) > 7 and not row[-1].strip():  # spreadsheet-added empty columns
            row = row[:-1]
        name = row[0]
        try:
            if len(row) != 7:
                raise ctx.error(f"CSV row has {len(row)} columns, expected 7", name or None,
                                line=line)
            if not name:
                raise ctx.error("CSV row has an empty filename", line=line)
            if name not in files:
                fattrs = _attrs(ctx, _csv_json(ctx, row[2], "file_attributes", name, None, line,
                                               attributes=True),
                                "file_attributes", name, None, line)
                files[name] = ViaFile(_file_name(ctx, name, line),
                                      _size(ctx, row[1], name, line, text=True), fattrs)
            shape_raw = _csv_json(ctx, row[5], "region_shape_attributes", name, None, line)
            count = row[3].strip()
            if shape_raw in ({}, [], None):
                if count not in ("", "0"):
                    ctx.warn("empty region (no shape): skipped", name, per_file.get(name, 0),
                             line, "via-quirk")
                    per_file[name] = per_file.get(name, 0) + 1
                continue
            idx = per_file.get(name, 0)
            per_file[name] = idx + 1
            shape = _shape_v12(ctx, shape_raw, version, name, idx, line)
            attrs = _attrs(ctx, _csv_json(ctx, row[6], "region_attributes", name, idx, line,
                                          attributes=True),
                           "region_attributes", name, idx, line)
            regions.append(_make_region(name, shape, idx, attrs, fields=ctx.fields))
        except _Skip:
            continue
    return ViaProject(version, "csv", list(files.values()), regions, [], {}, ctx.path)


def _csv3(ctx: _Ctx, records: list[tuple[int, list[str]]], comments: list[tuple[int, str]],
          fps: float | None) -> ViaProject:
    table: dict[str, Any] = {}
    for at, c in comments:
        body = c.lstrip("#").strip()
        if body.upper().startswith("ATTRIBUTE"):
            try:
                parsed, dups = loads_checked(body.split("=", 1)[1])
            except (ValueError, IndexError):
                ctx.warn("the '# ATTRIBUTE =' comment is not valid JSON; attribute ids kept",
                         line=at)
                continue
            ctx.duplicates(dups, at)
            if isinstance(parsed, dict):
                # VIA 3.0.x writes the full table; some versions write "# ATTRIBUTES =
                # {id: name}" only (no options: option ids are then kept as they are)
                table = {str(k): (v if isinstance(v, dict) else
                                  {"aname": str(v), "type": 1, "options": {}})
                         for k, v in parsed.items()}
    files: dict[str, ViaFile] = {}
    rows: list[tuple[str, Any, Any, Any, int | None]] = []
    for line, row in records:
        if not row or (len(row) == 1 and not row[0].strip()) or row[0].lstrip().startswith("#"):
            continue
        if len(row) == 1 and "\t" in row[0]:  # a row re-saved tab-separated
            row = row[0].split("\t")
        while len(row) > 6 and not row[-1].strip():  # spreadsheet-added empty columns
            row = row[:-1]
        try:
            if len(row) != 6:
                raise ctx.error(f"CSV row has {len(row)} columns, expected 6", line=line)
            cell = row[1].strip()
            flist = _csv_json(ctx, cell, "file_list", None, None, line) \
                if cell.startswith("[") else [cell]
            if not isinstance(flist, list) or not flist or not isinstance(flist[0], str) \
                    or not flist[0]:
                raise ctx.error("file_list must be a JSON list of file names", line=line)
            name = _file_name(ctx, base_name(flist[0]) if not is_url(flist[0]) else flist[0],
                              line)
            z = _csv_json(ctx, row[3], "temporal_coordinates", name, None, line)
            xy = _csv_json(ctx, row[4], "spatial_coordinates", name, None, line)
            av = _csv_json(ctx, row[5], "metadata", name, None, line)
        except _Skip:
            continue
        files.setdefault(name, ViaFile(name))
        rows.append((name, z if z != {} else [], xy if xy != {} else [], av, line))
    return _via3_rows(ctx, rows, list(files.values()), sch.via3_attribute_table(table), table,
                      fps, variant="csv")


# ---------------------------------------------------------------- entry points


def read_file_bytes(path: AnyPath) -> bytes:
    """The bytes of a VIA file; :class:`InputUnreadable` naming it when it cannot be read."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputUnreadable("no such file", file=path) from None
    except IsADirectoryError:
        raise InputUnreadable("is a folder, not a VIA file", file=path) from None
    except OSError as exc:
        raise InputUnreadable(f"cannot read: {exc.strerror or exc}", file=path) from None


def _decode(path: AnyPath, data: bytes | None = None) -> str:
    if data is None:
        data = read_file_bytes(path)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputUnreadable(f"not UTF-8 text (byte {exc.start})", file=path) from None


def _json_kind(d: dict[str, Any]) -> str:
    if "_via_img_metadata" in d:
        return "via2-project"
    if isinstance(d.get("metadata"), dict) and ("file" in d or "view" in d):
        return "via3"
    if not d or any(isinstance(v, dict) and ("filename" in v or "regions" in v)
                    for v in d.values()):
        return "via12-export"
    return "unknown"


def parse_via(path: str | AnyPath, fps: float | None = None,
              issues: list[ReadIssue] | None = None, text: str | None = None, *,
              warnings: list[ReadIssue] | None = None,
              attribute_map: Mapping[str, str] | None = None,
              data: bytes | None = None) -> ViaProject:
    """Read ``path`` (or ``text``, or the file's bytes ``data`` already read, named
    ``path``); see the module docstring for strict vs lenient (``issues`` given)
    behaviour. Strict mode appends warnings (VIA quirks read as documented, code
    ``via-quirk``) to ``warnings`` when given. ``attribute_map``: IVOS
    field -> the region attribute it is read from (:func:`~ivos_bench.annotations.schema.
    parse_attribute_map`; fields not in it: their own name)."""
    path = as_path(path)
    ctx = _Ctx(str(path), issues, warnings, attribute_map)
    if text is None:
        text = _decode(path, data)
    project = _parse(ctx, path, text, fps)
    ctx.flush()
    return project


def _parse(ctx: _Ctx, path: AnyPath, text: str, fps: float | None) -> ViaProject:
    stripped = text.lstrip()
    if not stripped:
        raise InputUnreadable("empty file, not a VIA file", file=path)
    ctx.bools_in_arrays = _bools_in_arrays(text)
    if stripped[0] in "{[":
        try:
            data, dups = loads_checked(text)
        except RecursionError:
            raise InputUnreadable("JSON nested too deeply", file=path) from None
        except json.JSONDecodeError as exc:
            raise InputUnreadable(f"JSON syntax error: {exc.msg}", file=path, line=exc.lineno,
                                  column=exc.colno) from None
        if not isinstance(data, dict):
            raise InputUnreadable("not a VIA file: the JSON is not an object", file=path)
        ctx.duplicates(dups)
        kind = _json_kind(data)
        try:
            if kind == "via2-project":
                meta = data["_via_img_metadata"]
                if not isinstance(meta, dict):
                    raise InputUnreadable("_via_img_metadata must be an object", file=path)
                version, files, regions = _entries_v12(ctx, meta, 2)
                schema = data.get("_via_attributes")
                return ViaProject(2, "project", files, regions, [],
                                  schema if isinstance(schema, dict) else {}, str(path))
            if kind == "via3":
                return _via3(ctx, data, fps)
            if kind == "via12-export":
                version, files, regions = _entries_v12(ctx, data, None)
                return ViaProject(version, "export", files, regions, [], {}, str(path))
        except _Skip:
            return ViaProject(3 if kind == "via3" else 2, "project", source=str(path))
        raise InputUnreadable("not a VIA file: JSON without VIA 1/2 entries, "
                              "_via_img_metadata or VIA 3 metadata", file=path)
    return _read_csv(ctx, text, fps)


def read_via(path: str | AnyPath, fps: float | None = None, *,
             warnings: list[ReadIssue] | None = None,
             attribute_map: Mapping[str, str] | None = None,
             data: bytes | None = None) -> ViaProject:
    """Read a VIA file of any version/format (detected from the content); ``data``: its
    bytes when the caller has read them already (the file is then not read again).

    ``fps`` (frames/s) turns VIA 3 video times ``z=[t]`` into ``Region.frame =
    round(t * fps)``; without it ``frame`` is None and ``time`` kept. Raises
    :class:`InputUnreadable` when the file cannot be read as VIA (JSON syntax errors with
    line and column) and :class:`IvosError` for malformed content (file, frame, region;
    a duplicate JSON key: its line and column). The VIA quirks read as they are
    (docs/annotations.md) are appended to ``warnings`` when given. ``attribute_map``
    names the region attributes ``Region.category/instance/role`` come from.
    """
    return parse_via(path, fps, warnings=warnings, attribute_map=attribute_map, data=data)
