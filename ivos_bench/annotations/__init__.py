"""VIA annotations: the typed model, readers and writers of every VIA version,
rasterization under the pixel-centre convention, checks of one VIA file and conversion.

Public API (docs/annotations.md): :func:`read_via`, :func:`write_via`,
:func:`polygon_mask`, :func:`shape_mask`, :func:`check_via_file`; conversion in
:mod:`ivos_bench.annotations.convert` and :mod:`ivos_bench.annotations.coco`. Validating a
folder or a dataset needs the layout: :func:`ivos_bench.layouts.validate.validate_path`.
"""

from __future__ import annotations

from ivos_bench.annotations.model import (
    ROLES,
    VIA3_SHAPE_IDS,
    Region,
    Shape,
    ShapeKind,
    TemporalSegment,
    ViaFile,
    ViaProject,
)
from ivos_bench.annotations.raster import polygon_mask, shape_mask
from ivos_bench.annotations.schema import CATEGORIES
from ivos_bench.annotations.validate import Problem, SessionInfo, check_via_file
from ivos_bench.annotations.via_read import ReadIssue, parse_via, read_via
from ivos_bench.annotations.via_write import render_via, write_via

__all__ = [
    "CATEGORIES",
    "ROLES",
    "VIA3_SHAPE_IDS",
    "Problem",
    "ReadIssue",
    "Region",
    "SessionInfo",
    "Shape",
    "ShapeKind",
    "TemporalSegment",
    "ViaFile",
    "ViaProject",
    "check_via_file",
    "parse_via",
    "polygon_mask",
    "read_via",
    "render_via",
    "shape_mask",
    "write_via",
]
