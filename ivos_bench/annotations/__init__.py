"""VIA annotations: the typed model, readers and writers of every VIA version,
rasterization under the pixel-centre convention, validation and conversion.

Public API (docs/annotations.md): :func:`read_via`, :func:`write_via`,
:func:`polygon_mask`, :func:`shape_mask`, :func:`validate_path`; conversion in
:mod:`ivos_bench.annotations.convert` and :mod:`ivos_bench.annotations.coco`.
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
from ivos_bench.annotations.validate import Problem, validate_path
from ivos_bench.annotations.via_read import ReadIssue, parse_via, read_via
from ivos_bench.annotations.via_write import render_via, write_via

__all__ = [
    "CATEGORIES",
    "ROLES",
    "VIA3_SHAPE_IDS",
    "Problem",
    "ReadIssue",
    "Region",
    "Shape",
    "ShapeKind",
    "TemporalSegment",
    "ViaFile",
    "ViaProject",
    "parse_via",
    "polygon_mask",
    "read_via",
    "render_via",
    "shape_mask",
    "validate_path",
    "write_via",
]
