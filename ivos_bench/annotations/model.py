"""The typed annotation model every VIA reader returns and every writer takes.

Pure data: no I/O here. Coordinates are continuous image coordinates in pixels, x to the
right and y down, with pixel (row r, column c) covering [c, c+1) x [r, r+1)
(docs/annotations.md).
"""

from __future__ import annotations

import enum
import re
import urllib.parse
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The IVOS roles a region can have.
ROLES = ("object", "human", "distractor")


class ShapeKind(str, enum.Enum):
    """Every VIA shape, VIA 1/2 names as values (VIA 3 ids map onto these)."""

    POINT = "point"
    RECT = "rect"
    CIRCLE = "circle"
    ELLIPSE = "ellipse"
    LINE = "line"  # VIA 3 only
    POLYLINE = "polyline"
    POLYGON = "polygon"
    EXTREME_RECT = "extreme_rect"  # VIA 3 only: 4 extreme points
    EXTREME_CIRCLE = "extreme_circle"  # VIA 3 only: 3 points on the circle

    @property
    def has_area(self) -> bool:
        """Whether the shape encloses pixels. Points, lines and polylines never become masks."""
        return self not in (ShapeKind.POINT, ShapeKind.LINE, ShapeKind.POLYLINE)


#: VIA 3 shape ids (``xy[0]``) -> kind.
VIA3_SHAPE_IDS: dict[int, ShapeKind] = {
    1: ShapeKind.POINT,
    2: ShapeKind.RECT,
    3: ShapeKind.CIRCLE,
    4: ShapeKind.ELLIPSE,
    5: ShapeKind.LINE,
    6: ShapeKind.POLYLINE,
    7: ShapeKind.POLYGON,
    8: ShapeKind.EXTREME_RECT,
    9: ShapeKind.EXTREME_CIRCLE,
}


@dataclass(frozen=True, eq=False)
class Shape:
    """One geometric shape.

    ``points`` holds vertices as a float64 (N, 2) array of x, y for polygon, polyline,
    line and the VIA 3 extreme shapes (VIA 1's repeated closing vertex already dropped),
    and the single vertex for a point. ``params`` holds the parametric shapes' numbers:
    rect ``x, y, width, height``; circle ``cx, cy, r``; ellipse ``cx, cy, rx, ry, theta``
    (radians, rotation of the x axis towards y); point ``cx, cy``.
    """

    kind: ShapeKind
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.float64))
    params: dict[str, float] = field(default_factory=dict)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Shape):
            return NotImplemented
        return (self.kind == other.kind and self.params == other.params
                and self.points.shape == other.points.shape
                and bool(np.array_equal(self.points, other.points)))

    def __hash__(self) -> int:
        return hash((self.kind, tuple(sorted(self.params.items())), self.points.tobytes()))


@dataclass(frozen=True)
class Region:
    """One annotated region of one file (an image, or a video frame/time in VIA 3).

    ``file`` is the VIA file name. ``frame`` is the 0-based frame index where known (video
    regions get it from ``round(time * fps)``); ``time`` the VIA 3 video time in seconds.
    ``index`` is the region's position within its file (0-based), the number reports use.
    ``attributes`` keeps every region attribute as VIA wrote it; ``category``,
    ``instance`` and ``role`` are the IVOS fields taken from it (None when absent).
    """

    file: str
    shape: Shape
    index: int = 0
    attributes: dict[str, Any] = field(default_factory=dict)
    category: str | None = None
    instance: str | None = None
    role: str | None = None
    frame: int | None = None
    time: float | None = None


@dataclass(frozen=True)
class TemporalSegment:
    """A VIA 3 temporal segment ``z=[t0, t1]`` (seconds) on a video file."""

    file: str
    t0: float
    t1: float
    attributes: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ViaFile:
    """One file of a VIA project. ``size`` is the byte size VIA stored (None when -1 or absent)."""

    name: str
    size: int | None = None
    attributes: dict[str, Any] = field(default_factory=dict)
    is_video: bool = False


@dataclass
class ViaProject:
    """Everything read from one VIA file, whatever its version.

    ``version`` is 1, 2 or 3; ``variant`` is ``export`` (VIA 1/2 JSON export),
    ``project`` (VIA 2/3 project JSON) or ``csv``. ``attribute_schema`` keeps VIA's own
    attribute definitions when the file has them (VIA 2 ``_via_attributes``, VIA 3
    ``attribute``), verbatim.
    """

    version: int
    variant: str
    files: list[ViaFile] = field(default_factory=list)
    regions: list[Region] = field(default_factory=list)
    segments: list[TemporalSegment] = field(default_factory=list)
    attribute_schema: dict[str, Any] = field(default_factory=dict)
    source: str | None = None

    def regions_of(self, file: str) -> list[Region]:
        """Regions of one file, in file order."""
        return [r for r in self.regions if r.file == file]


_URL_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*://")


def is_url(name: str) -> bool:
    """Whether a VIA file name is a URL (``http://...``, ``file:///...``)."""
    return _URL_SCHEME.match(name) is not None


def base_name(name: str) -> str:
    """The frame file name a VIA file name stands for: its last path component, with ``/``
    or ``\\`` separators; for a URL (``https://host/a/000001.jpg?x=1``,
    ``file:///data/my%20frame.jpg``) the last component of the URL path, percent-decoded.
    A name without a usable last component is returned as it is."""
    path = urllib.parse.unquote(urllib.parse.urlsplit(name).path) if is_url(name) else name
    return re.split(r"[/\\]", path)[-1] or name
