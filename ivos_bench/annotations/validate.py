"""Find everything wrong with one VIA file, alone or against the frames it annotates.

:func:`check_via_file` returns every :class:`Problem` of a VIA file, each located by file,
frame and region (and line/column for syntax errors); given the file names of its frames
folder, their sizes and what ``session.json`` says (:class:`SessionInfo`), it also checks
the file against them. Finding the frames, sizes and sessions of a folder or a dataset is
the layout's job: :func:`ivos_bench.layouts.validate.validate_path`.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ivos_bench.annotations.geometry import circle_through
from ivos_bench.annotations.model import ROLES, Region, ShapeKind, ViaProject, base_name
from ivos_bench.annotations.polygon_facts import (
    PolygonFacts,
    distinct_vertices,
    facts_of,
    polygon_facts,
    segments_meet,
)
from ivos_bench.annotations.schema import CATEGORIES, IVOS_FIELDS, defs_from_schema, field_names
from ivos_bench.annotations.via_read import ReadIssue, parse_via
from ivos_bench.errors import InputUnreadable, IvosError
from ivos_bench.storage import AnyPath

_INSTANCE_RE = re.compile(r"^([a-z_]+?)(\d+)$")
#: ``schema`` values of :func:`check_via_file`: when the IVOS attribute checks run.
SCHEMA_MODES = ("auto", "ivos", "none")


@dataclass(frozen=True)
class Problem:
    """One problem. ``severity`` is ``error`` or ``warning``; ``code`` a stable short id
    (e.g. ``json-syntax``, ``self-intersection``); ``frame`` the frame file name;
    ``region`` the region's index within its frame."""

    severity: str
    code: str
    message: str
    file: str | None = None
    frame: str | None = None
    region: int | None = None
    line: int | None = None
    column: int | None = None

    def location(self) -> str:
        """``file:line:column, frame F, region R`` (the parts that are known)."""
        where = self.file or ""
        if self.line is not None:
            where += f":{self.line}" + (f":{self.column}" if self.column is not None else "")
        parts = [where] if where else []
        if self.frame is not None:
            parts.append(f"frame {self.frame}")
        if self.region is not None:
            parts.append(f"region {self.region}")
        return ", ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Report:
    """The problems found so far, in the order they were found."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def add(self, severity: str, code: str, message: str, file: object | None = None,
            frame: str | None = None, region: int | None = None, line: int | None = None,
            column: int | None = None) -> None:
        """Record one problem."""
        self.problems.append(Problem(severity, code, message,
                                     None if file is None else str(file), frame, region, line,
                                     column))

    def add_error(self, exc: IvosError, code: str, file: object) -> None:
        """Record ``exc`` as an error in ``file``, with the line and column it names."""
        loc = exc.location
        self.add("error", code, exc.message, file, None, None, loc.line if loc else None,
                 loc.column if loc else None)


@dataclass(frozen=True)
class SessionInfo:
    """What ``session.json`` says about the frames a VIA file annotates: ``fps`` (None:
    unknown), ``size`` (width, height) of every frame (None: unknown) and, for a teaching
    session, the taught ``instance`` (else None)."""

    fps: float | None
    size: tuple[int, int] | None
    instance: str | None


# ---------------------------------------------------------------- geometry checks


# the per-polygon checks (names kept for callers and tests)
_segments_intersect = segments_meet
_distinct_vertices = distinct_vertices


def _check_region(rep: Report, file: str, frame: str, r: Region,
                  size: tuple[int, int] | None, fields: tuple[str, str, str] | None,
                  facts: PolygonFacts | None = None) -> None:
    """The checks of one region; ``facts``: a polygon's (:func:`polygon_facts`, computed
    for a whole file at once), else computed here."""
    k, p = r.shape.kind, r.shape.params
    pts = r.shape.points

    def err(code: str, msg: str) -> None:
        rep.add("error", code, msg, file, frame, r.index)

    def warn(code: str, msg: str) -> None:
        rep.add("warning", code, msg, file, frame, r.index)

    if k == ShapeKind.POLYGON:
        if facts is None:
            facts = facts_of(pts)
        if facts.distinct < 3:
            err("few-vertices", f"polygon has {facts.distinct} distinct vertices (needs 3)")
        else:
            if facts.collinear:
                err("zero-area", "polygon has zero area (its vertices are collinear)")
            elif (hit := facts.meet) is not None:
                if hit[0] == "cross":
                    err("self-intersection", f"polygon edges {hit[1]} and {hit[2]} cross "
                        "(self-intersecting)")
                else:
                    warn("self-touching", f"polygon edges {hit[1]} and {hit[2]} touch "
                         "(the outline meets itself)")
            if facts.repeated:
                warn("repeated-vertex", f"polygon repeats {facts.repeated} consecutive "
                     "vertices")
    elif k == ShapeKind.RECT:
        if p.get("width", 0) <= 0 or p.get("height", 0) <= 0:
            err("zero-area", f"rect has width {p.get('width')} and height {p.get('height')}")
    elif k == ShapeKind.CIRCLE:
        if p.get("r", 0) <= 0:
            err("zero-area", f"circle has radius {p.get('r')}")
    elif k == ShapeKind.ELLIPSE:
        if p.get("rx", 0) <= 0 or p.get("ry", 0) <= 0:
            err("zero-area", f"ellipse has radii {p.get('rx')}, {p.get('ry')}")
    elif k == ShapeKind.EXTREME_CIRCLE:
        try:
            circle_through(pts)
        except IvosError as exc:
            err("zero-area", exc.message)
    elif k == ShapeKind.EXTREME_RECT:
        span = pts.max(axis=0) - pts.min(axis=0)
        if np.any(span <= 0):
            err("zero-area", "extreme rect has zero width or height")
    if not k.has_area:
        warn("no-area", f"a {k.value} has no area: it is kept but never becomes a mask")
    if size is not None and (len(pts) or k in (ShapeKind.RECT, ShapeKind.CIRCLE,
                                                 ShapeKind.ELLIPSE, ShapeKind.POINT)):
        w, h = size
        xs, ys = ((facts.extent[:2], facts.extent[2:]) if facts is not None
                  else _extent(r))
        if xs[0] < 0 or ys[0] < 0 or xs[1] > w or ys[1] > h:
            warn("outside-image", f"{k.value} reaches outside the {w}x{h} image "
                 f"(x {xs[0]:g}..{xs[1]:g}, y {ys[0]:g}..{ys[1]:g})")
    if fields is not None:
        _check_fields(rep, file, frame, r, fields)


def _extent(r: Region) -> tuple[tuple[float, float], tuple[float, float]]:
    k, p, pts = r.shape.kind, r.shape.params, r.shape.points
    if k == ShapeKind.RECT:
        x0, x1 = sorted((p["x"], p["x"] + p["width"]))
        y0, y1 = sorted((p["y"], p["y"] + p["height"]))
        return (x0, x1), (y0, y1)
    if k == ShapeKind.CIRCLE:
        return (p["cx"] - p["r"], p["cx"] + p["r"]), (p["cy"] - p["r"], p["cy"] + p["r"])
    if k == ShapeKind.ELLIPSE:
        ct, st = math.cos(p.get("theta", 0.0)), math.sin(p.get("theta", 0.0))
        ex, ey = math.hypot(p["rx"] * ct, p["ry"] * st), math.hypot(p["rx"] * st, p["ry"] * ct)
        return (p["cx"] - ex, p["cx"] + ex), (p["cy"] - ey, p["cy"] + ey)
    if k == ShapeKind.POINT and not len(pts):
        return (p["cx"], p["cx"]), (p["cy"], p["cy"])
    return (float(pts[:, 0].min()), float(pts[:, 0].max())), \
        (float(pts[:, 1].min()), float(pts[:, 1].max()))


def _check_fields(rep: Report, file: str, frame: str, r: Region,
                  fields: tuple[str, str, str]) -> None:
    """The IVOS attribute checks; ``fields``: the attribute names category, instance and
    role are read from (named in the messages where they differ)."""
    cat, inst, role = (f"'{n}'" if n == f else f"'{n}' (IVOS {f})"
                       for n, f in zip(fields, IVOS_FIELDS, strict=True))

    def err(code: str, msg: str) -> None:
        rep.add("error", code, msg, file, frame, r.index)

    def warn(code: str, msg: str) -> None:
        rep.add("warning", code, msg, file, frame, r.index)

    if r.role is None:
        err("missing-role", f"region has no {role} attribute (object, human or distractor)")
    elif r.role not in ROLES:
        err("unknown-role", f"unknown role {r.role!r} (object, human or distractor)")
    if r.role == "human":
        return
    if r.category is None:
        err("missing-category", f"region has no {cat} attribute")
    elif r.category not in CATEGORIES:
        if re.fullmatch(r"[a-z_]+", r.category):
            warn("unknown-category", f"category {r.category!r} is not one of the 12 IVOS "
                 "categories")
        else:
            err("unknown-category", f"category {r.category!r} is not a lower-case name")
    if r.instance is None:
        err("missing-instance", f"region has no {inst} attribute")
    else:
        m = _INSTANCE_RE.match(r.instance)
        if m is None:
            err("unknown-instance", f"instance {r.instance!r} is not category + digits "
                "(e.g. bottle2)")
        elif r.category is not None and m.group(1) != r.category:
            err("instance-category-mismatch",
                f"instance {r.instance!r} does not belong to category {r.category!r}")


def _shape_key(r: Region) -> tuple[Any, ...]:
    return (r.shape.kind, tuple(sorted(r.shape.params.items())), r.shape.points.tobytes())


# ---------------------------------------------------------------- one VIA file


def _issues_to_problems(rep: Report, path: AnyPath, issues: Iterable[ReadIssue]) -> None:
    for i in issues:
        code = i.code or ("not-finite" if "not finite" in i.message else "malformed")
        rep.add(i.severity, code, i.message, path, i.frame, i.region, i.line, i.column)


def _read(rep: Report, path: AnyPath, fps: float | None,
          attribute_map: dict[str, str] | None) -> ViaProject | None:
    issues: list[ReadIssue] = []
    try:
        project = parse_via(path, fps, issues, attribute_map=attribute_map)
    except InputUnreadable as exc:
        rep.add_error(exc, "unreadable", path)
        return None
    except IvosError as exc:  # defensive: the lenient reader records instead of raising
        rep.add_error(exc, "malformed", path)
        return None
    _issues_to_problems(rep, path, issues)
    return project


def _frame_name(r: Region, frames: list[str] | None) -> str:
    if r.frame is not None and frames is not None and 0 <= r.frame < len(frames):
        return frames[r.frame]
    if r.frame is not None:
        return f"{r.file}@{r.frame}"
    if r.time is not None:
        return f"{r.file}@{r.time:g}s"
    if frames is not None:  # a VIA file name may carry a folder: match the base name
        return base_name(r.file)
    return r.file


def _check_project(rep: Report, path: AnyPath, project: ViaProject,
                   frames: list[str] | None, sizes: dict[str, tuple[int, int]] | None,
                   default_size: tuple[int, int] | None,
                   fields: tuple[str, str, str] | None) -> None:
    """Region checks, duplicates, frames not on disk and annotated-frame gaps."""
    seen: dict[tuple[Any, ...], int] = {}
    on_disk = set(frames) if frames is not None else None
    missing: set[str] = set()
    annotated: set[int] = set()
    index_of = {n: i for i, n in enumerate(frames)} if frames is not None else {}
    polygons = [i for i, r in enumerate(project.regions) if r.shape.kind == ShapeKind.POLYGON]
    facts = dict(zip(polygons, polygon_facts([project.regions[i].shape.points
                                              for i in polygons]), strict=True))
    for position, r in enumerate(project.regions):
        frame = _frame_name(r, frames)
        if on_disk is not None:
            if r.frame is not None and frames is not None:
                if not 0 <= r.frame < len(frames):
                    if frame not in missing:
                        missing.add(frame)
                        rep.add("error", "frame-not-on-disk",
                                f"region on frame {r.frame} but only {len(frames)} frames exist",
                                path, frame)
                    continue
                annotated.add(r.frame)
            elif r.time is None:
                if frame not in on_disk:
                    if frame not in missing:
                        missing.add(frame)
                        rep.add("error", "frame-not-on-disk",
                                "annotation for a frame that is not in the frames folder",
                                path, frame)
                    continue
                annotated.add(index_of[frame])
        size = sizes.get(frame) if sizes is not None else None
        _check_region(rep, str(path), frame, r, size or default_size, fields,
                      facts.get(position))
        key = (frame, r.time, *_shape_key(r))
        if key in seen:
            rep.add("error", "duplicate-region", f"duplicate of region {seen[key]} "
                    "(same shape on the same frame)", path, frame, r.index)
        else:
            seen[key] = r.index
    if frames is not None and on_disk is not None:
        with_regions = {r.file for r in project.regions}
        for f in project.files:
            base = base_name(f.name)
            if base not in on_disk and not f.is_video and f.name not in missing \
                    and f.name not in with_regions:
                rep.add("warning", "frame-not-on-disk", "file entry for a frame that is not in "
                        "the frames folder (it has no regions)", path, f.name)
        _check_gaps(rep, path, sorted(annotated), frames)


def _check_gaps(rep: Report, path: AnyPath, annotated: list[int], frames: list[str]) -> None:
    """Warn where consecutive annotated frames are further apart than the usual step."""
    if len(annotated) < 3:
        return
    steps = np.diff(annotated)
    usual = Counter(steps.tolist()).most_common(1)[0][0]
    for i, s in enumerate(steps.tolist()):
        if s > usual:
            a, b = annotated[i], annotated[i + 1]
            rep.add("warning", "annotation-gap",
                    f"no annotated frame between {frames[a]} and {frames[b]} "
                    f"({s - 1} frames; annotations are otherwise every {usual})", path,
                    frames[a])


# ---------------------------------------------------------------- entry point


def _check_instances(rep: Report, path: AnyPath, project: ViaProject, frames: list[str] | None,
                     instance: str) -> None:
    for r in project.regions:
        if r.role == "object" and r.instance is not None and r.instance != instance:
            rep.add("error", "instance-mismatch", f"object region is {r.instance!r} but "
                    f"this is a teaching session of {instance!r}", path,
                    _frame_name(r, frames), r.index)


def uses_ivos_schema(project: ViaProject, fields: tuple[str, str, str] = IVOS_FIELDS) -> bool:
    """Whether ``project`` uses the IVOS attribute schema: its attribute definitions
    (VIA 2 ``_via_attributes``, VIA 3 ``attribute`` table) declare, or any region carries,
    one of the attributes ``fields`` (category, instance, role, or what an attribute map
    names instead)."""
    names = set(fields)
    if any(d.anchor == "region" and d.name in names
           for d in defs_from_schema(project.attribute_schema)):
        return True
    return any(not names.isdisjoint(r.attributes) for r in project.regions)


def check_via_file(path: AnyPath, *, frames: list[str] | None = None,
                   sizes: dict[str, tuple[int, int]] | None = None,
                   session: SessionInfo | None = None, schema: str = "auto",
                   attribute_map: dict[str, str] | None = None) -> list[Problem]:
    """Every problem in the VIA file ``path``; problems are returned, never raised.

    ``frames``: the file names of its frames folder sorted by name (frame index =
    position); with them, annotations for frames not on disk and annotated-frame gaps are
    found too. ``sizes``: frame name -> (width, height) for the outside-image check.
    ``session``: also check against ``session.json`` (its fps reads VIA 3 video times).
    ``schema`` (:data:`SCHEMA_MODES`): the IVOS attribute checks (role, category,
    instance, instance-mismatch) run for ``ivos``, never for ``none``, and for ``auto``
    where :func:`uses_ivos_schema`; the generic checks always run. ``attribute_map``: IVOS
    field -> the attribute it is read from (:func:`ivos_bench.annotations.schema.
    parse_attribute_map`).
    """
    if schema not in SCHEMA_MODES:
        raise ValueError(f"schema must be one of {SCHEMA_MODES}, not {schema!r}")
    rep = Report()
    fps = session.fps if session is not None else None
    project = _read(rep, path, fps, attribute_map)
    if project is None:
        return rep.problems
    names = field_names(attribute_map)
    ivos = schema == "ivos" or (schema == "auto" and uses_ivos_schema(project, names))
    fields = names if ivos else None
    if session is not None and not fps and any(r.time is not None for r in project.regions):
        rep.add("error", "video-without-fps", "VIA 3 video times need the session's fps", path)
    _check_project(rep, path, project, frames, sizes,
                   session.size if session is not None else None, fields)
    if ivos and session is not None and session.instance is not None:
        _check_instances(rep, path, project, frames, session.instance)
    return rep.problems
