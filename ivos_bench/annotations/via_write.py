"""Write a :class:`ViaProject` as any VIA version/variant, byte-deterministically.

Layouts written (what real VIA writes; docs/annotations.md):

* VIA 1 JSON export: ``{filename+size: {fileref, size, filename, base64_img_data,
  file_attributes, regions: {"0": region}}}``; polygons repeat the first vertex at the end.
* VIA 2 JSON export (``variant="export"``): the same with ``regions`` a list; VIA 2 project
  (``variant="project"``, default): ``_via_settings``, ``_via_img_metadata``,
  ``_via_attributes``, ``_via_data_format_version``, ``_via_image_id_list``.
* VIA 3 project: ``project, config, attribute, file, view, metadata`` (one file per view).
* CSV: VIA 1 (``#filename,...`` header) and VIA 2 (``filename,file_size,...``), VIA 3
  (``#`` comments, ``metadata_id,file_list,flags,temporal_coordinates,spatial_coordinates,
  metadata``). JSON cells are quoted with doubled quotes, lines end with ``\\n``.

Shapes VIA 1/2 cannot hold are written as their nearest VIA 1/2 equivalent with the same
mask: line -> polyline, extreme rect -> rect (bounding box), extreme circle -> circle.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ivos_bench.annotations import schema as sch
from ivos_bench.annotations.geometry import circle_through
from ivos_bench.annotations.model import (
    VIA3_SHAPE_IDS,
    Region,
    Shape,
    ShapeKind,
    ViaFile,
    ViaProject,
)
from ivos_bench.atomic import write_text
from ivos_bench.errors import IvosError
from ivos_bench.vocab import VIA_FORMATS, VIA_VERSIONS

VIA3_SHAPE_ID = {kind: sid for sid, kind in VIA3_SHAPE_IDS.items()}
VIA2_DATA_FORMAT_VERSION = "2.0.10"
_CSV12_HEADER = ("filename,file_size,file_attributes,region_count,region_id,"
                 "region_shape_attributes,region_attributes")
_CSV3_HEADER = "metadata_id,file_list,flags,temporal_coordinates,spatial_coordinates,metadata"
_VARIANTS = {(1, "json"): ("export",), (2, "json"): ("project", "export"),
             (3, "json"): ("project",), (1, "csv"): ("csv",), (2, "csv"): ("csv",),
             (3, "csv"): ("csv",)}


def _dumps(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def _num(v: float, where: str) -> int | float:
    """A coordinate as VIA writes it: integral values as ints."""
    v = float(v)
    if not math.isfinite(v):
        raise IvosError(f"cannot write a non-finite coordinate ({v})", file=where)
    return int(v) if v.is_integer() and abs(v) < 2**53 else v


def _csv_cell(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def _csv_name(name: str) -> str:
    return _csv_cell(name) if any(c in name for c in ',"\n\r') else name


# ---------------------------------------------------------------- project traversal


def _files_in_order(project: ViaProject) -> list[ViaFile]:
    files = list(project.files)
    names = {f.name for f in files}
    for r in project.regions:
        if r.file not in names:
            names.add(r.file)
            files.append(ViaFile(r.file))
    for s in project.segments:
        if s.file not in names:
            names.add(s.file)
            files.append(ViaFile(s.file, is_video=True))
    return files


def _regions_by_file(project: ViaProject) -> dict[str, list[Region]]:
    out: dict[str, list[Region]] = {}
    for r in project.regions:
        out.setdefault(r.file, []).append(r)
    for rs in out.values():
        # by video frame/time, then index (stable: equal keys keep list order)
        rs.sort(key=lambda r: (-1 if r.frame is None else r.frame,
                               -1.0 if r.time is None else r.time, r.index))
    return out


def region_attributes(region: Region) -> dict[str, Any]:
    """The region attributes to write: ``attributes`` plus category/instance/role where set
    and not already among them."""
    attrs = dict(region.attributes)
    for name in sch.IVOS_FIELDS:
        value = getattr(region, name)
        if value is not None and name not in attrs:
            attrs[name] = value
    return attrs


def _attribute_defs(project: ViaProject, files: list[ViaFile]) -> list[sch.AttributeDef]:
    observed: dict[str, dict[str, list[Any]]] = {"region": {}, "file": {}, "segment": {}}
    for r in project.regions:
        for k, v in region_attributes(r).items():
            observed["region"].setdefault(k, []).append(v)
    for f in files:
        for k, v in f.attributes.items():
            observed["file"].setdefault(k, []).append(v)
    for s in project.segments:
        for k, v in s.attributes.items():
            observed["segment"].setdefault(k, []).append(v)
    if project.attribute_schema:
        base = sch.defs_from_schema(project.attribute_schema)
    elif any(k in sch.IVOS_FIELDS for k in observed["region"]):
        base = sch.ivos_attribute_defs()
    else:
        base = []
    return sch.complete_defs(base, observed)


# ---------------------------------------------------------------- VIA 1/2 shapes


def _shape_v12(shape: Shape, version: int, where: str) -> dict[str, Any]:
    k, p, pts = shape.kind, shape.params, shape.points

    def n(v: float) -> int | float:
        return _num(v, where)

    if k == ShapeKind.RECT:
        return {"name": "rect", "x": n(p["x"]), "y": n(p["y"]), "width": n(p["width"]),
                "height": n(p["height"])}
    if k == ShapeKind.CIRCLE:
        return {"name": "circle", "cx": n(p["cx"]), "cy": n(p["cy"]), "r": n(p["r"])}
    if k == ShapeKind.ELLIPSE:
        out: dict[str, Any] = {"name": "ellipse", "cx": n(p["cx"]), "cy": n(p["cy"]),
                               "rx": n(p["rx"]), "ry": n(p["ry"])}
        theta = float(p.get("theta", 0.0))
        if version >= 2 or theta != 0.0:
            out["theta"] = n(theta)
        return out
    if k == ShapeKind.POINT:
        cx, cy = (p["cx"], p["cy"]) if "cx" in p else (pts[0, 0], pts[0, 1])
        return {"name": "point", "cx": n(cx), "cy": n(cy)}
    if k == ShapeKind.EXTREME_RECT:
        x0, y0 = pts.min(axis=0)
        x1, y1 = pts.max(axis=0)
        return {"name": "rect", "x": n(x0), "y": n(y0), "width": n(x1 - x0), "height": n(y1 - y0)}
    if k == ShapeKind.EXTREME_CIRCLE:
        cx, cy, r = circle_through(pts)
        return {"name": "circle", "cx": n(cx), "cy": n(cy), "r": n(r)}
    xs = [n(v) for v in pts[:, 0]]
    ys = [n(v) for v in pts[:, 1]]
    if k == ShapeKind.POLYGON:
        if version == 1 and xs:
            xs, ys = [*xs, xs[0]], [*ys, ys[0]]
        return {"name": "polygon", "all_points_x": xs, "all_points_y": ys}
    return {"name": "polyline", "all_points_x": xs, "all_points_y": ys}  # polyline, line


def _check_v12(project: ViaProject) -> None:
    if project.segments:
        raise IvosError("VIA 1/2 cannot hold VIA 3 temporal segments; convert to via3",
                        file=project.source)
    for f in project.files:
        if f.is_video:
            raise IvosError(f"VIA 1/2 cannot hold video file {f.name!r}; convert to via3",
                            file=project.source)
    for r in project.regions:
        if r.time is not None:
            raise IvosError("VIA 1/2 cannot hold regions on video times; convert to via3",
                            file=project.source, region=r.index)


def _metadata_v12(project: ViaProject, version: int) -> dict[str, dict[str, Any]]:
    where = project.source or "<project>"
    by_file = _regions_by_file(project)
    meta: dict[str, dict[str, Any]] = {}
    for f in _files_in_order(project):
        size = -1 if f.size is None else int(f.size)
        key = f"{f.name}{size}"
        regions = [{"shape_attributes": _shape_v12(r.shape, version, where),
                    "region_attributes": region_attributes(r)} for r in by_file.get(f.name, [])]
        if key in meta:
            raise IvosError(f"two files share the VIA key {key!r}", file=project.source)
        if version == 1:
            meta[key] = {"fileref": "", "size": size, "filename": f.name, "base64_img_data": "",
                         "file_attributes": dict(f.attributes),
                         "regions": {str(i): r for i, r in enumerate(regions)}}
        else:
            meta[key] = {"filename": f.name, "size": size, "regions": regions,
                         "file_attributes": dict(f.attributes)}
    return meta


def _via2_project(project: ViaProject) -> dict[str, Any]:
    meta = _metadata_v12(project, 2)
    defs = _attribute_defs(project, _files_in_order(project))
    settings = {
        "ui": {"annotation_editor_height": 25, "annotation_editor_fontsize": 0.8,
               "leftsidebar_width": 18,
               "image_grid": {"img_height": 80, "rshape_fill": "none",
                              "rshape_fill_opacity": 0.3, "rshape_stroke": "yellow",
                              "rshape_stroke_width": 2, "show_region_shape": True,
                              "show_image_policy": "all"},
               "image": {"region_label": "__via_region_id__",
                         "region_color": "__via_default_region_color__",
                         "region_label_font": "10px Sans",
                         "on_image_annotation_editor_placement": "NEAR_REGION"}},
        "core": {"buffer_size": 18, "filepath": {}, "default_filepath": ""},
        "project": {"name": "ivos_bench_project"},
    }
    return {"_via_settings": settings, "_via_img_metadata": meta,
            "_via_attributes": sch.via2_attributes(defs),
            "_via_data_format_version": VIA2_DATA_FORMAT_VERSION,
            "_via_image_id_list": list(meta)}


def _csv_v12(project: ViaProject, version: int) -> str:
    where = project.source or "<project>"
    by_file = _regions_by_file(project)
    lines = [("#" if version == 1 else "") + _CSV12_HEADER]
    for f in _files_in_order(project):
        size = -1 if f.size is None else int(f.size)
        prefix = f"{_csv_name(f.name)},{size},{_csv_cell(_dumps(f.attributes))}"
        regions = by_file.get(f.name, [])
        if not regions:
            lines.append(prefix + ',0,0,"{}","{}"')
        for i, r in enumerate(regions):
            lines.append(f"{prefix},{len(regions)},{i},"
                         f"{_csv_cell(_dumps(_shape_v12(r.shape, version, where)))},"
                         f"{_csv_cell(_dumps(region_attributes(r)))}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- VIA 3


def _xy_v3(shape: Shape, where: str) -> list[int | float]:
    k, p, pts = shape.kind, shape.params, shape.points

    def n(v: float) -> int | float:
        return _num(v, where)

    sid = VIA3_SHAPE_ID[k]
    if k == ShapeKind.POINT:
        cx, cy = (p["cx"], p["cy"]) if "cx" in p else (pts[0, 0], pts[0, 1])
        return [sid, n(cx), n(cy)]
    if k == ShapeKind.RECT:
        return [sid, n(p["x"]), n(p["y"]), n(p["width"]), n(p["height"])]
    if k == ShapeKind.CIRCLE:
        return [sid, n(p["cx"]), n(p["cy"]), n(p["r"])]
    if k == ShapeKind.ELLIPSE:
        out = [sid, n(p["cx"]), n(p["cy"]), n(p["rx"]), n(p["ry"])]
        theta = float(p.get("theta", 0.0))
        if theta != 0.0:  # VIA 3 has no rotation; a 6th number keeps it (our reader reads it)
            out.append(n(theta))
        return out
    return [sid, *(n(v) for v in np.asarray(pts, dtype=np.float64).reshape(-1))]


def _region_time(r: Region, fps: float | None, where: str) -> float | None:
    if r.time is not None:
        return r.time
    if r.frame is not None and fps:
        return r.frame / fps
    if r.frame is not None:
        raise IvosError("a video region has a frame but no time: give fps to write VIA 3",
                        file=where, region=r.index)
    return None


def _via3_store(project: ViaProject, fps: float | None) -> tuple[dict[str, Any], list[list[Any]]]:
    """The VIA 3 project dict and its metadata rows ``[mid, [fname], flg, z, xy, av]``."""
    where = project.source or "<project>"
    files = _files_in_order(project)
    video = any(f.is_video for f in files) or any(r.time is not None for r in project.regions)
    defs = _attribute_defs(project, files)
    table, ids = sch.via3_attributes(defs, video=video)
    by_anchor = {(d.anchor, d.name): d for d in defs}

    def av(anchor: str, attrs: dict[str, Any]) -> dict[str, Any]:
        return {ids[(anchor, k)]: sch.label_to_via3_value(by_anchor[(anchor, k)], v)
                for k, v in attrs.items()}

    by_file = _regions_by_file(project)
    file_tab: dict[str, Any] = {}
    view_tab: dict[str, Any] = {}
    rows: list[list[Any]] = []
    for i, f in enumerate(files, start=1):
        fid = str(i)
        file_tab[fid] = {"fid": fid, "fname": f.name, "type": 4 if f.is_video else 2,
                         "loc": 1, "src": ""}
        view_tab[fid] = {"fid_list": [fid]}
        count = 0

        def add(z: list[Any], xy: list[Any], values: dict[str, Any], fid: str = fid,
                fname: str = f.name) -> None:
            nonlocal count
            rows.append([f"{fid}_{count}", [fname], 0, z, xy, values])
            count += 1

        if f.attributes:
            add([], [], av("file", f.attributes))
        for r in by_file.get(f.name, []):
            t = _region_time(r, fps, where)
            add([] if t is None else [_num(t, where)], _xy_v3(r.shape, where),
                av("region", region_attributes(r)))
        for s in project.segments:
            if s.file == f.name:
                add([_num(s.t0, where), _num(s.t1, where)], [], av("segment", s.attributes))
    store = {
        "project": {"pid": "__VIA_PROJECT_ID__", "rev": "__VIA_PROJECT_REV_ID__",
                    "rev_timestamp": "__VIA_PROJECT_REV_TIMESTAMP__",
                    "pname": "ivos-bench project",
                    "creator": "VGG Image Annotator (http://www.robots.ox.ac.uk/~vgg/software/via)",
                    "created": 0, "vid_list": list(view_tab)},
        "config": {"file": {"loc_prefix": {"1": "", "2": "", "3": "", "4": ""}},
                   "ui": {"file_content_align": "center", "file_metadata_editor_visible": True,
                          "spatial_metadata_editor_visible": True,
                          "temporal_segment_metadata_editor_visible": True,
                          "spatial_region_label_attribute_id": "",
                          "gtimeline_visible_row_count": "4"}},
        "attribute": table, "file": file_tab, "view": view_tab,
        "metadata": {m[0]: {"vid": m[0].split("_")[0], "flg": m[2], "z": m[3], "xy": m[4],
                            "av": m[5]} for m in rows},
    }
    return store, rows


def _csv_v3(project: ViaProject, fps: float | None) -> str:
    store, rows = _via3_store(project, fps)
    shape_ids = {"POINT": 1, "RECTANGLE": 2, "CIRCLE": 3, "ELLIPSE": 4, "LINE": 5, "POLYLINE": 6,
                 "POLYGON": 7, "EXTREME_RECTANGLE": 8, "EXTREME_CIRCLE": 9}
    attribute = {aid: {"aname": a["aname"], "anchor_id": a["anchor_id"], "type": a["type"],
                       "options": a["options"]} for aid, a in store["attribute"].items()}
    lines = [
        "# Exported using VGG Image Annotator (http://www.robots.ox.ac.uk/~vgg/software/via)",
        "# Notes:",
        "# - spatial_coordinates of [2,10,20,50,80] denotes a rectangle (shape_id=2) of size "
        "50x80 placed at (10,20)",
        "# - temporal coordinate of [1.349,2.741] denotes a temporal segment from time 1.349 "
        "sec. to 2.741 sec.",
        "# - temporal coordinate of [4.633] denotes a still video frame at 4.633 sec.",
        '# - metadata of {""1"":""3""} indicates attribute with id "1" set to an attribute '
        'option with id "3"',
        "# SHAPE_ID = " + _dumps(shape_ids),
        "# FLAG_ID = " + _dumps({"RESERVED_FOR_FUTURE": 1}),
        "# ATTRIBUTE = " + _dumps(attribute),
        "# CSV_HEADER = " + _CSV3_HEADER,
    ]
    for mid, flist, flg, z, xy, av in rows:
        lines.append(",".join([_csv_cell(mid), _csv_cell(_dumps(flist)), str(flg),
                               _csv_cell(_dumps(z)), _csv_cell(_dumps(xy)), _csv_cell(_dumps(av))]))
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- entry point


def render_via(project: ViaProject, version: int = 2, fmt: str = "json", *,
               variant: str | None = None, fps: float | None = None) -> str:
    """The text :func:`write_via` writes (same project -> same text)."""
    if (version, fmt) not in _VARIANTS:
        raise IvosError(f"cannot write VIA version {version!r} as {fmt!r} (versions "
                        f"{', '.join(map(str, VIA_VERSIONS))}; formats {', '.join(VIA_FORMATS)})")
    allowed = _VARIANTS[(version, fmt)]
    variant = allowed[0] if variant is None else variant
    if variant not in allowed:
        raise IvosError(f"VIA {version} {fmt} has no variant {variant!r} "
                        f"(use {', '.join(allowed)})")
    if version == 3:
        if fmt == "csv":
            return _csv_v3(project, fps)
        return _dumps(_via3_store(project, fps)[0]) + "\n"
    _check_v12(project)
    if fmt == "csv":
        return _csv_v12(project, version)
    if variant == "project":
        return _dumps(_via2_project(project)) + "\n"
    return _dumps(_metadata_v12(project, version)) + "\n"


def write_via(project: ViaProject, path: str | Path, version: int = 2, fmt: str = "json", *,
              variant: str | None = None, fps: float | None = None) -> None:
    """Write ``project`` to ``path`` atomically as VIA ``version`` (1, 2, 3) in ``fmt``
    (``json`` or ``csv``). ``variant`` for VIA 2 JSON: ``project`` (default) or ``export``.
    ``fps`` converts region frames to VIA 3 video times where a region has no time.
    Raises IvosError (nothing written) when the project cannot be written in that form."""
    write_text(path, render_via(project, version, fmt, variant=variant, fps=fps))
